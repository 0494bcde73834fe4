//! Several robots in one world (issue 16): one robot is the single-robot env bit for bit, two
//! robots driving at each other collide at the analytic step, a robot's sensors read another
//! robot where it is, a collided robot takes the nearest free start or stays, a resumed swarm
//! continues exactly, and bad starts and robot counts are refused in one line.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use rlnn_core::env::{Action, CollisionResponse, Env, EnvConfig};
use rlnn_core::swarm::Swarm;
use rlnn_core::world::{Map, Pose2};

fn hall(starts: &[[f32; 3]], extra: &str) -> Result<Map, String> {
    let mut text = String::from("name = \"hall\"\n[arena]\nwidth = 10.0\nheight = 4.0\n");
    for [x, y, theta] in starts {
        text += &format!("[[starts]]\nx = {x}\ny = {y}\ntheta = {theta}\n");
    }
    text += extra;
    Map::from_toml_str(&text, "hall").map_err(|e| e.to_string())
}

fn single_rays() -> EnvConfig {
    let mut config = EnvConfig::default();
    config.sensors.beam_rays = 1;
    config.sensors.noise_std = 0.0;
    config
}

#[test]
fn one_robot_is_the_single_robot_env_bit_for_bit() {
    for name in ["paper", "warehouse"] {
        let map = Map::builtin(name).unwrap();
        let config = EnvConfig::default();
        let mut env = Env::new(&map, &config).unwrap();
        let mut swarm = Swarm::new(&map, &config, 1).unwrap();
        env.reset(Some(7));
        swarm.reset(Some(7));
        let mut rng = Pcg64::seed_from_u64(3);
        let mut collisions = 0;
        for step in 0..3000 {
            let a = rng.random_range(0..Action::COUNT);
            let (obs, out) = env.step(Action::ALL[a]).unwrap();
            let obs = obs.to_vec();
            let got = swarm.step(&[a]).unwrap()[0];
            assert_eq!(got.reward, out.reward, "{name} step {step}");
            assert_eq!(got.collided, out.collided, "{name} step {step}");
            assert!(!got.robot_collision);
            assert_eq!(got.pose, out.pose, "{name} step {step}");
            assert_eq!(swarm.observation(0), &obs[..], "{name} step {step}");
            collisions += out.collided as usize;
        }
        assert!(collisions > 0, "{name}: no collision to compare");
    }
}

#[test]
fn two_robots_driving_at_each_other_collide_at_the_analytic_step() {
    let (a, b) = (3.0_f32, 7.05_f32);
    let map = hall(&[[a, 2.0, 0.0], [b, 2.0, std::f32::consts::PI]], "").unwrap();
    let config = single_rays();
    let mut swarm = Swarm::new(&map, &config, 2).unwrap();
    let radius = config.robot.radius();
    // Each forward step moves a robot by the same distance; robot 0 moves first in a step.
    let d = config
        .robot
        .advance(Pose2::new(a, 2.0, 0.0), Action::Forward)
        .x
        - a;
    let gap_after = |moves: u32| (b - a) - moves as f32 * d;
    let expected = (1..)
        .find(|&s: &u32| gap_after(2 * s - 1) < 2.0 * radius || gap_after(2 * s) < 2.0 * radius)
        .unwrap();
    let forward = Action::Forward as usize;
    for step in 1..=expected {
        let out = swarm.step(&[forward, forward]).unwrap().to_vec();
        if step < expected {
            assert!(!out[0].collided && !out[1].collided, "step {step}: {out:?}");
        } else {
            for (k, o) in out.iter().enumerate() {
                assert!(o.collided && o.robot_collision, "robot {k}: {o:?}");
                assert_eq!(o.reward, config.reward.collision);
                assert_eq!(
                    o.pose,
                    swarm.starts()[k],
                    "robot {k} went back to its start"
                );
            }
        }
    }
    assert!(expected > 3, "the robots started {expected} steps apart");
}

