//! Occupancy-grid geometry (issue 15): the walls of a grid map as boxes merged from runs of wall
//! cells (what rlnn builds) against one parry `Voxels` shape of the wall cells, measured on what
//! a step asks of them: a ring of 8 rays of 1.05 m (0.8 m of sensor reach beyond the 0.25 m body)
//! and one robot-disc overlap test, from free points all over an office grid at 5 cm a cell.
//!
//! `cargo bench -p rlnn-core --bench grid_geometry`

use std::path::Path;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use rapier2d::parry::shape::{Ball, SharedShape};
use rapier2d::prelude::{
    BroadPhaseBvh, ColliderBuilder, ColliderSet, IntegrationParameters, NarrowPhase, QueryFilter,
    Ray, RigidBodyBuilder, RigidBodySet,
};
use rlnn_core::world::{Map, Pose2, World};

const RESOLUTION: f32 = 0.05;
const REACH: f32 = 1.05;
const POINTS: usize = 256;

/// An office floor of `cells` x `cells` (rooms 4 m across, walls 10 cm, a 1 m doorway in every
/// wall): bench/grid_step.py's, row 0 at the top. `true` is a wall cell.
fn office(cells: usize) -> Vec<bool> {
    let (room, wall, door) = (80, 2, 20);
    let mut grid = vec![false; cells * cells];
    let mut set = |r: usize, c: usize, v: bool| grid[r * cells + c] = v;
    for i in 0..cells {
        for k in 0..wall {
            set(k, i, true);
            set(cells - 1 - k, i, true);
            set(i, k, true);
            set(i, cells - 1 - k, true);
        }
    }
    let mut k = room;
    while k < cells - wall {
        for i in 0..cells {
            for w in 0..wall {
                set(k + w, i, true);
                set(i, k + w, true);
            }
        }
        let mut m = 0;
        while m < cells {
            for d in m + (room - door) / 2..(m + (room + door) / 2).min(cells) {
                for w in 0..wall {
                    set(k + w, d, false);
                    set(d, k + w, false);
                }
            }
            m += room;
        }
        k += room;
    }
    grid
}

/// The grid as rlnn reads it: a PGM and its YAML in `dir`, loaded through a map file.
fn boxes_world(dir: &Path, cells: usize, walls: &[bool]) -> World {
    let mut image = format!("P5\n{cells} {cells}\n255\n").into_bytes();
    image.extend(walls.iter().map(|&w| if w { 0u8 } else { 254 }));
    std::fs::write(dir.join("office.pgm"), image).unwrap();
    std::fs::write(
        dir.join("office.yaml"),
        format!("image: office.pgm\nresolution: {RESOLUTION}\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"),
    )
    .unwrap();
    std::fs::write(
        dir.join("office.toml"),
        "name = \"office\"\n[grid]\nyaml = \"office.yaml\"\n[start]\nx = 2.0\ny = 2.0\n",
    )
    .unwrap();
    World::new(&Map::load(dir.join("office.toml")).unwrap(), 0.25)
}

/// The wall cells as one parry `Voxels` collider, in a broad phase of its own.
struct VoxelScene {
    bodies: RigidBodySet,
    colliders: ColliderSet,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
}

impl VoxelScene {
    fn new(cells: usize, walls: &[bool]) -> VoxelScene {
        let coords: Vec<_> = (0..cells * cells)
            .filter(|&i| walls[i])
            .map(|i| {
                let (r, c) = (i / cells, i % cells);
                rapier2d::math::IVector::new(c as i32, (cells - 1 - r) as i32)
            })
            .collect();
        let shape = SharedShape::voxels(rapier2d::math::Vector::splat(RESOLUTION), &coords);
        let mut bodies = RigidBodySet::new();
        let mut colliders = ColliderSet::new();
        let ground = bodies.insert(RigidBodyBuilder::fixed());
        let handle = colliders.insert_with_parent(ColliderBuilder::new(shape), ground, &mut bodies);
        let mut broad_phase = BroadPhaseBvh::new();
        let aabb = colliders[handle].compute_aabb();
        broad_phase.set_aabb(&IntegrationParameters::default(), handle, aabb);
        VoxelScene {
            bodies,
            colliders,
            broad_phase,
            narrow_phase: NarrowPhase::new(),
        }
    }

