//! The scene queries' casts against parry's own, and a scan against its rays cast alone.

use rapier2d::prelude::Ray;

use super::scan::SCAN_RAYS;
use super::*;
use crate::world::fan::Fan;

/// A scan (rays tried nearest box first, stopping at the first box beyond the best hit)
/// reads the same bits as each of its rays cast alone through every neighbour, from free
/// points all over the paper map, short rays and long.
#[test]
fn a_scan_reads_the_bits_of_its_rays_cast_one_by_one() {
    let map = Map::builtin("paper").unwrap();
    let world = World::new(&map, 0.25);
    let directions: Vec<[Real; 2]> = (0..SCAN_RAYS * 3)
        .map(|k| {
            let (s, c) = (k as Real * std::f32::consts::TAU / (SCAN_RAYS * 3) as Real).sin_cos();
            [c, s]
        })
        .collect();
    let mut scan = vec![None; directions.len()];
    let mut alone = [None];
    let mut hits = 0;
    for reach in [1.05, 5.0] {
        for ix in 0..40 {
            for iy in 0..40 {
                let origin = [0.1 + ix as Real * 0.2, 0.1 + iy as Real * 0.2];
                if world.robot_overlaps(Pose2::new(origin[0], origin[1], 0.0)) {
                    continue;
                }
                world.cast_rays(origin, &directions, reach, &mut scan);
                for (dir, got) in directions.iter().zip(&scan) {
                    world.cast_rays(origin, std::slice::from_ref(dir), reach, &mut alone);
                    assert_eq!(
                        got.map(Real::to_bits),
                        alone[0].map(Real::to_bits),
                        "{origin:?} {dir:?}"
                    );
                    hits += usize::from(got.is_some());
                }
            }
        }
    }
    assert!(hits > 100_000, "{hits} hits");
}

/// Rays cast through the gathered neighbours (polygon edges, box and disc casts) meet what
/// parry's own cast through the BVH at the solid shapes meets, from free points all over the
/// paper map: the polygons' edge casts change the speed, not the distances (74,821 hits; all
/// but one within 0.1 mm, that one a grazing ray 1.1 mm off).
#[test]
fn gathered_casts_match_the_bvh_cast_at_solid_shapes() {
    let map = Map::builtin("paper").unwrap();
    let world = World::new(&map, 0.25);
    let directions: Vec<[Real; 2]> = (0..64)
        .map(|k| {
            let (s, c) = (k as Real * std::f32::consts::TAU / 64.0).sin_cos();
            [c, s]
        })
        .collect();
    let mut out = vec![None; directions.len()];
    let (mut checked, mut hits, mut off) = (0, 0, 0);
    for ix in 0..80 {
        for iy in 0..80 {
            let origin = [0.05 + ix as Real * 0.1, 0.05 + iy as Real * 0.1];
            if world.robot_overlaps(Pose2::new(origin[0], origin[1], 0.0)) {
                continue;
            }
            world.cast_rays(origin, &directions, 1.05, &mut out);
            let queries = world.queries();
            for (dir, got) in directions.iter().zip(&out) {
                let ray = Ray::new(
                    Vector::new(origin[0], origin[1]),
                    Vector::new(dir[0], dir[1]),
                );
                let want = queries.cast_ray(&ray, 1.05, true).map(|(_, t)| t);
                match (*got, want) {
                    (Some(g), Some(w)) => {
                        let e = (g - w).abs();
                        // Grazing rays (under a degree to an edge) are ill-conditioned for
                        // both casts: f32 leaves them a millimetre apart.
                        assert!(e < 2e-3, "{origin:?} {dir:?}: {g} vs {w}");
                        if e > 1e-4 {
                            off += 1;
                        }
                        hits += 1;
                    }
                    (None, None) => {}
                    // A surface exactly at the reach: either may round it out.
                    (Some(t), None) | (None, Some(t)) if t > 1.05 - 1e-4 => {}
                    _ => panic!("{origin:?} {dir:?}: {got:?} vs {want:?}"),
                }
                checked += 1;
            }
        }
    }
    assert!(
        checked > 100_000 && hits > 20_000,
        "{checked} rays, {hits} hits"
    );
    assert!(
        off * 10_000 <= hits,
        "{off} of {hits} hits differ by more than 0.1 mm"
    );
}

