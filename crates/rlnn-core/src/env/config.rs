//! The MDP's settings: the robot, its sensors, the rewards of eq. 5 and what a collision does.

use serde::{Deserialize, Serialize};

use super::actions::ActionConfig;
use crate::observation::{ObservationConfig, ObservationLayout};
use crate::sensors::SensorConfig;
use crate::world::{Action, RobotConfig};
use crate::{KeyDocs, Real, Result, refuse_if};

/// The most robots one world holds. Swarm studies simulate tens to hundreds of robots; every
/// robot casts its sensors each step and, with independent learners, has its own network and
/// replay buffer, so a thousand is past real use while a world of them still fits in memory.
pub const MAX_ROBOTS: usize = 1_000;

/// Rewards of paper eq. 5, per action.
///
/// Eq. 5 pays "0.02 for forward action" and "-0.01 for rotation action" without saying which of
/// the five motion patterns count as forward: `forward` and `rotation` set the classes, and the
/// optional per-action keys override them for one action (absent: the class's value).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, KeyDocs)]
#[serde(deny_unknown_fields, default)]
pub struct RewardConfig {
    /// For FORWARD, and RIGHT FORWARD and LEFT FORWARD unless set apart [eq. 5: +0.02 for forward
    /// action].
    pub forward: Real,
    /// For RIGHT ROTATION and LEFT ROTATION unless set apart [eq. 5: -0.01 for rotation action].
    pub rotation: Real,
    /// For a collision, instead of the above [eq. 5: -1.00].
    ///
    /// A collision is a move that would hit a wall or an obstacle.
    pub collision: Real,
    /// For RIGHT FORWARD (absent: env.reward.forward).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub right_forward: Option<Real>,
    /// For LEFT FORWARD (absent: env.reward.forward).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub left_forward: Option<Real>,
    /// For RIGHT ROTATION (absent: env.reward.rotation).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub right_rotation: Option<Real>,
    /// For LEFT ROTATION (absent: env.reward.rotation).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub left_rotation: Option<Real>,
}

impl Default for RewardConfig {
    fn default() -> Self {
        RewardConfig {
            forward: 0.02,
            rotation: -0.01,
            collision: -1.0,
            right_forward: None,
            left_forward: None,
            right_rotation: None,
            left_rotation: None,
        }
    }
}

impl RewardConfig {
    /// The reward of a move by `action` that does not collide.
    pub fn of(&self, action: Action) -> Real {
        let own = match action {
            Action::Forward => None,
            Action::RightForward => self.right_forward,
            Action::LeftForward => self.left_forward,
            Action::RightRotation => self.right_rotation,
            Action::LeftRotation => self.left_rotation,
        };
        own.unwrap_or(if action.is_forward() {
            self.forward
        } else {
            self.rotation
        })
    }

    /// Every key with its value, absent per-action keys left out: what validation checks.
    fn entries(&self) -> impl Iterator<Item = (&'static str, Real)> {
        [
            ("forward", Some(self.forward)),
            ("rotation", Some(self.rotation)),
            ("collision", Some(self.collision)),
            ("right_forward", self.right_forward),
            ("left_forward", self.left_forward),
            ("right_rotation", self.right_rotation),
            ("left_rotation", self.left_rotation),
        ]
        .into_iter()
        .filter_map(|(k, v)| v.map(|v| (k, v)))
    }
}

/// What happens after a collision.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize, KeyDocs)]
#[serde(rename_all = "kebab-case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum CollisionResponse {
    /// The robot goes back to its start pose and carries on (paper 3.3, step 7).
    #[default]
    ResetToStart,
    /// The move is refused: the robot stays where it was.
    StayInPlace,
    /// The move is refused and the step reports `terminated`; call `reset` to go on.
    EndEpisode,
}

