//! Maps: the built-in maps are roamable, the generator is seeded and keeps the start free,
//! and every validation error names the problem.

use rapier2d::parry::query;
use rlnn_core::Error;
use rlnn_core::world::{BUILTIN_MAPS, Map, MapGenerator, Obstacle, generate_map};

/// The smallest gap between two static obstacles, or one and the outer walls (movers come and
/// go: a robot waits or turns back).
fn min_gap(map: &Map) -> f32 {
    let shapes: Vec<_> = map
        .obstacles
        .iter()
        .filter(|o| o.motion().is_none())
        .map(|o| o.to_shape().unwrap())
        .collect();
    let mut gap = f32::INFINITY;
    for (i, (p1, s1)) in shapes.iter().enumerate() {
        let aabb = s1.compute_aabb(p1);
        gap = gap.min(aabb.mins.x).min(aabb.mins.y);
        gap = gap
            .min(map.arena.width - aabb.maxs.x)
            .min(map.arena.height - aabb.maxs.y);
        for (p2, s2) in &shapes[i + 1..] {
            gap = gap.min(
                query::distance(p1, s1.as_ref(), p2, s2.as_ref())
                    .unwrap()
                    .distance,
            );
        }
    }
    gap
}

#[test]
fn builtin_maps_load_and_leave_room_for_the_robot() {
    for (name, _) in BUILTIN_MAPS {
        let (map, grid) = Map::builtin_with_grid(name).unwrap();
        assert_eq!(&map.name, name);
        if let Some(grid) = grid {
            // A grid's wall boxes touch one another (one wall of several boxes); its passages
            // are the image's (1 m doors, a 1.5 m corridor): the robot fits in most of the floor.
            assert_eq!((grid.width, grid.height), (240, 160));
            let env = rlnn_core::env::Env::new(&map, &Default::default()).unwrap();
            let coverage = rlnn_core::experiment::CoverageGrid::new(
                env.world(),
                map.arena.width,
                map.arena.height,
                0.25,
            )
            .unwrap();
            assert!(
                coverage.free_cells() > 700,
                "{name}: {} cells",
                coverage.free_cells()
            );
            continue;
        }
        // The robot is 0.5 m across: every passage must let it through with some margin.
        assert!(
            min_gap(&map) >= if *name == "paper" { 0.85 } else { 0.6 },
            "{name}: smallest gap {} m",
            min_gap(&map)
        );
    }
    let paper = Map::builtin("paper").unwrap();
    assert!(
        paper.obstacles.len() >= 10,
        "the paper's room has many obstacles"
    );
    let kinds: std::collections::BTreeSet<_> = paper.obstacles.iter().map(Obstacle::kind).collect();
    assert_eq!(kinds.len(), 4, "mixed shapes: {kinds:?}");
}

#[test]
fn unknown_builtin_lists_the_known_ones() {
    let err = Map::resolve("papr").unwrap_err().to_string();
    assert!(err.contains("papr") && err.contains("paper"), "{err}");
}

#[test]
fn generator_is_seeded_and_keeps_the_start_free() {
    let params = MapGenerator {
        obstacles: 15,
        ..MapGenerator::default()
    };
    for seed in 0..20 {
        let a = generate_map(&params, seed).unwrap();
        assert_eq!(a, generate_map(&params, seed).unwrap());
        assert_eq!(a.obstacles.len(), 15);
        assert!(
            min_gap(&a) >= params.min_gap - 1e-4,
            "seed {seed}: gap {}",
            min_gap(&a)
        );
        // The generated map round-trips through TOML and validates (start free).
        let back = Map::from_toml_str(&a.to_toml_string(), "generated").unwrap();
        assert_eq!(a, back);
    }
    assert_ne!(
        generate_map(&params, 1).unwrap(),
        generate_map(&params, 2).unwrap()
    );
}

#[test]
fn generator_refuses_what_cannot_fit() {
    let params = MapGenerator {
        obstacles: 500,
        ..MapGenerator::default()
    };
    let err = generate_map(&params, 0).unwrap_err().to_string();
    assert!(
        err.contains("generator.obstacles") && err.contains("placed only"),
        "{err}"
    );
}

fn map_error(body: &str) -> String {
    let text = format!(
        "name = \"t\"\n[arena]\nwidth = 5.0\nheight = 5.0\n[start]\nx = 1.0\ny = 1.0\ntheta = 0.0\n{body}"
    );
    match Map::from_toml_str(&text, "t.toml") {
        Ok(_) => panic!("accepted: {body}"),
        Err(e) => {
            let s = e.to_string();
            assert!(s.starts_with("t.toml"), "error must name the file: {s}");
            assert!(!s.contains('\n'), "one line: {s}");
            s
        }
    }
}

