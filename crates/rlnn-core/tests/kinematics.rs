//! Differential-drive kinematics: straight moves, rotations in place and arcs match the
//! closed form for the documented defaults.

use rlnn_core::world::{Action, Pose2, RobotConfig, wrap_angle};

const EPS: f32 = 1e-5;

#[test]
fn forward_moves_along_the_heading_by_five_centimetres() {
    let robot = RobotConfig::default();
    for theta in [0.0f32, 0.7, -2.0, 3.0] {
        let p = robot.advance(Pose2::new(1.0, 2.0, theta), Action::Forward);
        assert!((p.x - (1.0 + 0.05 * theta.cos())).abs() < EPS);
        assert!((p.y - (2.0 + 0.05 * theta.sin())).abs() < EPS);
        assert!((p.theta - theta).abs() < EPS);
    }
}

#[test]
fn rotations_turn_in_place_by_the_documented_angle() {
    let robot = RobotConfig::default();
    // +-2.5 rad/s on 0.1 m wheels, 0.35 m apart, for 0.1 s: 2 * 0.25 / 0.35 * 0.1 rad.
    let expected: f32 = 2.0 * 2.5 * 0.1 / 0.35 * 0.1;
    assert!((expected.to_degrees() - 8.185).abs() < 0.01);
    let start = Pose2::new(3.0, 3.0, 0.5);
    let left = robot.advance(start, Action::LeftRotation);
    let right = robot.advance(start, Action::RightRotation);
    assert_eq!((left.x, left.y), (3.0, 3.0));
    assert_eq!((right.x, right.y), (3.0, 3.0));
    assert!((left.theta - (0.5 + expected)).abs() < EPS);
    assert!((right.theta - (0.5 - expected)).abs() < EPS);
}

#[test]
fn turning_forward_follows_the_exact_arc() {
    let robot = RobotConfig::default();
    let (v, w) = robot.body_velocity(Action::LeftForward);
    assert!((v - 0.375).abs() < EPS && (w - 0.25 / 0.35).abs() < EPS);
    // Many small steps stay on one circle of radius v / w about the instantaneous centre.
    let radius = v / w;
    let start = Pose2::new(4.0, 4.0, 0.0);
    let centre = (
        start.x - radius * start.theta.sin(),
        start.y + radius * start.theta.cos(),
    );
    let mut p = start;
    for step in 1..=200 {
        p = robot.advance(p, Action::LeftForward);
        let r = ((p.x - centre.0).powi(2) + (p.y - centre.1).powi(2)).sqrt();
        assert!(
            (r - radius).abs() < 1e-4,
            "step {step}: off the circle by {}",
            r - radius
        );
        let heading = wrap_angle(w * robot.step_seconds * step as f32);
        assert!((wrap_angle(p.theta - heading)).abs() < 1e-3);
    }
    // RIGHT FORWARD mirrors it.
    let r = robot.advance(start, Action::RightForward);
    let l = robot.advance(start, Action::LeftForward);
    assert!(
        (r.x - l.x).abs() < EPS
            && (r.y + l.y - 2.0 * start.y).abs() < EPS
            && (r.theta + l.theta).abs() < EPS
    );
}

#[test]
fn paper_geometry_and_action_classes() {
    let robot = RobotConfig::default();
    assert_eq!(
        (robot.diameter, robot.wheelbase, robot.wheel_diameter),
        (0.5, 0.35, 0.2)
    );
    let forward: Vec<bool> = Action::ALL.iter().map(|a| a.is_forward()).collect();
    assert_eq!(forward, [true, true, true, false, false]);
    assert!(Action::from_index(5).is_err());
    assert!(
        Action::from_index(5)
            .unwrap_err()
            .to_string()
            .contains("out of range")
    );
}

#[test]
fn angles_wrap_into_minus_pi_pi() {
    use std::f32::consts::PI;
    for a in [-10.0f32, -PI, -3.0, 0.0, 3.0, PI, 7.0, 100.0] {
        let w = wrap_angle(a);
        assert!(w > -PI - EPS && w <= PI + EPS, "{a} -> {w}");
        assert!((w.sin() - a.sin()).abs() < 1e-4 && (w.cos() - a.cos()).abs() < 1e-4);
    }
}

#[test]
fn config_rejects_steps_longer_than_the_radius() {
    let mut robot = RobotConfig {
        step_seconds: 1.0,
        ..RobotConfig::default()
    };
    let err = robot.validate("env.robot").unwrap_err().to_string();
    assert!(
        err.contains("env.robot.wheel_speeds") && err.contains("radius"),
        "{err}"
    );
    robot = RobotConfig {
        wheelbase: f32::NAN,
        ..RobotConfig::default()
    };
    assert!(
        robot
            .validate("env.robot")
            .unwrap_err()
            .to_string()
            .contains("env.robot.wheelbase")
    );
}