/// A LiDAR's scan through its fan's wedges (each beam trying only the neighbours whose boxes
/// meet its wedge's triangle) reads the same bits as each beam cast alone through every
/// neighbour: full circles and partial fields of view, from the fewest beams a scan takes to the
/// most a LiDAR casts, at headings all round, on the paper map and among the warehouse's movers.
/// Its beams meet what parry's own cast through the BVH meets, to a few ulps at the walls and
/// unturned boxes (whose box casts are the hits) and as the ring's rays do elsewhere.
#[test]
fn a_fan_scan_reads_the_bits_of_its_beams_cast_one_by_one() {
    use crate::sensors::SensorConfig;
    let (mut hits, mut scans, mut off) = (0, 0, 0);
    for (map, beams, fov_deg, reach) in [
        ("paper", 180, 360.0, 5.0),
        ("paper", SCAN_RAYS, 360.0, 1.05),
        ("paper", 241, 270.0, 3.0),
        ("paper", 2048, 360.0, 5.0),
        ("warehouse", 180, 360.0, 5.0),
    ] {
        let map = Map::builtin(map).unwrap();
        let mut world = World::new(&map, 0.25);
        world.advance_movers(3.0);
        let angles = SensorConfig::lidar(beams, fov_deg, reach).reading_angles_deg();
        let mut fan = Fan::new(&angles, reach).unwrap();
        let mut scan = vec![None; beams];
        let mut alone = [None];
        let side = 16;
        for ix in 0..side {
            for iy in 0..side {
                let x = map.arena.width * (ix as Real + 0.5) / side as Real;
                let y = map.arena.height * (iy as Real + 0.5) / side as Real;
                let heading = (ix * side + iy) as Real * 0.7;
                if world.robot_overlaps(Pose2::new(x, y, heading)) {
                    continue;
                }
                let (s, c) = heading.sin_cos();
                let directions: Vec<[Real; 2]> = angles
                    .iter()
                    .map(|a| {
                        let (bs, bc) = a.to_radians().sin_cos();
                        [c * bc - s * bs, s * bc + c * bs]
                    })
                    .collect();
                fan.turn(s, c);
                world.cast_fan([x, y], &directions, &fan, reach, &mut scan);
                let queries = world.queries();
                for (dir, got) in directions.iter().zip(&scan) {
                    world.cast_beam_alone([x, y], *dir, reach, &mut alone[0]);
                    assert_eq!(
                        got.map(Real::to_bits),
                        alone[0].map(Real::to_bits),
                        "{beams} beams at {x}, {y}, {heading}: {dir:?}"
                    );
                    let ray = Ray::new(Vector::new(x, y), Vector::new(dir[0], dir[1]));
                    let fixed = queries.cast_ray(&ray, reach, true).map(|(_, t)| t);
                    let moving = world.movers_cast(&ray, reach);
                    let want = [fixed, moving].into_iter().flatten().reduce(Real::min);
                    match (*got, want) {
                        (Some(g), Some(w)) => {
                            // Grazing rays leave the polygons' edge casts a millimetre off
                            // parry's (the ring's test above); the boxes' are ulps.
                            assert!((g - w).abs() < 2e-3, "{x}, {y} {dir:?}: {g} vs {w}");
                            off += usize::from((g - w).abs() > 1e-4);
                        }
                        (None, None) => {}
                        // A surface exactly at the reach: either may round it out.
                        (Some(t), None) | (None, Some(t)) if t > reach - 1e-4 => {}
                        _ => panic!("{x}, {y} {dir:?}: {got:?} vs {want:?}"),
                    }
                    hits += usize::from(got.is_some());
                }
                scans += 1;
            }
        }
    }
    assert!(scans > 800 && hits > 200_000, "{scans} scans, {hits} hits");
    assert!(
        off * 10_000 <= hits,
        "{off} of {hits} hits differ by more than 0.1 mm"
    );
}
