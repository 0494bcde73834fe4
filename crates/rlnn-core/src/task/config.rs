//! The `[task]` table: which task the robot learns, and a goal task's episodes, goals, starts
//! and rewards.

use serde::{Deserialize, Serialize};

use crate::env::{CollisionResponse, EnvConfig};
use crate::observation::{EntrySource, ObservationEntry};
use crate::{KeyDocs, Real, Result, refuse_if};

/// What the robot is asked to do.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize, KeyDocs)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum TaskKind {
    /// The paper's task: move forward and avoid everything, one endless episode [eq. 5].
    #[default]
    Wander,
    /// Point-goal navigation: reach a goal in episodes of at most `max_steps` steps.
    Goal,
}

impl TaskKind {
    /// The name used in configs.
    pub fn name(self) -> &'static str {
        match self {
            TaskKind::Wander => "wander",
            TaskKind::Goal => "goal",
        }
    }
}

/// Where a goal task's goals come from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, KeyDocs)]
#[serde(deny_unknown_fields, default)]
pub struct GoalConfig {
    /// Sample each episode's goal in free space (true), or take one of the map's [[goals]]
    /// (false).
    ///
    /// A sampled goal lies where the robot's disc overlaps no wall or static obstacle, between
    /// `min_distance` and `max_distance` of the episode's start, and a collision-free path joins
    /// the two. It is drawn from a random stream of its own.
    pub sample: bool,
    /// Least straight-line distance in metres from the start to a sampled goal.
    pub min_distance: Real,
    /// Largest straight-line distance in metres from the start to a sampled goal.
    pub max_distance: Real,
    /// Reach radius in metres: the goal is reached when the robot's centre is this close.
    pub radius: Real,
}

impl Default for GoalConfig {
    fn default() -> Self {
        GoalConfig {
            sample: false,
            // From one robot diameter's clear walk up to most of the paper's 8 m room.
            min_distance: 1.0,
            max_distance: 5.0,
            // Habitat's PointNav success distance is 0.2 m for a 0.18 m robot; 0.3 m is a little
            // more than this robot's 0.25 m radius, so reaching means touching the goal.
            radius: 0.3,
        }
    }
}

/// Where a goal task's episodes start.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, KeyDocs)]
#[serde(deny_unknown_fields, default)]
pub struct StartConfig {
    /// Sample each episode's start pose in free space (true), or start at the map's start of
    /// the robot (false).
    ///
    /// A sampled start is a free pose (its disc overlaps nothing, moving obstacles and other
    /// robots included) of uniform heading, drawn from a random stream of its own. Sampled
    /// starts let a map hold more robots (`env.robots`) than it lists [[starts]].
    pub sample: bool,
}

/// A goal task's rewards: every term a key.
///
/// Defaults: the paper's collision penalty of -1 [eq. 5], the same size for reaching, eq. 5's
/// -0.01 of a turn as the time cost, and 5 per metre of progress (a 5 cm step straight at the
/// goal earns 0.25): over 500 epochs on `paper` with sampled goals it reached more goals with
/// fewer collisions than 1 per metre, and learned faster (docs/RESULTS.md, "Goal task").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, KeyDocs)]
#[serde(deny_unknown_fields, default)]
pub struct TaskRewardConfig {
    /// Per metre of progress towards the goal: progress * (d_before - d_after), potential-based
    /// shaping (Ng, Harada and Russell 1999).
    pub progress: Real,
    /// On reaching the goal.
    pub reach: Real,
    /// On a collision (no progress is paid for that step).
    pub collision: Real,
    /// Every step (a cost: negative).
    pub time: Real,
}

impl Default for TaskRewardConfig {
    fn default() -> Self {
        TaskRewardConfig {
            progress: 5.0,
            reach: 1.0,
            collision: -1.0,
            time: -0.01,
        }
    }
}

/// How a goal run's epochs choose their room among `epoch_maps`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize, KeyDocs)]
#[serde(rename_all = "lowercase")]
pub enum Curriculum {
    /// Every epoch draws uniformly among all the listed rooms.
    #[default]
    None,
    /// Every epoch draws among the listed rooms of one suite tier, easy first, and the run
    /// moves up a tier when its recent episodes succeed (`task.tiers`).
    Tiers,
}

