//! Greedy evaluation of a trained learner (paper eq. 2): no exploration, no learning.

use serde::Serialize;

use super::coverage::CoverageGrid;
use super::learner::Learner;
use crate::agent::Agent;
use crate::env::{Env, EnvConfig};
use crate::task::{EpisodeEnd, GoalEpochMetrics, GoalTally, TaskConfig};
use crate::world::Map;
use crate::{Error, Real, Result};

/// What a greedy evaluation measured.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EvalResult {
    /// Collisions over the evaluation.
    pub collisions: u32,
    /// Total reward.
    pub reward: Real,
    /// Share of the map's free cells visited.
    pub coverage: Real,
    /// Steps taken.
    pub steps: usize,
    /// Share of forward actions.
    pub forward_share: Real,
    /// Under a goal task, the episodes that ended: successes, success rate and SPL among them.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub goal: Option<GoalEpochMetrics>,
}

/// Run `learner` greedily for `steps` steps on `map` under `task`, the env seeded with `seed`:
/// one robot, at the map's start (or a goal task's episode starts), whatever `env_config.robots`
/// a run of several robots trained it with. A goal task's episodes follow one another; the one
/// running at the end is not counted.
pub fn evaluate(
    learner: &Learner,
    map: &Map,
    env_config: &EnvConfig,
    task: &TaskConfig,
    steps: usize,
    seed: u64,
    coverage_cell: Real,
) -> Result<EvalResult> {
    if steps == 0 {
        return Err(Error::InvalidArgument(
            "evaluation needs at least 1 step".into(),
        ));
    }
    let one_robot = EnvConfig {
        robots: 1,
        ..env_config.clone()
    };
    let mut env = Env::with_task(map, &one_robot, task)?;
    let mut goals = task.is_goal().then(GoalTally::default);
    env.reset(Some(seed));
    let cell = if coverage_cell > 0.0 {
        coverage_cell
    } else {
        CoverageGrid::default_cell(env_config.robot.diameter)
    };
    let mut grid = CoverageGrid::new(env.world(), map.arena.width, map.arena.height, cell)?;
    grid.visit(env.pose());
    let (mut collisions, mut reward, mut forward) = (0u32, 0.0 as Real, 0usize);
    for _ in 0..steps {
        let action = learner.greedy_action(env.observation());
        forward += env.actions().of_index(action)?.forward as usize;
        let (_, out) = env.step_index(action)?;
        collisions += out.collided as u32;
        reward += out.reward;
        grid.visit(out.pose);
        if let (Some(tally), Some(end)) = (&mut goals, EpisodeEnd::of(&out)) {
            tally.record_ended(end, || env.episode().expect("a goal task"));
            env.restart_episode();
        } else if out.terminated {
            env.reset(None);
        }
    }
    Ok(EvalResult {
        collisions,
        reward,
        coverage: grid.coverage(),
        steps,
        forward_share: forward as Real / steps as Real,
        goal: goals.map(|t| t.finish()),
    })
}
