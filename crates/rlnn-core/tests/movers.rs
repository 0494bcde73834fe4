//! Moving obstacles (issue 15): waypoint movers are where the arithmetic puts them, bounces
//! reflect where the wall is, random walks repeat per seed, the robot's sensors and collisions
//! see movers, a reset never lands on one, a resumed run continues them exactly, and every bad
//! motion table is refused in one line naming its key.

use crate::common;

use proptest::prelude::*;
use rlnn_core::env::{Action, Env, EnvConfig};
use rlnn_core::experiment::{ExperimentConfig, Trainer, ValidConfig, model_bytes};
use rlnn_core::world::{Map, Pose2};

const STEP: f32 = 0.1; // the default control step, seconds

fn room(start: [f32; 2], obstacles: &str) -> Result<Map, String> {
    let text = format!(
        "name = \"room\"\n[arena]\nwidth = 6.0\nheight = 6.0\n[start]\nx = {}\ny = {}\ntheta = 0.0\n{obstacles}",
        start[0], start[1]
    );
    Map::from_toml_str(&text, "room").map_err(|e| e.to_string())
}

fn single_rays() -> EnvConfig {
    let mut config = EnvConfig::default();
    config.sensors.beam_rays = 1;
    config
}

fn positions(env: &Env) -> Vec<[f32; 2]> {
    env.world().mover_positions().map(|(_, p)| p).collect()
}

fn close(a: [f32; 2], b: [f32; 2], tolerance: f32) -> bool {
    (a[0] - b[0]).abs() <= tolerance && (a[1] - b[1]).abs() <= tolerance
}

const SQUARE_PATH: &str = "points = [[2.0, 2.0], [4.0, 2.0], [4.0, 4.0], [2.0, 4.0]]";

#[test]
fn a_waypoint_mover_is_at_its_analytic_position_after_k_steps_in_both_modes() {
    for mode in ["loop", "pingpong"] {
        let map = room(
            [0.5, 0.5],
            &format!(
                "[[obstacles]]\nshape = \"circle\"\ncenter = [2.0, 2.0]\nradius = 0.2\n\
                 [obstacles.motion]\nkind = \"waypoints\"\n{SQUARE_PATH}\nspeed = 0.3\nmode = \"{mode}\"\n"
            ),
        )
        .unwrap();
        let mut env = Env::new(&map, &EnvConfig::default()).unwrap();
        assert_eq!(positions(&env), vec![[2.0, 2.0]]);
        for k in 1..=400u32 {
            env.step(Action::RightRotation).unwrap();
            // 0.03 m a step along the 8 m loop, or 6 m there and back.
            let s = 0.03 * k as f64;
            let u = match mode {
                "loop" => s % 8.0,
                _ => {
                    let u = s % 12.0;
                    if u > 6.0 { 12.0 - u } else { u }
                }
            };
            let (x, y) = match u {
                u if u <= 2.0 => (2.0 + u, 2.0),
                u if u <= 4.0 => (4.0, u),
                u if u <= 6.0 => (8.0 - u, 4.0),
                u => (2.0, 10.0 - u),
            };
            let want = [x as f32, y as f32];
            assert!(
                close(positions(&env)[0], want, 1e-5),
                "{mode}, step {k}: {:?} vs {want:?}",
                positions(&env)[0]
            );
        }
    }
}

/// Where a coordinate starting at `from` and moving at `speed` is after `t` seconds, if it
/// reflects (comes back at the same speed) at `hit` seconds.
fn there_and_back(from: f32, speed: f32, hit: f32, t: f32) -> f32 {
    let turn = from + speed * hit;
    if t <= hit {
        from + speed * t
    } else {
        turn - speed * (t - hit)
    }
}