impl Curriculum {
    /// The name used in configs.
    pub fn name(self) -> &'static str {
        match self {
            Curriculum::None => "none",
            Curriculum::Tiers => "tiers",
        }
    }

    /// Whether this is "none", the uniform draw (left out of the resolved config).
    pub fn is_none(&self) -> bool {
        *self == Curriculum::None
    }
}

/// When the tiers curriculum moves up a tier.
///
/// At each epoch's end, once `window` episodes have ended on the current tier, the run moves
/// up when the success rate over the last `window` of them is at least `threshold`; the
/// window starts empty on the new tier. A tier none of `epoch_maps` belongs to is skipped.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, KeyDocs)]
#[serde(deny_unknown_fields, default)]
pub struct TiersConfig {
    /// Ended episodes the success rate is measured over: 100, whose rate has a standard error
    /// of 0.05 at 0.6, so one lucky epoch does not move the run up, and which fill in about ten
    /// epochs of 1000 steps (a goal run on the suite's rooms ends 10 to 12 episodes an epoch).
    pub window: usize,
    /// Success rate over the window at which the run moves up a tier, in [0, 1]: 0.6, since
    /// at 0.8 nine runs of ten, exploring, never passed the medium rooms in 300 epochs, and 0.6
    /// took five of five to the hard rooms by epoch 105 and did as well on the hard test rooms
    /// (docs/RESULTS.md, "A curriculum over the tiers").
    pub threshold: Real,
}

impl Default for TiersConfig {
    fn default() -> Self {
        TiersConfig {
            window: 100,
            threshold: 0.6,
        }
    }
}

impl TiersConfig {
    /// Whether this is the default table, which the resolved config leaves out.
    pub fn is_default(&self) -> bool {
        *self == TiersConfig::default()
    }
}

/// The `[task]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, KeyDocs)]
#[serde(deny_unknown_fields, default)]
pub struct TaskConfig {
    /// Task: "wander", the paper's (move forward, avoid everything), or "goal", point-goal
    /// navigation in episodes.
    ///
    /// Under "goal", `env.on_collision` defaults to "end-episode", the observation holds the
    /// goal's distance and bearing after the readings (three entries, so `rlnn.network.inputs`
    /// counts them), and `metrics.csv` gains the episode columns. The rest of the table applies
    /// to "goal" only; at its defaults it is left out of the resolved config.
    pub kind: TaskKind,
    /// Steps after which an episode that has not ended is truncated (a timeout).
    pub max_steps: usize,
    /// Scale in metres of the goal distance in the observation: distance / max_distance,
    /// clipped to 1.
    pub max_distance: Real,
    /// Curriculum over `epoch_maps`: "none" (each epoch draws among all of them) or "tiers"
    /// (among the suite rooms of one tier, easy first, moving up as `task.tiers` says).
    ///
    /// Under "tiers" every room of `epoch_maps` must be a suite room (rlnn maps --suite nav),
    /// and `metrics.csv` gains a `tier` column: the tier each epoch trained on. Left out of the
    /// resolved config at "none".
    #[serde(skip_serializing_if = "Curriculum::is_none")]
    pub curriculum: Curriculum,
    /// Goals.
    pub goal: GoalConfig,
    /// Starts.
    pub start: StartConfig,
    /// Rewards of a goal task, in place of env.reward.
    pub reward: TaskRewardConfig,
    /// When the tiers curriculum moves up a tier (task.curriculum = "tiers").
    ///
    /// Left out of the resolved config at its defaults.
    #[serde(skip_serializing_if = "TiersConfig::is_default")]
    pub tiers: TiersConfig,
}

impl Default for TaskConfig {
    fn default() -> Self {
        TaskConfig {
            kind: TaskKind::Wander,
            // A 5 m goal takes 100 forward steps of 5 cm; four times that leaves room to turn
            // and go round obstacles.
            max_steps: 400,
            // About the diagonal of the paper's 8 m room, so the scaled distance rarely clips.
            max_distance: 10.0,
            goal: GoalConfig::default(),
            start: StartConfig::default(),
            reward: TaskRewardConfig::default(),
            curriculum: Curriculum::None,
            tiers: TiersConfig::default(),
        }
    }
}

/// Entries a goal task appends to the observation: distance, sin and cos of the bearing.
pub const GOAL_OBSERVATION_ENTRIES: usize = 3;

