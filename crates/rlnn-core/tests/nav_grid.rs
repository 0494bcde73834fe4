//! NavGrid: goals in maps, the static free space of a robot disc, and the shortest
//! collision-free paths SPL measures against (issue 33): their length against analytic ones,
//! reachability, and the refusals of bad goals.

use rlnn_core::Error;
use rlnn_core::world::{BUILTIN_MAPS, Goal, Map, NavGrid, World};

const R: f32 = 0.25;

fn map(text: &str) -> Map {
    Map::from_toml_str(text, "test.toml").unwrap()
}

fn refusal(text: &str) -> String {
    match Map::from_toml_str(text, "test.toml") {
        Err(e @ Error::InvalidMap { .. }) => e.to_string(),
        other => panic!("expected an invalid map, got {other:?}"),
    }
}

const ROOM: &str =
    "name = \"room\"\n[arena]\nwidth = 10.0\nheight = 6.0\n[start]\nx = 1.0\ny = 1.0\n";

/// A 10 x 6 m room with one disc of `radius` at (5, 3).
fn round_obstacle_room(radius: f32) -> Map {
    map(&format!(
        "{ROOM}[[obstacles]]\nshape = \"circle\"\ncenter = [5.0, 3.0]\nradius = {radius}\n"
    ))
}

/// The length of the segments joining `path`'s way points.
fn length(path: &[(f32, f32)]) -> f32 {
    path.windows(2)
        .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
        .sum()
}

#[test]
fn a_straight_line_in_an_empty_room_is_its_own_shortest_path_exactly() {
    let room = map(ROOM);
    let grid = NavGrid::new(&room, R).unwrap();
    let pairs = [
        ((0.5, 0.5), (9.5, 5.5)),
        ((1.0, 3.0), (9.0, 3.0)),
        ((2.37, 0.81), (2.37, 5.1)),
        ((3.0, 3.0), (3.0, 3.0)),
    ];
    for (from, to) in pairs {
        let path = grid.shortest_path(from, to).unwrap();
        assert_eq!(path, vec![from, to]);
        let want = (to.0 - from.0).hypot(to.1 - from.1);
        assert_eq!(grid.shortest_path_length(from, to), Some(want));
    }
}

#[test]
fn the_path_around_a_round_obstacle_is_within_1_1_percent_of_two_tangents_and_an_arc() {
    let (mut pairs, mut worst, mut total) = (0, 0.0f32, 0.0f32);
    for radius in [0.3f32, 1.0, 2.0] {
        // A 20 m room with the disc in the middle: the walls keep clear of every shortest path.
        let room = map(&format!(
            "name = \"room\"\n[arena]\nwidth = 20.0\nheight = 20.0\n[start]\nx = 1.0\ny = 1.0\n\
             [[obstacles]]\nshape = \"circle\"\ncenter = [10.0, 10.0]\nradius = {radius}\n"
        ));
        let grid = NavGrid::new(&room, R).unwrap();
        // The disc's centre keeps `rho` from the obstacle's: the shortest path is the
        // tangents from each end to that circle and the arc between them, or the straight
        // line when that misses the circle.
        let rho = radius + R;
        for i in 0..9 {
            for j in 0..9 {
                let a = (0.3 + 1.1 * i as f32, 0.3 + 2.3 * j as f32);
                let b = (19.7 - 1.3 * j as f32, 0.4 + 2.4 * i as f32);
                if !(grid.is_free(a.0, a.1) && grid.is_free(b.0, b.1)) {
                    continue;
                }
                let (ax, ay, bx, by) = (a.0 - 10.0, a.1 - 10.0, b.0 - 10.0, b.1 - 10.0);
                let (da, db) = (ax.hypot(ay), bx.hypot(by));
                let angle = ((ax * bx + ay * by) / (da * db)).clamp(-1.0, 1.0).acos();
                let arc = angle - (rho / da).acos() - (rho / db).acos();
                let want = if arc > 0.0 {
                    (da * da - rho * rho).sqrt() + (db * db - rho * rho).sqrt() + rho * arc
                } else {
                    (b.0 - a.0).hypot(b.1 - a.1)
                };
                let got = grid.shortest_path_length(a, b).unwrap();
                let error = got / want - 1.0;
                assert!(
                    (-1e-4..0.011).contains(&error),
                    "radius {radius}, {a:?} -> {b:?}: {got} m against {want} m ({:.3}%)",
                    error * 100.0
                );
                pairs += 1;
                worst = worst.max(error);
                total += error;
            }
        }
    }
    assert!(pairs > 200, "{pairs} pairs");
    // Most paths are exact to a millimetre in ten metres.
    assert!(
        total / pairs as f32 <= 1e-4,
        "mean {}",
        total / pairs as f32
    );
    assert!(worst > 0.0);
}