    fn ring(&self, origin: [f32; 2], directions: &[[f32; 2]], out: &mut [Option<f32>]) -> bool {
        let queries = self.broad_phase.as_query_pipeline(
            self.narrow_phase.query_dispatcher(),
            &self.bodies,
            &self.colliders,
            QueryFilter::default(),
        );
        let centre = rapier2d::math::Vector::new(origin[0], origin[1]);
        for (dir, hit) in directions.iter().zip(out.iter_mut()) {
            let ray = Ray::new(centre, rapier2d::math::Vector::new(dir[0], dir[1]));
            *hit = queries.cast_ray(&ray, REACH, true).map(|(_, t)| t);
        }
        let pose = rapier2d::math::Pose::new(centre, 0.0);
        queries
            .intersect_shape(pose, &Ball::new(0.25))
            .next()
            .is_some()
    }
}

fn directions() -> Vec<[f32; 2]> {
    (0..8)
        .map(|k| {
            let (s, c) = (k as f32 * std::f32::consts::TAU / 8.0).sin_cos();
            [c, s]
        })
        .collect()
}

fn grid_geometry(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("rlnn-grid-geometry-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let dirs = directions();
    let mut group = c.benchmark_group("grid_sensor_ring");
    group.throughput(Throughput::Elements(POINTS as u64));
    for cells in [100usize, 1000, 4000] {
        let walls = office(cells);
        let world = boxes_world(&dir, cells, &walls);
        let voxels = VoxelScene::new(cells, &walls);
        // Free points spread over the floor, the same for both geometries.
        let side = cells as f32 * RESOLUTION;
        let points: Vec<[f32; 2]> = (0..POINTS * 8)
            .map(|k| {
                let golden = 0.618_034_f32;
                [
                    (0.3 + (k as f32 * golden).fract() * (side - 0.6)),
                    (0.3 + ((k as f32 + 0.5) / (POINTS * 8) as f32) * (side - 0.6)),
                ]
            })
            .filter(|p| !world.robot_overlaps(Pose2::new(p[0], p[1], 0.0)))
            .take(POINTS)
            .collect();
        assert_eq!(points.len(), POINTS);
        let mut out = vec![None; 8];
        let mut other = vec![None; 8];
        // The two geometries agree on what the rays meet.
        for p in &points {
            world.cast_rays(*p, &dirs, REACH, &mut out);
            assert!(!voxels.ring(*p, &dirs, &mut other));
            for (a, b) in out.iter().zip(&other) {
                match (a, b) {
                    (Some(a), Some(b)) => assert!((a - b).abs() < 1e-3, "{p:?}: {a} vs {b}"),
                    (None, None) => {}
                    (a, b) => panic!("{p:?}: {a:?} vs {b:?}"),
                }
            }
        }
        group.bench_with_input(
            BenchmarkId::new("merged_boxes", cells),
            &points,
            |b, points| {
                b.iter(|| {
                    let mut blocked = 0;
                    for p in points {
                        world.cast_rays(*p, &dirs, REACH, &mut out);
                        blocked += world.robot_overlaps(Pose2::new(p[0], p[1], 0.0)) as u32;
                    }
                    blocked
                })
            },
        );
        group.bench_with_input(BenchmarkId::new("voxels", cells), &points, |b, points| {
            b.iter(|| {
                let mut blocked = 0;
                for p in points {
                    blocked += voxels.ring(*p, &dirs, &mut other) as u32;
                }
                blocked
            })
        });
    }
    group.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, grid_geometry);
criterion_main!(benches);
