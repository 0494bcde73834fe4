//! The differential-drive robot: its geometry, its five actions, and exact arc kinematics.

use serde::{Deserialize, Serialize};

use super::pose::Pose2;
use crate::{Error, KeyDocs, Real, Result, refuse_if};

/// The five motion patterns of paper 4.1 / Figure 5(b), in the paper's order. The learner's
/// action index is the discriminant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Action {
    /// Both wheels forward at full speed.
    Forward = 0,
    /// Forward while turning right (clockwise).
    RightForward = 1,
    /// Forward while turning left (counter-clockwise).
    LeftForward = 2,
    /// Turn right in place.
    RightRotation = 3,
    /// Turn left in place.
    LeftRotation = 4,
}

impl Action {
    /// All actions, in index order.
    pub const ALL: [Action; 5] = [
        Action::Forward,
        Action::RightForward,
        Action::LeftForward,
        Action::RightRotation,
        Action::LeftRotation,
    ];
    /// Number of actions.
    pub const COUNT: usize = 5;

    /// The action with this index, or an error naming the valid range.
    pub fn from_index(index: usize) -> Result<Action> {
        Action::ALL.get(index).copied().ok_or_else(|| {
            Error::InvalidArgument(format!("action {index} is out of range: actions are 0..=4 (FORWARD, RIGHT FORWARD, LEFT FORWARD, RIGHT ROTATION, LEFT ROTATION)"))
        })
    }

    /// Index of the action (0..5).
    pub fn index(self) -> usize {
        self as usize
    }

    /// Whether the paper rewards it as a forward move (eq. 5) rather than a rotation.
    pub fn is_forward(self) -> bool {
        matches!(
            self,
            Action::Forward | Action::RightForward | Action::LeftForward
        )
    }

    /// The paper's name for it.
    pub fn name(self) -> &'static str {
        [
            "FORWARD",
            "RIGHT FORWARD",
            "LEFT FORWARD",
            "RIGHT ROTATION",
            "LEFT ROTATION",
        ][self.index()]
    }
}

/// Wheel angular speeds `[left, right]` in rad/s for each action, held for one control step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, KeyDocs)]
#[serde(deny_unknown_fields, default)]
pub struct WheelSpeeds {
    /// FORWARD: 5 rad/s on 0.1 m wheels, 5 cm per step.
    pub forward: [Real; 2],
    /// RIGHT FORWARD: inner wheel at half speed, 3.75 cm and 4.1 degrees per step.
    pub right_forward: [Real; 2],
    /// LEFT FORWARD: mirror of RIGHT FORWARD.
    pub left_forward: [Real; 2],
    /// RIGHT ROTATION: turns 8.2 degrees in place per step.
    pub right_rotation: [Real; 2],
    /// LEFT ROTATION: mirror of RIGHT ROTATION.
    pub left_rotation: [Real; 2],
}

impl Default for WheelSpeeds {
    /// 5 rad/s on a 0.1 m wheel is 0.5 m/s: FORWARD covers 5 cm in a 0.1 s step (a tenth of
    /// the robot's diameter, so a step can never jump over an obstacle). The turning forward
    /// moves slow the inner wheel to half (3.75 cm along an arc, turning 4.1 degrees); rotations
    /// spin the wheels at +-2.5 rad/s, turning 8.2 degrees in place.
    fn default() -> Self {
        WheelSpeeds {
            forward: [5.0, 5.0],
            right_forward: [5.0, 2.5],
            left_forward: [2.5, 5.0],
            right_rotation: [2.5, -2.5],
            left_rotation: [-2.5, 2.5],
        }
    }
}

impl WheelSpeeds {
    /// `[left, right]` for an action.
    pub fn of(&self, action: Action) -> [Real; 2] {
        match action {
            Action::Forward => self.forward,
            Action::RightForward => self.right_forward,
            Action::LeftForward => self.left_forward,
            Action::RightRotation => self.right_rotation,
            Action::LeftRotation => self.left_rotation,
        }
    }
}

/// The robot's geometry and drive (paper 4.2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, KeyDocs)]
#[serde(deny_unknown_fields, default)]
pub struct RobotConfig {
    /// Body diameter in metres [4.2: 0.5].
    pub diameter: Real,
    /// Distance between the wheels in metres [4.2: 0.35].
    pub wheelbase: Real,
    /// Wheel diameter in metres [4.2: 0.2].
    pub wheel_diameter: Real,
    /// Duration of one control step in seconds (wheel speeds are held for it).
    ///
    /// Not in the paper; 0.1 s, a 10 Hz controller.
    pub step_seconds: Real,
    /// Wheel angular speeds [left, right] in rad/s per action [4.1, Figure 5b].
    pub wheel_speeds: WheelSpeeds,
}

