//! The MDP: rewards per action class (eq. 5), the return to start after a collision, the other
//! collision responses, and determinism.

use rlnn_core::env::{Action, CollisionResponse, Env, EnvConfig};
use rlnn_core::world::{Map, Pose2};

fn map() -> Map {
    Map::builtin("paper").unwrap()
}

#[test]
fn rewards_follow_eq5() {
    let mut env = Env::new(&map(), &EnvConfig::default()).unwrap();
    for (action, reward) in [
        (Action::Forward, 0.02),
        (Action::RightForward, 0.02),
        (Action::LeftForward, 0.02),
        (Action::RightRotation, -0.01),
        (Action::LeftRotation, -0.01),
    ] {
        let (_, out) = env.step(action).unwrap();
        assert!(!out.collided);
        assert_eq!(out.reward, reward, "{action:?}");
    }
}

/// Drive into the left wall from the start (1, 1): turn to face -x, then go forward.
fn drive_into_wall(env: &mut Env) -> Vec<rlnn_core::env::StepOutcome> {
    let mut outcomes = Vec::new();
    for _ in 0..22 {
        outcomes.push(env.step(Action::LeftRotation).unwrap().1);
    }
    for _ in 0..40 {
        let (_, out) = env.step(Action::Forward).unwrap();
        outcomes.push(out);
        if out.collided {
            break;
        }
    }
    outcomes
}

#[test]
fn a_collision_costs_one_and_sends_the_robot_to_start() {
    let map = map();
    let mut env = Env::new(&map, &EnvConfig::default()).unwrap();
    let outcomes = drive_into_wall(&mut env);
    let last = outcomes.last().unwrap();
    assert!(last.collided, "never reached the wall");
    assert_eq!(last.reward, -1.0);
    assert!(!last.terminated);
    assert_eq!(last.pose, map.start);
    assert_eq!(env.pose(), map.start);
    let at = last.collision_pose.unwrap();
    // It collided near the wall, 0.25 m (its radius) plus less than one step from x = 0.
    assert!(at.x > 0.25 && at.x < 0.31, "{at:?}");
    assert!(env.robot_fits(at));
}

#[test]
fn other_collision_responses() {
    let map = map();
    for response in [
        CollisionResponse::StayInPlace,
        CollisionResponse::EndEpisode,
    ] {
        let config = EnvConfig {
            on_collision: response,
            ..EnvConfig::default()
        };
        let mut env = Env::new(&map, &config).unwrap();
        let outcomes = drive_into_wall(&mut env);
        let last = outcomes.last().unwrap();
        assert!(last.collided);
        assert_eq!(
            last.pose,
            last.collision_pose.unwrap(),
            "{response:?}: the move is refused"
        );
        assert_eq!(last.terminated, response == CollisionResponse::EndEpisode);
        env.reset(None);
        assert_eq!(env.pose(), map.start);
        assert_eq!(env.steps(), 0);
    }
}

#[test]
fn same_actions_same_results_bit_for_bit() {
    let map = map();
    let mut config = EnvConfig::default();
    config.sensors.noise_std = 0.02;
    let run = || {
        let mut env = Env::new(&map, &config).unwrap();
        env.reset(Some(42));
        let mut trace = Vec::new();
        for i in 0..3000u32 {
            let a = Action::ALL[((i.wrapping_mul(2654435761)) >> 29) as usize % 5];
            let (obs, out) = env.step(a).unwrap();
            trace.push((
                obs.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                out.reward.to_bits(),
                out.collided,
                out.pose.x.to_bits(),
                out.pose.y.to_bits(),
            ));
        }
        trace
    };
    assert_eq!(run(), run());
}

#[test]
fn set_pose_refuses_overlaps() {
    let mut env = Env::new(&map(), &EnvConfig::default()).unwrap();
    // Obstacle 4 of the paper map is a disc of radius 0.4 at (3, 3).
    assert!(!env.set_pose(Pose2::new(3.0, 3.5, 0.0)));
    assert!(env.set_pose(Pose2::new(3.0, 3.7, 0.0)));
}