#[test]
fn a_bounce_reflects_where_its_edge_meets_the_wall() {
    // A 0.2 m disc from x = 3 at 1 m/s: its edge meets the wall at x = 6 after 2.8 s (step 28),
    // then it comes back at the same speed: at step 40, x = 5.8 - 1.2 = 4.6.
    let map = room(
        [0.5, 0.5],
        "[[obstacles]]\nshape = \"circle\"\ncenter = [3.0, 3.0]\nradius = 0.2\n\
         [obstacles.motion]\nkind = \"bounce\"\nvelocity = [1.0, 0.0]\n",
    )
    .unwrap();
    let mut env = Env::new(&map, &EnvConfig::default()).unwrap();
    for k in 1..=60u32 {
        env.step(Action::LeftRotation).unwrap();
        let t = k as f32 * STEP;
        let x = there_and_back(3.0, 1.0, 2.8, t);
        let got = positions(&env)[0];
        // parry stops the cast 0.1 mm short of contact (the skin), once per reflection.
        assert!(close(got, [x, 3.0], 3e-4), "step {k}: {got:?} vs x = {x}");
    }
    // A diagonal bounce off the corner region comes back along both axes.
    let map = room(
        [0.5, 0.5],
        "[[obstacles]]\nshape = \"box\"\ncenter = [3.0, 3.0]\nhalf_extents = [0.2, 0.1]\n\
         [obstacles.motion]\nkind = \"bounce\"\nvelocity = [1.0, 2.0]\n",
    )
    .unwrap();
    let mut env = Env::new(&map, &EnvConfig::default()).unwrap();
    for k in 1..=28u32 {
        env.step(Action::LeftRotation).unwrap();
        let t = k as f32 * STEP;
        // y meets the top (6 - 0.1) at t = 1.45; x stays clear of 5.8 until t = 2.8.
        let y = there_and_back(3.0, 2.0, 1.45, t);
        let got = positions(&env)[0];
        assert!(close(got, [3.0 + t, y], 3e-4), "step {k}: {got:?}");
    }
}

#[test]
fn a_bounce_reflects_off_the_start_disc_about_its_normal_whatever_the_start_heading() {
    // A 0.2 m disc along y = 3 at 1 m/s, head-on at the start disc (0.25 m) at (3, 3), which
    // faces 1 rad: it touches at x = 2.55 after 1.55 s and comes straight back (the normal is
    // along x in the world, not turned by the start's heading).
    let map = Map::from_toml_str(
        "name = \"room\"\n[arena]\nwidth = 6.0\nheight = 6.0\n[start]\nx = 3.0\ny = 3.0\ntheta = 1.0\n\
         [[obstacles]]\nshape = \"circle\"\ncenter = [1.0, 3.0]\nradius = 0.2\n\
         [obstacles.motion]\nkind = \"bounce\"\nvelocity = [1.0, 0.0]\n",
        "room",
    )
    .unwrap();
    let mut env = Env::new(&map, &EnvConfig::default()).unwrap();
    for k in 1..=30u32 {
        env.step(Action::LeftRotation).unwrap();
        let t = k as f32 * STEP;
        let x = there_and_back(1.0, 1.0, 1.55, t);
        let got = positions(&env)[0];
        assert!(close(got, [x, 3.0], 3e-4), "step {k}: {got:?} vs x = {x}");
    }
}

#[test]
fn a_bounce_reflects_off_static_obstacles_too() {
    // A box wall at x = 4.5 (its face at 4.4): the 0.2 m disc from x = 3 turns at x = 4.2.
    let map = room(
        [0.5, 0.5],
        "[[obstacles]]\nshape = \"box\"\ncenter = [4.5, 3.0]\nhalf_extents = [0.1, 1.0]\n\
         [[obstacles]]\nshape = \"circle\"\ncenter = [3.0, 3.0]\nradius = 0.2\n\
         [obstacles.motion]\nkind = \"bounce\"\nvelocity = [1.0, 0.0]\n",
    )
    .unwrap();
    let mut env = Env::new(&map, &EnvConfig::default()).unwrap();
    for _ in 0..24 {
        env.step(Action::LeftRotation).unwrap();
    }
    // 2.4 s: 1.2 m out, 1.2 m back.
    assert!(
        close(positions(&env)[0], [3.0, 3.0], 3e-4),
        "{:?}",
        positions(&env)
    );
}