impl Default for RobotConfig {
    fn default() -> Self {
        RobotConfig {
            diameter: 0.5,
            wheelbase: 0.35,
            wheel_diameter: 0.2,
            step_seconds: 0.1,
            wheel_speeds: WheelSpeeds::default(),
        }
    }
}

impl RobotConfig {
    /// Body radius in metres.
    pub fn radius(&self) -> Real {
        self.diameter * 0.5
    }

    /// Linear (m/s) and angular (rad/s, counter-clockwise) body velocity of an action.
    pub fn body_velocity(&self, action: Action) -> (Real, Real) {
        self.wheels_velocity(self.wheel_speeds.of(action))
    }

    /// Linear (m/s) and angular (rad/s, counter-clockwise) body velocity of wheel speeds
    /// `[left, right]` in rad/s.
    pub fn wheels_velocity(&self, [left, right]: [Real; 2]) -> (Real, Real) {
        let r = self.wheel_diameter * 0.5;
        (
            (left + right) * r * 0.5,
            (right - left) * r / self.wheelbase,
        )
    }

    /// The pose after holding `action` for one step from `pose`, integrated exactly: wheel
    /// speeds held constant move a differential drive along a circular arc (or a line).
    pub fn advance(&self, pose: Pose2, action: Action) -> Pose2 {
        self.advance_wheels(pose, self.wheel_speeds.of(action))
    }

    /// The pose after holding wheel speeds `[left, right]` (rad/s) for one step from `pose`,
    /// integrated exactly as [`RobotConfig::advance`]: every action, discrete or continuous,
    /// moves the robot through this one function.
    pub fn advance_wheels(&self, pose: Pose2, wheels: [Real; 2]) -> Pose2 {
        let (v, w) = self.wheels_velocity(wheels);
        let dt = self.step_seconds;
        let dtheta = w * dt;
        let (sin0, cos0) = pose.theta.sin_cos();
        let (dx, dy) = if dtheta.abs() < 1e-6 {
            // The arc's radius v/w is unbounded: the straight line is the exact limit.
            (v * dt * cos0, v * dt * sin0)
        } else {
            let (sin1, cos1) = (pose.theta + dtheta).sin_cos();
            let radius = v / w;
            (radius * (sin1 - sin0), -radius * (cos1 - cos0))
        };
        Pose2 {
            x: pose.x + dx,
            y: pose.y + dy,
            theta: wrap_angle(pose.theta + dtheta),
        }
    }

    /// Check every value; errors name the key under `prefix` (e.g. `env.robot`).
    pub fn validate(&self, prefix: &str) -> Result<()> {
        for (key, v) in [
            ("diameter", self.diameter),
            ("wheelbase", self.wheelbase),
            ("wheel_diameter", self.wheel_diameter),
            ("step_seconds", self.step_seconds),
        ] {
            refuse_if(
                !(v.is_finite() && v > 0.0),
                format!("{prefix}.{key}"),
                || format!("must be a positive finite number, got {v}"),
            )?;
        }
        for action in Action::ALL {
            self.check_wheels(
                &format!("{prefix}.wheel_speeds"),
                action.name(),
                self.wheel_speeds.of(action),
            )?;
        }
        Ok(())
    }

    /// Check the wheel speeds `[left, right]` of the action `name`: finite, and a step of them
    /// short enough for end-pose collision tests; errors name `key`.
    pub(crate) fn check_wheels(&self, key: &str, name: &str, speeds: [Real; 2]) -> Result<()> {
        refuse_if(!speeds.iter().all(|s| s.is_finite()), key, || {
            format!("{name} speeds must be finite, got {speeds:?}")
        })?;
        // End-pose collision tests need steps shorter than the robot's radius, or a step
        // could carry the body past a thin obstacle.
        let (v, _) = self.wheels_velocity(speeds);
        let travel = v.abs() * self.step_seconds;
        refuse_if(travel >= self.radius(), key, || {
            format!(
                "{name} moves {travel:.3} m per step, more than the robot's radius {}; lower the speed or step_seconds",
                self.radius()
            )
        })
    }
}

/// The angle in (-pi, pi].
pub fn wrap_angle(theta: Real) -> Real {
    use std::f32::consts::{PI, TAU};
    let mut a = theta % TAU;
    if a <= -PI {
        a += TAU;
    } else if a > PI {
        a -= TAU;
    }
    a
}
