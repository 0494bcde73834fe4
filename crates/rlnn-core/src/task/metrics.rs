//! A goal task's episode columns of `metrics.csv`: how many episodes ended in the epoch and
//! how, and SPL.

use serde::{Deserialize, Serialize};

use super::goal::{Episode, EpisodeEnd};
use crate::Real;

/// The episodes that ended in one epoch (summed over the robots). Appended to a goal run's
/// `metrics.csv` after the columns of every run; an episode still running at the epoch's end
/// counts in the epoch it ends in.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GoalEpochMetrics {
    /// Episodes that ended.
    pub episodes: u32,
    /// Of those, the ones that reached their goal.
    pub successes: u32,
    /// successes / episodes; 0 when no episode ended.
    pub success_rate: Real,
    /// Episodes truncated after task.max_steps steps.
    pub timeouts: u32,
    /// Episodes a collision ended.
    pub collision_ends: u32,
    /// Mean steps of the successful episodes; 0 when there were none.
    pub mean_steps_to_goal: Real,
    /// Success weighted by path length (Anderson et al. 2018): the mean over the ended episodes
    /// of S_i * l_i / max(p_i, l_i), l_i the shortest collision-free path from start to goal,
    /// p_i the path the robot's centre travelled; 0 when no episode ended.
    pub spl: Real,
}

/// Running sums of the episodes that end in an epoch.
#[derive(Clone, Debug, Default)]
pub struct GoalTally {
    episodes: u32,
    successes: u32,
    timeouts: u32,
    collision_ends: u32,
    steps_to_goal: u64,
    spl_sum: f64,
}

impl GoalTally {
    /// Count `episode`, which ended as `end`.
    pub fn record(&mut self, end: EpisodeEnd, episode: &Episode) {
        self.record_ended(end, || *episode);
    }

    /// Count an episode that ended as `end`, asking `episode` for it only if it reached its
    /// goal: the other ends count without their steps or SPL, so a caller need not search
    /// their shortest paths.
    pub fn record_ended(&mut self, end: EpisodeEnd, episode: impl FnOnce() -> Episode) {
        self.episodes += 1;
        match end {
            EpisodeEnd::Reached => {
                let episode = episode();
                self.successes += 1;
                self.steps_to_goal += u64::from(episode.steps);
                self.spl_sum += f64::from(episode.spl_if_reached());
            }
            EpisodeEnd::Collided => self.collision_ends += 1,
            EpisodeEnd::TimedOut => self.timeouts += 1,
        }
    }

    /// The epoch's row.
    pub fn finish(&self) -> GoalEpochMetrics {
        let per = |sum: f64, n: u32| {
            if n > 0 {
                (sum / f64::from(n)) as Real
            } else {
                0.0
            }
        };
        GoalEpochMetrics {
            episodes: self.episodes,
            successes: self.successes,
            success_rate: per(f64::from(self.successes), self.episodes),
            timeouts: self.timeouts,
            collision_ends: self.collision_ends,
            mean_steps_to_goal: per(self.steps_to_goal as f64, self.successes),
            spl: per(self.spl_sum, self.episodes),
        }
    }
}