fn walkers(seed_count: usize) -> Map {
    let walkers: String = (0..seed_count)
        .map(|k| {
            format!(
                "[[obstacles]]\nshape = \"circle\"\ncenter = [{}, 4.0]\nradius = 0.15\n\
                 [obstacles.motion]\nkind = \"random_walk\"\nspeed = 0.8\nturn_sd_deg = 90.0\n",
                1.0 + k as f32
            )
        })
        .collect();
    room([3.0, 1.5], &walkers).unwrap()
}

fn walk(map: &Map, seed: u64, steps: usize) -> Vec<[f32; 2]> {
    let mut env = Env::new(map, &EnvConfig::default()).unwrap();
    env.reset(Some(seed));
    let mut trace = Vec::new();
    for _ in 0..steps {
        env.step(Action::RightRotation).unwrap();
        trace.extend(positions(&env));
    }
    trace
}

#[test]
fn a_random_walk_is_the_same_for_the_same_seed_and_not_for_another() {
    let map = walkers(4);
    let a = walk(&map, 11, 300);
    assert_eq!(a, walk(&map, 11, 300));
    assert_ne!(a, walk(&map, 12, 300));
    // It roams: the walkers cover much of the room, and stay inside it.
    let (min_y, max_y) = a.iter().fold((f32::MAX, f32::MIN), |(lo, hi), p| {
        (lo.min(p[1]), hi.max(p[1]))
    });
    assert!(max_y - min_y > 2.0, "{min_y}..{max_y}");
    assert!(
        a.iter()
            .all(|p| (0.15..=5.85).contains(&p[0]) && (0.15..=5.85).contains(&p[1]))
    );
    // It goes straight for a second at a time and then turns: the four walkers' first ten
    // steps (clear of the walls at 0.8 m/s) are equal moves, and the eleventh is not.
    let step = |k: usize, w: usize| {
        let (p, q) = (a[4 * k + w], a[4 * (k + 1) + w]);
        [q[0] - p[0], q[1] - p[1]]
    };
    for w in 0..4 {
        for k in 0..8 {
            assert!(close(step(k, w), step(0, w), 1e-5), "walker {w}, step {k}");
        }
        assert!(
            !close(step(10, w), step(0, w), 1e-3),
            "walker {w} never turned"
        );
    }
}

#[test]
fn a_reset_never_lands_on_a_mover_and_reflecting_movers_keep_off_the_start() {
    // Walkers and a bouncer in a small room around the start: over 20,000 steps the start disc
    // is always clear, so a collision's return to the start never lands inside anything.
    let map = room(
        [2.0, 2.0],
        "[[obstacles]]\nshape = \"circle\"\ncenter = [1.0, 1.0]\nradius = 0.3\n\
         [obstacles.motion]\nkind = \"random_walk\"\nspeed = 1.5\nturn_sd_deg = 120.0\n\
         [[obstacles]]\nshape = \"box\"\ncenter = [3.0, 3.0]\nhalf_extents = [0.3, 0.2]\nangle = 0.5\n\
         [obstacles.motion]\nkind = \"bounce\"\nvelocity = [1.3, -0.9]\n",
    )
    .unwrap();
    let mut env = Env::new(&map, &EnvConfig::default()).unwrap();
    env.reset(Some(3));
    let mut collisions = 0;
    for k in 0..20_000 {
        let (_, outcome) = env.step(Action::ALL[k % 3]).unwrap();
        collisions += outcome.collided as u32;
        assert!(
            env.robot_fits(env.start()),
            "step {k}: the start is covered"
        );
        if outcome.collided {
            assert_eq!(outcome.pose, env.start());
        }
    }
    assert!(
        collisions > 10,
        "{collisions} collisions: the movers never met the robot"
    );
}