#[test]
fn validation_errors_name_the_obstacle_and_the_value() {
    let cases: &[(&str, &[&str])] = &[
        (
            "[[obstacles]]\nshape = \"circle\"\ncenter = [3.0, 3.0]\nradius = -1.0",
            &["obstacles[0] (circle)", "radius", "-1"],
        ),
        (
            "[[obstacles]]\nshape = \"circle\"\ncenter = [3.0, 3.0]\nradius = nan",
            &["obstacles[0] (circle)", "radius"],
        ),
        (
            "[[obstacles]]\nshape = \"circle\"\ncenter = [inf, 3.0]\nradius = 0.2",
            &["obstacles[0]", "center", "finite"],
        ),
        (
            "[[obstacles]]\nshape = \"box\"\ncenter = [3.0, 3.0]\nhalf_extents = [0.0, 1.0]",
            &["obstacles[0] (box)", "half_extents[0]"],
        ),
        (
            "[[obstacles]]\nshape = \"polygon\"\npoints = [[3.0, 3.0], [4.0, 3.0]]",
            &["obstacles[0] (polygon)", "at least 3 points"],
        ),
        (
            "[[obstacles]]\nshape = \"polygon\"\npoints = [[3.0, 3.0], [3.5, 3.5], [4.0, 4.0]]",
            &["obstacles[0] (polygon)", "collinear"],
        ),
        (
            "[[obstacles]]\nshape = \"polygon\"\npoints = [[3.0, 3.0], [4.0, 3.0], [3.5, 3.2], [4.0, 4.0], [3.0, 4.0]]",
            &["obstacles[0] (polygon)", "not strictly convex", "points[2]"],
        ),
        (
            "[[obstacles]]\nshape = \"wall\"\nfrom = [3.0, 3.0]\nto = [3.0, 3.0]\nthickness = 0.1",
            &["obstacles[0] (wall)", "zero length"],
        ),
        (
            "[[obstacles]]\nshape = \"wall\"\nfrom = [3.0, 3.0]\nto = [4.0, 3.0]\nthickness = 0.0",
            &["obstacles[0] (wall)", "thickness"],
        ),
        (
            "[[obstacles]]\nshape = \"circle\"\ncenter = [1.2, 1.0]\nradius = 0.2",
            &["obstacles[0] (circle)", "overlaps the robot's start"],
        ),
        (
            "[[obstacles]]\nshape = \"circle\"\ncenter = [30.0, 3.0]\nradius = 0.2",
            &["obstacles[0]", "outside the"],
        ),
        (
            "[[obstacles]]\nshape = \"circle\"\ncenter = [4.0, 4.0]\nradius = 0.2\n[[obstacles]]\nshape = \"triangle\"",
            &["unknown variant `triangle`", "line"],
        ),
        (
            "[[obstacles]]\nshape = \"circle\"\ncenter = [3.0, 3.0]\nradius = 0.2\ncolour = \"red\"",
            &["unknown field `colour`"],
        ),
        (
            "[[obstacles]]\nshape = \"circle\"\ncenter = [3.0, 3.0]\nradius = \"big\"",
            &["invalid type", "line 9"],
        ),
        ("[[obstacles]\nshape = \"circle\"", &["line 9"]),
    ];
    for (body, needles) in cases {
        let err = map_error(body);
        for needle in *needles {
            assert!(err.contains(needle), "`{needle}` missing from: {err}");
        }
    }
}

#[test]
fn start_and_arena_errors() {
    let bad_start = "name = \"t\"\n[arena]\nwidth = 5.0\nheight = 5.0\n[start]\nx = 0.1\ny = 1.0\n";
    let err = Map::from_toml_str(bad_start, "s.toml")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("start") && err.contains("does not fit"),
        "{err}"
    );
    let bad_arena = "name = \"t\"\n[arena]\nwidth = 0.3\nheight = 5.0\n[start]\nx = 0.2\ny = 1.0\n";
    let err = Map::from_toml_str(bad_arena, "a.toml")
        .unwrap_err()
        .to_string();
    assert!(err.contains("arena") && err.contains("width"), "{err}");
    let missing = "name = \"t\"\n[arena]\nwidth = 5.0\nheight = 5.0\n";
    let err = Map::from_toml_str(missing, "m.toml")
        .unwrap_err()
        .to_string();
    // Neither `[start]` nor `[[starts]]`: one line saying what a map needs.
    assert!(
        err.contains("start: a map needs a `[start]` pose") && !err.contains('\n'),
        "{err}"
    );
}

#[test]
fn missing_file_is_an_io_error_naming_it() {
    let err = Map::load("/nonexistent/room.toml").unwrap_err();
    assert!(matches!(err, Error::Io { .. }));
    assert!(err.to_string().contains("/nonexistent/room.toml"));
}