#[test]
fn every_segment_of_a_path_on_the_paper_map_clears_the_obstacles_and_none_is_shorter_than_a_line() {
    let paper = Map::builtin("paper").unwrap();
    let grid = NavGrid::new(&paper, R).unwrap();
    let world = World::new(&paper, R);
    let points: Vec<(f32, f32)> = (0..9)
        .flat_map(|i| (0..9).map(move |j| (0.45 + 0.88 * i as f32, 0.4 + 0.9 * j as f32)))
        .filter(|&(x, y)| grid.is_free(x, y))
        .collect();
    assert!(points.len() > 30, "{} free points", points.len());
    let mut paths = 0;
    let mut bent = 0;
    for (k, &from) in points.iter().enumerate() {
        for &to in &points[k + 1..] {
            let Some(path) = grid.shortest_path(from, to) else {
                continue;
            };
            assert_eq!((path[0], path[path.len() - 1]), (from, to));
            for w in path.windows(2) {
                let (a, b) = ([w[0].0, w[0].1], [w[1].0, w[1].1]);
                assert!(
                    !world.robot_sweep_hits_static(a, b, 0.0),
                    "{from:?} -> {to:?}: {a:?} -> {b:?} hits"
                );
            }
            let line = (to.0 - from.0).hypot(to.1 - from.1);
            assert!(length(&path) >= line - 1e-4);
            paths += 1;
            bent += usize::from(path.len() > 2);
        }
    }
    assert!(paths > 400 && bent > 100, "{paths} paths, {bent} bent");
}

#[test]
fn a_walled_off_room_is_free_but_not_reachable() {
    // A wall across the arena at x = 5 splits it in two.
    let split = map(&format!(
        "{ROOM}[[obstacles]]\nshape = \"wall\"\nfrom = [5.0, -0.5]\nto = [5.0, 6.5]\nthickness = 0.2\n"
    ));
    let grid = NavGrid::new(&split, R).unwrap();
    assert!(grid.is_free(2.0, 3.0) && grid.is_free(8.0, 3.0));
    assert!(grid.reachable((2.0, 3.0), (2.0, 5.0)));
    assert!(!grid.reachable((2.0, 3.0), (8.0, 3.0)));
    assert_eq!(grid.shortest_path_length((2.0, 3.0), (8.0, 3.0)), None);
    assert_eq!(grid.shortest_path((8.0, 3.0), (2.0, 3.0)), None);
}

#[test]
fn a_point_where_the_disc_does_not_fit_is_neither_free_nor_reachable() {
    let grid = NavGrid::new(&round_obstacle_room(1.0), R).unwrap();
    // Inside the obstacle, within a robot radius of it, in a wall, and outside the arena.
    for (x, y) in [(5.0, 3.0), (6.2, 3.0), (0.1, 3.0), (-4.0, 3.0), (5.0, 7.0)] {
        assert!(!grid.is_free(x, y), "({x}, {y})");
        assert!(!grid.reachable((1.0, 1.0), (x, y)), "({x}, {y})");
        assert_eq!(grid.shortest_path((x, y), (1.0, 1.0)), None, "({x}, {y})");
    }
    assert!(grid.is_free(6.3, 3.0));
    assert!(grid.reachable((1.0, 1.0), (6.3, 3.0)));
}

#[test]
fn a_listed_goal_is_reached_by_a_path_as_short_as_an_unlisted_one() {
    let text = "[[goals]]\nx = 8.0\ny = 3.0\n";
    let listed = map(&format!(
        "{ROOM}{text}[[obstacles]]\nshape = \"circle\"\ncenter = [5.0, 3.0]\nradius = 1.0\n"
    ));
    let plain = round_obstacle_room(1.0);
    let (fast, slow) = (
        NavGrid::new(&listed, R).unwrap(),
        NavGrid::new(&plain, R).unwrap(),
    );
    for from in [(2.0, 3.0), (1.0, 1.0), (4.0, 5.5), (6.0, 0.5)] {
        let a = fast.shortest_path_length(from, (8.0, 3.0)).unwrap();
        let b = slow.shortest_path_length(from, (8.0, 3.0)).unwrap();
        // Both search the same grid; ties between equal grid paths may pull differently.
        assert!((a - b).abs() < 0.01 * b, "{from:?}: {a} against {b}");
        // Asked again, the kept field gives the same path.
        assert_eq!(fast.shortest_path_length(from, (8.0, 3.0)), Some(a));
    }
}