/// Everything about the simulated robot and its rewards.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, KeyDocs)]
#[serde(deny_unknown_fields, default)]
pub struct EnvConfig {
    /// The robot [4.2].
    pub robot: RobotConfig,
    /// The range sensors: the IR ring [4.1] (the default) or a 2D LiDAR.
    pub sensors: SensorConfig,
    /// What the learner sees of its sensors: the newest reading alone (the paper's, the
    /// default), or with older readings and each reading's change (a sense of motion).
    ///
    /// Left out of the resolved config at its default.
    #[serde(skip_serializing_if = "ObservationConfig::is_default")]
    pub observation: ObservationConfig,
    /// The actions: the paper's five motion patterns [4.1] (the default), named wheel-speed
    /// pairs in their place, or continuous wheel commands.
    ///
    /// Left out of the resolved config at the default, so run folders of the paper's actions
    /// read as before it existed.
    #[serde(skip_serializing_if = "ActionConfig::is_default")]
    pub actions: ActionConfig,
    /// Rewards [eq. 5].
    pub reward: RewardConfig,
    /// After a collision: "reset-to-start" [3.3 step 7], "stay-in-place" or "end-episode".
    pub on_collision: CollisionResponse,
    /// Robots in one world, each at its own \[\[starts\]\] pose of the map (absent: 1).
    ///
    /// A training run's count; an [`Env`](super::Env) holds one, a [`crate::swarm::Swarm`]
    /// several. Left out of the resolved config at 1, so one-robot run folders read as before it
    /// existed.
    #[serde(skip_serializing_if = "is_one")]
    pub robots: usize,
}

fn is_one(n: &usize) -> bool {
    *n == 1
}

impl Default for EnvConfig {
    fn default() -> Self {
        EnvConfig {
            robot: RobotConfig::default(),
            sensors: SensorConfig::default(),
            observation: ObservationConfig::default(),
            actions: ActionConfig::default(),
            reward: RewardConfig::default(),
            on_collision: CollisionResponse::default(),
            robots: 1,
        }
    }
}

impl EnvConfig {
    /// Check every value; errors name the key under `prefix` (normally `env`).
    pub fn validate(&self, prefix: &str) -> Result<()> {
        refuse_if(
            self.robots == 0,
            format!("{prefix}.robots"),
            || "must be at least 1, got 0",
        )?;
        refuse_if(self.robots > MAX_ROBOTS, format!("{prefix}.robots"), || {
            format!(
                "is {}, more than {}, the most robots a world holds",
                self.robots, MAX_ROBOTS
            )
        })?;
        self.robot.validate(&format!("{prefix}.robot"))?;
        self.sensors.validate(&format!("{prefix}.sensors"))?;
        self.observation
            .validate(&format!("{prefix}.observation"), self.sensors.readings())?;
        self.actions
            .validate(&format!("{prefix}.actions"), &self.robot)?;
        for (key, v) in self.reward.entries() {
            refuse_if(!v.is_finite(), format!("{prefix}.reward.{key}"), || {
                format!("must be finite, got {v}")
            })?;
            // The per-pattern keys name patterns a custom list replaces.
            refuse_if(
                !self.actions.list.is_empty()
                    && !matches!(key, "forward" | "rotation" | "collision"),
                format!("{prefix}.reward.{key}"),
                || {
                    format!(
                        "names one of the paper's five patterns, which {prefix}.actions.list \
                         replaces; give the list's action its own `reward`"
                    )
                },
            )?;
        }
        Ok(())
    }

    /// Entries per observation: the sensor part ([`ObservationConfig::sensor_len`]), then any
    /// task's. The RLNN's input count follows it.
    pub fn observation_len(&self) -> usize {
        self.observation.sensor_len(self.sensors.readings())
    }

    /// The name, source, sensor angle, unit and scale of every observation entry, in order.
    pub fn observation_layout(&self) -> ObservationLayout {
        ObservationLayout::of_sensors(&self.sensors, &self.observation)
    }
}
