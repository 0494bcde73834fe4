//! Tasks: what the robot learns to do. "wander" is the paper's (move forward and avoid
//! everything, one endless episode); "goal" is point-goal navigation: episodes that end on
//! reaching a goal, on a collision or after `max_steps`, with the goal's distance and bearing in
//! the observation, a progress reward, and success and SPL in the metrics.
//!
//! - [`TaskConfig`] (`config`): the `[task]` table.
//! - `goal`: each robot's episode, its start and goal, its observation entries and reward; the
//!   [`Swarm`](crate::swarm::Swarm) calls it once per robot per step.
//! - [`GoalEpochMetrics`] (`metrics`): the episode columns of `metrics.csv`, SPL among them.

mod config;
mod goal;
mod metrics;

pub use config::{
    Curriculum, GOAL_OBSERVATION_ENTRIES, GoalConfig, StartConfig, TaskConfig, TaskKind,
    TaskRewardConfig, TiersConfig,
};
pub(crate) use goal::GoalTask;
pub use goal::{Episode, EpisodeEnd, GoalTaskState, spl_term};
pub use metrics::{GoalEpochMetrics, GoalTally};