#[test]
fn goals_round_trip_through_the_map_text_and_a_map_without_them_writes_none() {
    let with = map(&format!(
        "{ROOM}[[goals]]\nx = 8.0\ny = 3.0\n[[goals]]\nx = 2.5\ny = 4.25\n"
    ));
    assert_eq!(
        with.goals,
        vec![Goal { x: 8.0, y: 3.0 }, Goal { x: 2.5, y: 4.25 }]
    );
    let text = with.to_toml_string();
    assert_eq!(Map::from_toml_str(&text, "again").unwrap(), with);
    for (name, _) in BUILTIN_MAPS {
        let map = Map::builtin(name).unwrap();
        if map.goals.is_empty() {
            assert!(!map.to_toml_string().contains("goals"), "{name}");
        }
    }
}

#[test]
fn a_goal_outside_the_arena_is_refused_naming_it() {
    let err = refusal(&format!(
        "{ROOM}[[goals]]\nx = 3.0\ny = 3.0\n[[goals]]\nx = 12.0\ny = 3.0\n"
    ));
    assert!(
        err.starts_with("test.toml: goals[1]: the robot (radius 0.25 m) at (12, 3) does not fit"),
        "{err}"
    );
    let err = refusal(&format!("{ROOM}[[goals]]\nx = nan\ny = 3.0\n"));
    assert!(
        err.starts_with("test.toml: goals[0]: x, y and theta must be finite"),
        "{err}"
    );
}

#[test]
fn a_goal_inside_an_obstacle_inflated_by_the_robot_radius_is_refused_naming_both() {
    let err = refusal(&format!(
        "{ROOM}[[goals]]\nx = 6.2\ny = 3.0\n[[obstacles]]\nshape = \"circle\"\ncenter = [5.0, 3.0]\nradius = 1.0\n"
    ));
    assert_eq!(
        err,
        "test.toml: goals[0]: the robot (radius 0.25 m) at the goal (6.2, 3) overlaps \
         obstacles[0] (circle); move the goal into the open"
    );
}

#[test]
fn an_unreachable_goal_is_refused_naming_it_and_the_start() {
    let wall =
        "[[obstacles]]\nshape = \"wall\"\nfrom = [5.0, -0.5]\nto = [5.0, 6.5]\nthickness = 0.2\n";
    let err = refusal(&format!(
        "{ROOM}[[goals]]\nx = 2.0\ny = 3.0\n[[goals]]\nx = 8.0\ny = 3.0\n{wall}"
    ));
    assert_eq!(
        err,
        "test.toml: goals[1]: (8, 3) cannot be reached from the start (1, 1) by the robot \
         (radius 0.25 m): walls or static obstacles close it off; move the goal or open a way to it"
    );
    // With several robots, each start must reach it.
    let starts = "[[starts]]\nx = 1.0\ny = 1.0\n[[starts]]\nx = 9.0\ny = 1.0\n";
    let text = format!(
        "name = \"room\"\n[arena]\nwidth = 10.0\nheight = 6.0\n{starts}[[goals]]\nx = 2.0\ny = 3.0\n{wall}"
    );
    let err = refusal(&text);
    assert!(
        err.contains("goals[0]: (2, 3) cannot be reached from the starts[1] (9, 1)"),
        "{err}"
    );
}

#[test]
fn an_equal_map_and_radius_share_one_grid_whose_paths_are_a_fresh_grids() {
    let room = round_obstacle_room(0.7);
    let shared = NavGrid::shared(&room, R).unwrap();
    let again = NavGrid::shared(&room.clone(), R).unwrap();
    assert!(
        std::sync::Arc::ptr_eq(&shared, &again),
        "an equal map built its grid again"
    );
    let wider = NavGrid::shared(&room, 0.3).unwrap();
    assert!(
        !std::sync::Arc::ptr_eq(&shared, &wider),
        "another radius shared the grid"
    );
    let moved = NavGrid::shared(&round_obstacle_room(0.8), R).unwrap();
    assert!(
        !std::sync::Arc::ptr_eq(&shared, &moved),
        "another map shared the grid"
    );
    let fresh = NavGrid::new(&room, R).unwrap();
    for (from, to) in [((1.0, 3.0), (9.0, 3.0)), ((2.0, 1.0), (8.0, 5.0))] {
        let got = shared.shortest_path_length(from, to).unwrap();
        let want = fresh.shortest_path_length(from, to).unwrap();
        assert_eq!(got.to_bits(), want.to_bits(), "{from:?} -> {to:?}");
    }
    assert!(matches!(
        NavGrid::shared(&room, -1.0),
        Err(Error::InvalidArgument(_))
    ));
}