#[test]
fn a_robots_sensors_read_another_robot_at_the_right_distance() {
    let map = hall(&[[3.0, 2.0, 0.0], [6.0, 2.0, 0.0]], "").unwrap();
    let config = single_rays();
    // Robot 0 turned so that its first sensor looks along +x, at robot 1.
    let front = 0;
    let turn = -config.sensors.angles_deg[front].to_radians();
    let mut swarm = Swarm::new(&map, &config, 2).unwrap();
    assert!(swarm.set_pose(0, Pose2::new(3.0, 2.0, turn)));
    let radius = config.robot.radius();
    for gap in [0.1_f32, 0.35, 0.6] {
        assert!(swarm.set_pose(1, Pose2::new(3.0 + 2.0 * radius + gap, 2.0, turn)));
        let seen = swarm.sensor_distances(0)[front];
        assert!((seen - gap).abs() < 1e-4, "gap {gap}: read {seen}");
        // Robot 1, turned the same way, looks away from robot 0: that sensor sees farther.
        assert!(swarm.sensor_distances(1)[front] > gap);
    }
    // Robots cannot be placed into each other.
    assert!(!swarm.set_pose(1, Pose2::new(3.0 + radius, 2.0, 0.0)));
}

#[test]
fn a_collided_robot_takes_the_nearest_free_start_or_stays_where_it_was() {
    // Robot 0 faces the left wall, one forward move from it. Starts: A (robot 0's), B and C
    // 0.6 m apart to its right, B nearer to A.
    let starts = [[1.0, 2.0, 0.0], [2.0, 2.0, 0.0], [2.6, 2.0, 0.0]];
    let map = hall(&starts, "").unwrap();
    let config = single_rays();
    let radius = config.robot.radius();
    let near_wall = Pose2::new(radius + 0.01, 1.0, std::f32::consts::PI);
    let forward = Action::Forward as usize;
    let still = Action::LeftRotation as usize;

    // Robot 1 stands on A: robot 0 goes to B, the free start nearest A.
    let mut swarm = Swarm::new(&map, &config, 3).unwrap();
    assert!(swarm.set_pose(0, near_wall));
    assert!(swarm.set_pose(1, Pose2::new(1.0, 2.0, 0.0)));
    assert!(swarm.set_pose(2, Pose2::new(5.0, 2.0, 0.0)));
    let out = swarm.step(&[forward, still, still]).unwrap()[0];
    assert!(out.collided && !out.robot_collision);
    assert_eq!(out.pose, Pose2::new(2.0, 2.0, 0.0), "robot 0 took B");

    // Robot 1 on A and robot 2 between B and C, touching both: no start is free, robot 0
    // stays where it collided from.
    let mut swarm = Swarm::new(&map, &config, 3).unwrap();
    assert!(swarm.set_pose(0, near_wall));
    assert!(swarm.set_pose(1, Pose2::new(1.0, 2.0, 0.0)));
    assert!(swarm.set_pose(2, Pose2::new(2.3, 2.0, 0.0)));
    let out = swarm.step(&[forward, still, still]).unwrap()[0];
    assert!(out.collided);
    assert_eq!(out.collision_pose, Some(near_wall));
    assert_eq!(out.pose.x, near_wall.x);
    assert_eq!(out.pose.y, near_wall.y);

    // Its own start free: it goes home.
    let mut swarm = Swarm::new(&map, &config, 3).unwrap();
    assert!(swarm.set_pose(0, near_wall));
    let out = swarm.step(&[forward, still, still]).unwrap()[0];
    assert_eq!(out.pose, Pose2::new(1.0, 2.0, 0.0));
}

