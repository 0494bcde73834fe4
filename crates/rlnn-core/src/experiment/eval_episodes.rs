//! Greedy evaluation episode by episode, as a benchmark scores a policy: each episode seeded
//! on its own, so that any learner (or any policy driving the env, as `rlnn.evaluate_policy`
//! does in Python) meets the same starts, goals, noise and movers.

use serde::Serialize;

use super::learner::Learner;
use crate::agent::Agent;
use crate::env::{Env, EnvConfig};
use crate::task::{Episode, EpisodeEnd, GoalEpochMetrics, GoalTally, TaskConfig};
use crate::world::Map;
use crate::{Error, Real, Result};

/// Most episodes one evaluation runs: a typo's count fails fast rather than running for hours.
pub const MAX_EVAL_EPISODES: usize = 1_000_000;

/// One episode of [`evaluate_episodes`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EpisodeRecord {
    /// The seed the env was reset with for this episode.
    pub seed: u64,
    /// How it ended.
    pub outcome: EpisodeEnd,
    /// The episode: its start, goal, steps, the path travelled and the shortest one.
    #[serde(flatten)]
    pub episode: Episode,
    /// Its SPL term: shortest / max(travelled, shortest) if the goal was reached, else 0.
    pub spl: Real,
}

impl EpisodeRecord {
    /// The record of `episode`, begun by a reset with `seed` and ended as `outcome`.
    pub fn new(seed: u64, outcome: EpisodeEnd, episode: &Episode) -> EpisodeRecord {
        let spl = match outcome {
            EpisodeEnd::Reached => episode.spl_if_reached(),
            _ => 0.0,
        };
        EpisodeRecord {
            seed,
            outcome,
            episode: *episode,
            spl,
        }
    }
}

/// What `records` add up to: episodes, successes, success rate, timeouts, collision ends, mean
/// steps to the goal and SPL, as a goal run's `metrics.csv` counts an epoch's episodes.
pub fn summarize_episodes(records: &[EpisodeRecord]) -> GoalEpochMetrics {
    let mut tally = GoalTally::default();
    for r in records {
        tally.record(r.outcome, &r.episode);
    }
    tally.finish()
}

/// Run `learner` greedily for one episode per seed of `seeds` on `map` under the goal task
/// `task`: one robot (whatever `env_config.robots` it trained with), the env reset with the
/// episode's seed (its start, goal, sensor noise and movers), then greedy actions until the
/// goal is reached, a collision ends the episode (`on_collision = "end-episode"`, the goal
/// task's default) or `task.max_steps` pass.
pub fn evaluate_episodes(
    learner: &Learner,
    map: &Map,
    env_config: &EnvConfig,
    task: &TaskConfig,
    seeds: &[u64],
) -> Result<Vec<EpisodeRecord>> {
    check_plan(task, seeds.len())?;
    let one_robot = EnvConfig {
        robots: 1,
        ..env_config.clone()
    };
    let mut env = Env::with_task(map, &one_robot, task)?;
    let mut records = Vec::with_capacity(seeds.len());
    for &seed in seeds {
        env.reset(Some(seed));
        let outcome = loop {
            let action = learner.greedy_action(env.observation());
            let (_, out) = env.step_index(action)?;
            if let Some(end) = EpisodeEnd::of(&out) {
                break end;
            }
        };
        let episode = env.episode().expect("a goal task");
        records.push(EpisodeRecord::new(seed, outcome, &episode));
    }
    Ok(records)
}

/// Episode evaluation needs a goal task (a wander episode never ends) and 1 to
/// [`MAX_EVAL_EPISODES`] episodes.
fn check_plan(task: &TaskConfig, episodes: usize) -> Result<()> {
    if !task.is_goal() {
        return Err(Error::InvalidArgument(
            "evaluating by episodes needs a goal task (task.kind = \"goal\"); a wander run is \
             evaluated by steps"
                .into(),
        ));
    }
    if episodes == 0 || episodes > MAX_EVAL_EPISODES {
        return Err(Error::InvalidArgument(format!(
            "episodes must be from 1 to {MAX_EVAL_EPISODES}, got {episodes}"
        )));
    }
    Ok(())
}