impl TaskConfig {
    /// Whether this is the default table (a wander run's), which the resolved config leaves out.
    pub fn is_default(&self) -> bool {
        *self == TaskConfig::default()
    }

    /// Whether the task is a goal task.
    pub fn is_goal(&self) -> bool {
        self.kind == TaskKind::Goal
    }

    /// Entries the task appends to the observation after the sensor readings.
    pub fn observation_entries(&self) -> usize {
        if self.is_goal() {
            GOAL_OBSERVATION_ENTRIES
        } else {
            0
        }
    }

    /// The entries a goal task appends to the observation, after the readings: the goal's
    /// distance, then the sine and cosine of its bearing from the heading.
    pub fn layout_entries(&self) -> Vec<ObservationEntry> {
        if !self.is_goal() {
            return Vec::new();
        }
        let entry = |name: &str, unit: &str, scale: String, low: Real| ObservationEntry {
            name: name.to_string(),
            source: EntrySource::Goal,
            reading: None,
            age: 0,
            angle_deg: None,
            unit: unit.to_string(),
            scale,
            low,
            high: 1.0,
        };
        vec![
            entry(
                "goal_distance",
                "m",
                format!(
                    "distance / {} m (task.max_distance), clipped to 1",
                    self.max_distance
                ),
                0.0,
            ),
            entry(
                "goal_sin",
                "rad",
                "sin of the goal's bearing from the heading".into(),
                -1.0,
            ),
            entry(
                "goal_cos",
                "rad",
                "cos of the goal's bearing from the heading".into(),
                -1.0,
            ),
        ]
    }

    /// A goal task's default collision response: unless the settings gave
    /// `env.on_collision` themselves (`given`), a collision ends the episode, as point-goal
    /// benchmarks count it (a failure). Every front end that reads a config calls this once.
    pub fn resolve_on_collision(&self, env: &mut EnvConfig, given: bool) {
        if self.is_goal() && !given {
            env.on_collision = CollisionResponse::EndEpisode;
        }
    }

    /// Check every value; errors name the key under `prefix` (normally `task`).
    pub fn validate(&self, prefix: &str) -> Result<()> {
        refuse_if(
            self.max_steps == 0,
            format!("{prefix}.max_steps"),
            || "must be at least 1, got 0",
        )?;
        let positive = |v: Real| v.is_finite() && v > 0.0;
        refuse_if(
            !positive(self.max_distance),
            format!("{prefix}.max_distance"),
            || format!("must be > 0 metres, got {}", self.max_distance),
        )?;
        let g = &self.goal;
        refuse_if(
            !(g.radius.is_finite() && g.radius >= 0.0),
            format!("{prefix}.goal.radius"),
            || format!("must be >= 0 metres, got {}", g.radius),
        )?;
        refuse_if(
            !(g.min_distance.is_finite() && g.min_distance >= 0.0),
            format!("{prefix}.goal.min_distance"),
            || format!("must be >= 0 metres, got {}", g.min_distance),
        )?;
        refuse_if(
            !positive(g.max_distance),
            format!("{prefix}.goal.max_distance"),
            || format!("must be > 0 metres, got {}", g.max_distance),
        )?;
        refuse_if(
            g.min_distance > g.max_distance,
            format!("{prefix}.goal.min_distance"),
            || {
                format!(
                    "is {} m, more than {prefix}.goal.max_distance ({} m)",
                    g.min_distance, g.max_distance
                )
            },
        )?;
        let t = &self.tiers;
        refuse_if(
            t.window == 0,
            format!("{prefix}.tiers.window"),
            || "must be at least 1 episode, got 0",
        )?;
        refuse_if(
            !(t.threshold.is_finite() && (0.0..=1.0).contains(&t.threshold)),
            format!("{prefix}.tiers.threshold"),
            || format!("must be a success rate in [0, 1], got {}", t.threshold),
        )?;
        let r = &self.reward;
        for (key, v) in [
            ("progress", r.progress),
            ("reach", r.reach),
            ("collision", r.collision),
            ("time", r.time),
        ] {
            refuse_if(!v.is_finite(), format!("{prefix}.reward.{key}"), || {
                format!("must be finite, got {v}")
            })?;
        }
        Ok(())
    }
}