#[test]
fn stay_in_place_keeps_both_robots_where_they_were() {
    let map = hall(&[[3.0, 2.0, 0.0], [3.6, 2.0, std::f32::consts::PI]], "").unwrap();
    let mut config = single_rays();
    config.on_collision = CollisionResponse::StayInPlace;
    let mut swarm = Swarm::new(&map, &config, 2).unwrap();
    let forward = Action::Forward as usize;
    let mut hit = false;
    for _ in 0..20 {
        let out = swarm.step(&[forward, forward]).unwrap().to_vec();
        if out[0].collided {
            hit = true;
            assert!(out[1].collided && out[0].robot_collision && out[1].robot_collision);
            assert_eq!(out[0].pose, out[0].collision_pose.unwrap());
        }
        let gap = (swarm.pose(0).x - swarm.pose(1).x).abs();
        assert!(
            gap >= 2.0 * config.robot.radius(),
            "the robots overlap: {gap}"
        );
    }
    assert!(hit);
}

#[test]
fn a_resumed_swarm_continues_as_one_never_stopped() {
    let starts = [
        [1.0, 1.0, 0.0],
        [9.0, 1.0, 3.1],
        [1.0, 3.0, 0.0],
        [9.0, 3.0, 3.1],
    ];
    let walker = "[[obstacles]]\nshape = \"circle\"\ncenter = [5.0, 2.0]\nradius = 0.3\n[obstacles.motion]\nkind = \"random_walk\"\nspeed = 0.4\n";
    let map = hall(&starts, walker).unwrap();
    let config = EnvConfig::default();
    let run = |stop_at: Option<usize>| {
        let mut swarm = Swarm::new(&map, &config, 4).unwrap();
        swarm.reset(Some(11));
        let mut rng = Pcg64::seed_from_u64(5);
        let mut log = Vec::new();
        for step in 0..2000 {
            if Some(step) == stop_at {
                let state = swarm.state();
                swarm = Swarm::new(&map, &config, 4).unwrap();
                swarm.restore(&state).unwrap();
            }
            let actions: Vec<usize> = (0..4).map(|_| rng.random_range(0..Action::COUNT)).collect();
            let out = swarm.step(&actions).unwrap().to_vec();
            log.push((
                out,
                (0..4)
                    .map(|k| swarm.observation(k).to_vec())
                    .collect::<Vec<_>>(),
            ));
        }
        log
    };
    let whole = run(None);
    let robot_hits: usize = whole
        .iter()
        .map(|(o, _)| o.iter().filter(|x| x.robot_collision).count())
        .sum();
    assert!(robot_hits > 0, "the robots never met");
    assert_eq!(whole, run(Some(777)));
}

#[test]
fn bad_starts_and_robot_counts_are_refused_in_one_line() {
    let cases: [(&[[f32; 3]], &str, &str); 4] = [
        (&[[1.0, 1.0, 0.0], [1.3, 1.0, 0.0]], "", "starts[1]"),
        (&[[1.0, 1.0, 0.0], [9.9, 1.0, 0.0]], "", "starts[1]"),
        (&[[1.0, 1.0, 0.0], [5.0, 3.9, 0.0]], "", "starts[1]"),
        (
            &[[1.0, 1.0, 0.0], [5.0, 2.0, 0.0]],
            "[[obstacles]]\nshape = \"circle\"\ncenter = [5.2, 2.0]\nradius = 0.3\n",
            "starts[1]",
        ),
    ];
    for (starts, extra, key) in cases {
        let message = hall(starts, extra).unwrap_err();
        assert!(message.contains(key), "{message}");
        assert_eq!(message.lines().count(), 1, "{message}");
    }
    let map = hall(&[[1.0, 1.0, 0.0], [5.0, 1.0, 0.0]], "").unwrap();
    for robots in [0, 3] {
        let message = Swarm::new(&map, &EnvConfig::default(), robots)
            .err()
            .unwrap()
            .to_string();
        assert!(message.contains("robots"), "{message}");
        assert_eq!(message.lines().count(), 1, "{message}");
    }
    let paper = Map::builtin("paper").unwrap();
    assert!(Swarm::new(&paper, &EnvConfig::default(), 2).is_err());
    let mut swarm = Swarm::new(&map, &EnvConfig::default(), 2).unwrap();
    assert!(swarm.step(&[0]).is_err(), "one action for two robots");
    assert!(swarm.step(&[0, 9]).is_err(), "an action out of range");
}