#[test]
fn a_mover_running_into_a_standing_robot_is_a_collision_at_the_analytic_step() {
    // The robot turns on the spot at (3, 3); a 0.2 m disc comes at it along y = 3 from
    // x = 5.5 at 1 m/s. Edge to edge: 5.3 - 0.1 k against 3.25, first touching at k = 21.
    let map = room(
        [1.0, 1.0],
        "[[obstacles]]\nshape = \"circle\"\ncenter = [5.5, 3.0]\nradius = 0.2\n\
         [obstacles.motion]\nkind = \"waypoints\"\npoints = [[5.5, 3.0], [2.0, 3.0]]\nspeed = 1.0\n",
    )
    .unwrap();
    let mut env = Env::new(&map, &EnvConfig::default()).unwrap();
    assert!(env.set_pose(Pose2::new(3.0, 3.0, 0.0)));
    for k in 1..=21 {
        let (_, outcome) = env.step(Action::RightRotation).unwrap();
        assert_eq!(outcome.collided, k == 21, "step {k}");
        if k == 21 {
            assert_eq!(outcome.reward, -1.0);
            assert_eq!(outcome.pose, env.start());
        }
    }
}

#[test]
fn the_sensors_read_a_mover_where_it_is() {
    // Against a frozen map with the disc placed where the mover is, step by step, the readings
    // agree: the movers' BVH and colliders follow them, at speeds that refresh a mover's leaf
    // every step and that leave it in its loosened box for several.
    for speed in [0.7, 0.12] {
        sensors_follow_a_mover_at(speed);
    }
}

fn sensors_follow_a_mover_at(speed: f32) {
    let motion = format!(
        "[obstacles.motion]\nkind = \"waypoints\"\npoints = [[4.5, 1.0], [4.5, 5.0]]\nspeed = {speed}\nmode = \"pingpong\"\n"
    );
    let map = room(
        [1.0, 1.0],
        &format!("[[obstacles]]\nshape = \"circle\"\ncenter = [4.5, 1.0]\nradius = 0.3\n{motion}"),
    )
    .unwrap();
    let mut env = Env::new(&map, &single_rays()).unwrap();
    let mut seen = 0;
    for k in 0..120 {
        env.step(Action::LeftRotation).unwrap();
        if k % 10 == 0 {
            assert!(env.set_pose(Pose2::new(3.5, 3.0, 0.0)));
        }
        let at = positions(&env)[0];
        let frozen = room(
            [1.0, 1.0],
            &format!(
                "[[obstacles]]\nshape = \"circle\"\ncenter = [{}, {}]\nradius = 0.3\n",
                at[0], at[1]
            ),
        )
        .unwrap();
        let mut still = Env::new(&frozen, &single_rays()).unwrap();
        assert!(still.set_pose(env.pose()));
        let (moving, fixed) = (env.sensor_distances(), still.sensor_distances());
        assert_eq!(moving, fixed, "speed {speed}, step {k}, mover at {at:?}");
        seen += moving.iter().filter(|&&d| d < 0.8).count();
    }
    assert!(
        seen > 10,
        "speed {speed}: the mover was in sight only {seen} times"
    );
}

/// A mover of the test below: its obstacle with the reference point moved by `[dx, dy]`.
type Shifted = fn(f32, f32) -> String;

