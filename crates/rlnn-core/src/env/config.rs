//! The MDP's settings: the robot, its sensors, the rewards of eq. 5 and what a collision does.

use serde::{Deserialize, Serialize};

use super::actions::{ActionConfig, ActionKind};
use super::reward::RewardConfig;
use crate::observation::{EntrySource, ObservationConfig, ObservationEntry, ObservationLayout};
use crate::sensors::SensorConfig;
use crate::task::TaskConfig;
use crate::world::Action;
use crate::world::RobotConfig;
use crate::{KeyDocs, Result, refuse_if};

/// The most robots one world holds. Swarm studies simulate tens to hundreds of robots; every
/// robot casts its sensors each step and, with independent learners, has its own network and
/// replay buffer, so a thousand is past real use while a world of them still fits in memory.
pub const MAX_ROBOTS: usize = 1_000;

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

    /// The name, source, sensor angle, unit and scale of every entry of the sensor part, in
    /// order.
    pub fn observation_layout(&self) -> ObservationLayout {
        ObservationLayout::of_sensors(&self.sensors, &self.observation)
    }

    /// Entries of the whole observation under `task`: the sensor part, the task's entries, then
    /// the last action's (`env.observation.last_action`).
    pub fn observation_len_with(&self, task: &TaskConfig) -> usize {
        self.observation_len() + task.observation_entries() + self.last_action_entries()
    }

    /// Every entry of the whole observation under `task`, in the order of
    /// [`EnvConfig::observation_len_with`].
    pub fn observation_layout_with(&self, task: &TaskConfig) -> ObservationLayout {
        let mut layout = self.observation_layout();
        layout.entries.extend(task.layout_entries());
        layout.entries.extend(self.last_action_layout());
        layout
    }

    /// Entries of the last action: one per discrete action, or two continuous numbers; 0
    /// without `env.observation.last_action`.
    pub fn last_action_entries(&self) -> usize {
        if !self.observation.last_action {
            return 0;
        }
        match self.actions.kind {
            ActionKind::Continuous => 2,
            ActionKind::Discrete if self.actions.list.is_empty() => Action::COUNT,
            ActionKind::Discrete => self.actions.list.len(),
        }
    }

    fn last_action_layout(&self) -> Vec<ObservationEntry> {
        if !self.observation.last_action {
            return Vec::new();
        }
        let entry = |name: &str, scale: &str, low| ObservationEntry {
            name: format!("last_{name}"),
            source: EntrySource::Action,
            reading: None,
            age: 0,
            angle_deg: None,
            unit: "1".to_string(),
            scale: scale.to_string(),
            low,
            high: 1.0,
        };
        let one_hot = "1 if it was the action taken last step, else 0; 0 after a reset";
        match self.actions.kind {
            ActionKind::Continuous => self
                .actions
                .mode
                .components()
                .iter()
                .map(|c| {
                    entry(
                        c,
                        "last step's number, clipped to [-1, 1]; 0 after a reset",
                        -1.0,
                    )
                })
                .collect(),
            ActionKind::Discrete if self.actions.list.is_empty() => Action::ALL
                .iter()
                .map(|a| entry(&a.name().to_lowercase().replace(' ', "_"), one_hot, 0.0))
                .collect(),
            ActionKind::Discrete => self
                .actions
                .list
                .iter()
                .map(|a| entry(&a.name, one_hot, 0.0))
                .collect(),
        }
    }
}