#[test]
fn every_kind_of_mover_is_seen_and_touched_where_its_leg_puts_it() {
    // Movers are looked up through leaves that hold their whole legs and are placed where the
    // leg says at the step's time: at every step, sensors and overlap tests near each mover
    // agree with a frozen map of the same shapes put where the movers are. Long paths (legs
    // that end mid-segment and round corners, one of them acute: a leg's ends alone do not
    // box it), a bounce, a walk; a disc, a turned box, a polygon.
    let movers: [(Shifted, &str); 4] = [
        (
            |dx, dy| {
                format!(
                    "shape = \"circle\"\ncenter = [{}, {}]\nradius = 0.25\n",
                    1.5 + dx,
                    1.5 + dy
                )
            },
            "kind = \"waypoints\"\npoints = [[1.5, 1.5], [4.5, 1.5], [4.5, 4.5], [1.5, 4.5]]\nspeed = 0.7\nmode = \"loop\"\n",
        ),
        (
            |dx, dy| {
                format!(
                    "shape = \"box\"\ncenter = [{}, {}]\nhalf_extents = [0.3, 0.15]\nangle = 0.4\n",
                    3.0 + dx,
                    3.0 + dy
                )
            },
            "kind = \"bounce\"\nvelocity = [0.8, -0.5]\n",
        ),
        (
            |dx, dy| {
                let p = |x: f32, y: f32| format!("[{}, {}]", x + dx, y + dy);
                format!(
                    "shape = \"polygon\"\npoints = [{}, {}, {}]\n",
                    p(2.0, 3.9),
                    p(2.6, 3.9),
                    p(2.3, 4.5)
                )
            },
            "kind = \"random_walk\"\nspeed = 0.6\nturn_sd_deg = 90.0\n",
        ),
        (
            |dx, dy| {
                format!(
                    "shape = \"circle\"\ncenter = [{}, {}]\nradius = 0.2\n",
                    4.5 + dx,
                    3.0 + dy
                )
            },
            "kind = \"waypoints\"\npoints = [[4.5, 3.0], [4.5, 5.2], [4.1, 4.0]]\nspeed = 0.5\nmode = \"pingpong\"\n",
        ),
    ];
    let text: String = movers
        .iter()
        .map(|(shape, motion)| {
            format!(
                "[[obstacles]]\n{}[obstacles.motion]\n{motion}",
                shape(0.0, 0.0)
            )
        })
        .collect();
    let map = room([0.5, 0.5], &text).unwrap();
    let origins: Vec<[f32; 2]> = map.obstacles.iter().map(|o| o.reference_point()).collect();
    let mut env = Env::new(&map, &single_rays()).unwrap();
    env.reset(Some(5));
    let (mut seen, mut compared, mut touching) = (0, 0, 0);
    for k in 0..600 {
        env.step(Action::LeftRotation).unwrap();
        let at = positions(&env);
        let frozen: String = movers
            .iter()
            .zip(&at)
            .zip(&origins)
            .map(|(((shape, _), p), o)| {
                format!("[[obstacles]]\n{}", shape(p[0] - o[0], p[1] - o[1]))
            })
            .collect();
        let mut still = Env::new(&room([0.5, 0.5], &frozen).unwrap(), &single_rays()).unwrap();
        let j = k % movers.len();
        let a = k as f32 * 0.7;
        for reach in [0.3, 0.45, 0.7] {
            let pose = Pose2::new(
                at[j][0] + reach * a.cos(),
                at[j][1] + reach * a.sin(),
                a + std::f32::consts::PI,
            );
            let fits = env.robot_fits(pose);
            assert_eq!(
                fits,
                still.robot_fits(pose),
                "step {k}, mover {j}, {pose:?}"
            );
            touching += !fits as u32;
            if fits && env.set_pose(pose) {
                assert!(still.set_pose(pose));
                let (moving, fixed) = (env.sensor_distances(), still.sensor_distances());
                for (m, f) in moving.iter().zip(&fixed) {
                    assert!(
                        (m - f).abs() < 1e-4,
                        "step {k}, mover {j}: {moving:?} vs {fixed:?}"
                    );
                }
                seen += moving.iter().filter(|&&d| d < 0.8).count();
                compared += 1;
            }
        }
    }
    assert!(
        seen > 1000 && compared > 500 && touching > 300,
        "{seen} readings of movers in {compared} poses, {touching} touching"
    );
}

fn mover_config(map: &Map, name: &str) -> ValidConfig {
    let dir = std::env::temp_dir().join(format!("rlnn-movers-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, map.to_toml_string()).unwrap();
    ValidConfig::new(ExperimentConfig {
        map: path.display().to_string(),
        epochs: 3,
        steps_per_epoch: 300,
        seed: 9,
        ..ExperimentConfig::default()
    })
    .unwrap()
}

#[test]
fn a_run_among_movers_resumed_from_its_state_ends_as_one_never_stopped() {
    let circle = "[[obstacles]]\nshape = \"circle\"\ncenter = [3.0, 3.0]\nradius = 0.3\n";
    let square = "[[obstacles]]\nshape = \"box\"\ncenter = [4.5, 2.0]\nhalf_extents = [0.3, 0.3]\n";
    let map = room(
        [1.0, 1.0],
        &format!(
            "{circle}[obstacles.motion]\nkind = \"random_walk\"\nspeed = 0.5\n\
             {square}[obstacles.motion]\nkind = \"waypoints\"\npoints = [[4.5, 2.0], [4.5, 5.0]]\nspeed = 0.4\nmode = \"pingpong\"\n"
        ),
    )
    .unwrap();
    let config = mover_config(&map, "movers");
    let map = config.load_map().unwrap();
    let mut fresh = Trainer::new(&config, &map).unwrap();
    for _ in 0..3 {
        fresh.run_epoch().unwrap();
    }
    let mut first = Trainer::new(&config, &map).unwrap();
    first.run_epoch().unwrap();
    first.run_epoch().unwrap();
    let state = first.into_state();
    assert!(state.movers.is_some());
    let mut resumed = Trainer::from_state(&config, &map, state).unwrap();
    resumed.run_epoch().unwrap();
    assert_eq!(resumed.state().metrics, fresh.state().metrics);
    assert_eq!(
        model_bytes(&resumed.state().learner),
        model_bytes(&fresh.state().learner)
    );
    assert_eq!(resumed.snapshot().movers, fresh.snapshot().movers);
    // The movers did something to the run: the same run on the frozen map (the same obstacles
    // where they start, without motion) differs in every epoch.
    let frozen = room([1.0, 1.0], &format!("{circle}{square}")).unwrap();
    let frozen_config = mover_config(&frozen, "frozen");
    let mut still = Trainer::new(&frozen_config, &frozen_config.load_map().unwrap()).unwrap();
    for _ in 0..3 {
        still.run_epoch().unwrap();
    }
    assert!(
        still.snapshot().movers.is_none(),
        "the frozen map has no movers"
    );
    let (moving, frozen) = (&fresh.state().metrics, &still.state().metrics);
    assert_eq!(moving.len(), 3);
    assert_eq!(frozen.len(), 3);
    for (m, f) in moving.iter().zip(frozen) {
        assert_ne!(m, f, "epoch {}: movers or not, the same row", m.epoch);
    }
}

fn refusal(obstacle: &str) -> String {
    room([1.0, 1.0], &format!("[[obstacles]]\n{obstacle}")).unwrap_err()
}

#[test]
fn bad_motion_tables_are_refused_in_one_line_naming_the_key() {
    let circle = "shape = \"circle\"\ncenter = [3.0, 3.0]\nradius = 0.2\n[obstacles.motion]\n";
    let cases = [
        (
            "kind = \"waypoints\"\npoints = [[3.0, 3.0], [4.0, 3.0]]\nspeed = 0.0",
            "obstacles[0].motion.speed: must be a speed above 0",
        ),
        (
            "kind = \"waypoints\"\npoints = [[3.0, 3.0], [4.0, 3.0]]\nspeed = 6.0",
            "obstacles[0].motion.speed: must be a speed above 0 and at most 5 m/s, got 6",
        ),
        (
            "kind = \"waypoints\"\npoints = [[3.0, 3.0], [4.0, 3.0]]\nspeed = nan",
            "obstacles[0].motion.speed",
        ),
        (
            "kind = \"waypoints\"\npoints = [[3.0, 3.0]]\nspeed = 1.0",
            "obstacles[0].motion.points: a path needs at least 2 waypoints, got 1",
        ),
        (
            "kind = \"waypoints\"\npoints = [[3.0, 3.0], [7.0, 3.0]]\nspeed = 1.0",
            "obstacles[0].motion.points[1]: (7, 3) is outside the 6 x 6 m arena",
        ),
        (
            "kind = \"waypoints\"\npoints = [[2.0, 3.0], [4.0, 3.0]]\nspeed = 1.0",
            "obstacles[0].motion.points[0]: a mover starts at its first waypoint",
        ),
        (
            "kind = \"waypoints\"\npoints = [[3.0, 3.0], [3.0, 3.0]]\nspeed = 1.0",
            "obstacles[0].motion.points: the waypoints are all the same point",
        ),
        (
            "kind = \"waypoints\"\npoints = [[3.0, 3.0], [1.0, 1.0]]\nspeed = 1.0",
            "obstacles[0].motion.points: the path from points[0] to points[1] passes over the robot's start (1, 1)",
        ),
        (
            "kind = \"waypoints\"\npoints = [[3.0, 3.0], [3.0, 2.0], [0.4, 1.0]]\nspeed = 1.0\nmode = \"loop\"",
            "obstacles[0].motion.points: the path from points[1] to points[2] passes over",
        ),
        (
            "kind = \"bounce\"\nvelocity = [0.0, 0.0]",
            "obstacles[0].motion.velocity: must be nonzero",
        ),
        (
            "kind = \"bounce\"\nvelocity = [inf, 0.0]",
            "obstacles[0].motion.velocity: must be finite",
        ),
        (
            "kind = \"bounce\"\nvelocity = [4.0, 4.0]",
            "obstacles[0].motion.velocity: its speed 5.656854 m/s is above the cap of 5 m/s",
        ),
        (
            "kind = \"random_walk\"\nspeed = 1.0\nturn_sd_deg = -1.0",
            "obstacles[0].motion.turn_sd_deg: must be a finite number of degrees",
        ),
        (
            "kind = \"orbit\"\nspeed = 1.0",
            "unknown variant `orbit`, expected one of `waypoints`, `bounce`, `random_walk`",
        ),
        (
            "kind = \"waypoints\"\npoints = [[3.0, 3.0], [4.0, 3.0]]\nspeed = 1.0\nmode = \"reverse\"",
            "unknown variant `reverse`, expected `loop` or `pingpong`",
        ),
        (
            "kind = \"bounce\"\nvelocity = [1.0, 0.0]\nspeed = 2.0",
            "unknown field `speed`",
        ),
    ];
    for (motion, want) in cases {
        let message = refusal(&format!("{circle}{motion}\n"));
        assert!(message.contains(want), "{motion:?}: {message}");
        assert!(!message.contains('\n'), "{message}");
    }
    // A reflecting mover caught inside a wall or a static obstacle could never get out.
    let message = refusal(
        "shape = \"circle\"\ncenter = [3.0, 3.0]\nradius = 0.5\n\
         [[obstacles]]\nshape = \"circle\"\ncenter = [3.4, 3.0]\nradius = 0.2\n\
         [obstacles.motion]\nkind = \"bounce\"\nvelocity = [1.0, 0.0]\n",
    );
    assert!(
        message.contains("obstacles[1] (circle): a bounce mover must start clear of the static obstacles it bounces off, and it touches obstacles[0] (circle)"),
        "{message}"
    );
    let message = refusal(
        "shape = \"box\"\ncenter = [5.9, 3.0]\nhalf_extents = [0.2, 0.2]\n\
         [obstacles.motion]\nkind = \"random_walk\"\nspeed = 1.0\n",
    );
    assert!(
        message.contains(
            "obstacles[0] (box): a random_walk mover must start clear of the arena's walls"
        ),
        "{message}"
    );
}

#[test]
fn a_map_with_movers_round_trips_through_toml() {
    let map = walkers(2);
    let again = Map::from_toml_str(&map.to_toml_string(), "again").unwrap();
    assert_eq!(again, map);
    assert!(map.to_toml_string().contains("kind = \"random_walk\""));
}

/// A bouncing wall mover sliding along its own length at about 3 m/s passes through the
/// arena's left wall instead of reflecting off it (found by `fuzzed_motion_tables_never_panic`
/// with a random seed; the same happens at -3.98 m/s after a bounce on the right wall).
#[test]
#[ignore = "known bug: a fast wall mover's cast misses the arena wall it slides into"]
fn a_fast_wall_mover_bounces_off_the_arena_wall_it_slides_into() {
    let map = room(
        [1.0, 1.0],
        "[[obstacles]]\nshape = \"wall\"\nfrom = [2.5, 3.0]\nto = [3.5, 3.0]\nthickness = 0.1\n\
         [obstacles.motion]\nkind = \"bounce\"\nvelocity = [3.138, 0.0268]\n",
    )
    .unwrap();
    let mut env = Env::new(&map, &EnvConfig::default()).unwrap();
    for k in 0..60 {
        env.step(Action::ALL[k % 5]).unwrap();
        for p in positions(&env) {
            assert!((0.0..=6.0).contains(&p[0]), "step {k}: {p:?}");
        }
    }
}

proptest! {
    #![proptest_config(common::fuzz_config(300))]

    /// Random motion tables, valid or not, are refused in one line or step without panicking,
    /// the movers staying inside the arena.
    #[test]
    fn fuzzed_motion_tables_never_panic(
        kind in prop::sample::select(vec!["waypoints", "bounce", "random_walk", "spin"]),
        speed in prop::sample::select(vec![-1.0f32, 0.0, 0.05, 0.7, 4.9, 5.0, 5.1, f32::NAN, f32::INFINITY]),
        points in prop::collection::vec((-1.0f32..7.0, -1.0f32..7.0), 0..5),
        velocity in (-6.0f32..6.0, -6.0f32..6.0),
        shape in 0usize..4,
        steps in 1usize..200,
    ) {
        let body = [
            "shape = \"circle\"\ncenter = [3.0, 3.0]\nradius = 0.25\n",
            "shape = \"box\"\ncenter = [3.0, 3.0]\nhalf_extents = [0.3, 0.1]\nangle = 0.7\n",
            "shape = \"polygon\"\npoints = [[2.8, 2.8], [3.2, 2.8], [3.0, 3.4]]\n",
            "shape = \"wall\"\nfrom = [2.5, 3.0]\nto = [3.5, 3.0]\nthickness = 0.1\n",
        ][shape];
        let start = Map::from_toml_str(
            &format!("name = \"a\"\n[arena]\nwidth = 6.0\nheight = 6.0\n[start]\nx = 1.0\ny = 1.0\n[[obstacles]]\n{body}"),
            "a",
        ).unwrap().obstacles[0].reference_point();
        let mut path = vec![format!("[{}, {}]", start[0], start[1])];
        path.extend(points.iter().map(|(x, y)| format!("[{x}, {y}]")));
        let number = |v: f32| if v.is_nan() { "nan".to_string() } else if v.is_infinite() { "inf".to_string() } else { format!("{v:?}") };
        let motion = format!(
            "[obstacles.motion]\nkind = \"{kind}\"\n{}",
            match kind {
                "waypoints" => format!("points = [{}]\nspeed = {}\n", path.join(", "), number(speed)),
                "bounce" => format!("velocity = [{}, {}]\n", velocity.0, velocity.1),
                _ => format!("speed = {}\n", number(speed)),
            }
        );
        match room([1.0, 1.0], &format!("[[obstacles]]\n{body}{motion}")) {
            Err(message) => prop_assert!(!message.contains('\n'), "{}", message),
            Ok(map) => {
                let mut env = Env::new(&map, &EnvConfig::default()).unwrap();
                for k in 0..steps {
                    env.step(Action::ALL[k % 5]).unwrap();
                    for p in positions(&env) {
                        prop_assert!((0.0..=6.0).contains(&p[0]) && (0.0..=6.0).contains(&p[1]), "{:?}", p);
                    }
                }
            }
        }
    }
}
