//! Per-epoch metrics (paper Figure 8 and more) and their CSV files, in the serde form of
//! their structs (see `csv_rows`).

use std::path::Path;

use serde::{Deserialize, Serialize};

use serde::de::DeserializeOwned;

use super::csv_rows::{csv_header, csv_row_of, csv_text, read_csv};
use crate::task::GoalEpochMetrics;
use crate::world::Tier;
use crate::{Real, Result};

/// What one epoch of training measured. Everything here is a deterministic function of the
/// config and seed; wall time is kept apart (see [`EpochTiming`]) so that `metrics.csv` is
/// bit-identical across repeated and resumed runs.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EpochMetrics {
    /// 1-based epoch.
    pub epoch: usize,
    /// Collisions with walls and obstacles (Figure 8a).
    pub collisions: u32,
    /// Total reward (Figure 8b).
    pub reward: Real,
    /// Mean TD loss of the epoch's updates (0.5 * squared TD error).
    pub mean_td_loss: Real,
    /// Boltzmann temperature in force during the epoch.
    pub temperature: Real,
    /// Share of the three forward actions among the epoch's actions.
    pub forward_share: Real,
    /// Longest stretch of steps without a collision.
    pub longest_free_steps: u32,
    /// Share of the map's free cells the robot's centre visited.
    pub coverage: Real,
    /// Steps in the epoch.
    pub steps: u32,
}

impl EpochMetrics {
    /// The CSV header, the serde field names: `epoch,collisions,reward,...`.
    pub fn csv_header() -> String {
        csv_header::<EpochMetrics>()
    }

    /// One CSV row. Floats print in Rust's shortest round-trip form, so the file holds the
    /// exact values.
    pub fn csv_row(&self) -> String {
        let text = csv_text([self]);
        text.lines().nth(1).unwrap_or_default().to_string()
    }

    /// Parse a row written by [`EpochMetrics::csv_row`] back, exactly (the floats are in their
    /// shortest round-trip form); `None` if it is not one.
    pub fn from_csv_row(row: &str) -> Option<EpochMetrics> {
        csv_row_of(row)
    }
}

/// The whole metrics table as CSV text.
pub fn metrics_csv(rows: &[EpochMetrics]) -> String {
    csv_text(rows)
}

/// The column that `metrics.csv` of a run of several robots has after [`EpochMetrics`]' own.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
struct RobotCollisionsColumn {
    robot_collisions: u32,
}

/// A row of `metrics.csv` of a run of several robots.
type SwarmMetricsRow = (EpochMetrics, RobotCollisionsColumn);

/// `metrics.csv` of a run of several robots: the summed rows, and after their columns
/// `robot_collisions`, each epoch's robot-robot collisions summed over `robots` (a contact of two
/// robots counts once for each).
pub fn swarm_metrics_csv(rows: &[EpochMetrics], robots: &[RobotEpochMetrics]) -> String {
    let rows: Vec<SwarmMetricsRow> = rows
        .iter()
        .zip(robot_collisions_per_epoch(rows, robots))
        .map(|(row, robot_collisions)| (row.clone(), RobotCollisionsColumn { robot_collisions }))
        .collect();
    csv_text(&rows)
}

/// The summed rows of `metrics.csv` of a run of several robots (its `robot_collisions` column,
/// which `robots.csv` holds robot by robot, left out).
pub(crate) fn read_swarm_metrics(path: &Path) -> Result<Vec<EpochMetrics>> {
    let rows = read_csv::<SwarmMetricsRow>(path)?;
    Ok(rows.into_iter().map(|(m, _)| m).collect())
}

/// The rows of `metrics.csv` of a run of one robot.
pub(crate) fn read_metrics(path: &Path) -> Result<Vec<EpochMetrics>> {
    read_csv(path)
}

/// The column that `metrics.csv` of a curriculum run has last: the tier the epoch trained on.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
struct TierColumn {
    tier: Tier,
}

impl Default for TierColumn {
    fn default() -> Self {
        TierColumn { tier: Tier::Easy }
    }
}

/// `rows` as CSV text, each followed by its epoch's tier when `tiers` is given.
fn csv_with_tiers<T: Serialize + Default>(rows: Vec<T>, tiers: Option<&[Tier]>) -> String {
    match tiers {
        None => csv_text(&rows),
        Some(tiers) => {
            let rows: Vec<(T, TierColumn)> = rows
                .into_iter()
                .zip(tiers.iter().map(|&tier| TierColumn { tier }))
                .collect();
            csv_text(&rows)
        }
    }
}

/// The rows of a CSV file of `T`'s columns, then the tier's when `tiers` (none otherwise).
fn read_with_tiers<T: DeserializeOwned + Serialize + Default>(
    path: &Path,
    tiers: bool,
) -> Result<(Vec<T>, Vec<Tier>)> {
    Ok(match tiers {
        false => (read_csv(path)?, Vec::new()),
        true => read_csv::<(T, TierColumn)>(path)?
            .into_iter()
            .map(|(row, t)| (row, t.tier))
            .unzip(),
    })
}

/// `metrics.csv` of any run: the rows, then `robot_collisions` with several robots (`robots`
/// given), then a goal task's episode columns (`goals` given), then a curriculum's `tier`
/// (`tiers` given). A wander run's is [`metrics_csv`] or [`swarm_metrics_csv`], byte for byte.
pub fn run_metrics_csv(
    rows: &[EpochMetrics],
    robots: Option<&[RobotEpochMetrics]>,
    goals: Option<&[GoalEpochMetrics]>,
    tiers: Option<&[Tier]>,
) -> String {
    match (robots, goals) {
        (None, None) => metrics_csv(rows),
        (Some(robots), None) => swarm_metrics_csv(rows, robots),
        (None, Some(goals)) => {
            let rows: Vec<(EpochMetrics, GoalEpochMetrics)> =
                rows.iter().cloned().zip(goals.iter().cloned()).collect();
            csv_with_tiers(rows, tiers)
        }
        (Some(robots), Some(goals)) => {
            let rows: Vec<(EpochMetrics, RobotCollisionsColumn, GoalEpochMetrics)> = rows
                .iter()
                .zip(robot_collisions_per_epoch(rows, robots))
                .zip(goals)
                .map(|((row, robot_collisions), goal)| {
                    (
                        row.clone(),
                        RobotCollisionsColumn { robot_collisions },
                        goal.clone(),
                    )
                })
                .collect();
            csv_with_tiers(rows, tiers)
        }
    }
}

/// The rows of any run's `metrics.csv` (as [`run_metrics_csv`] writes it for a run of
/// several robots or not, of a goal task or not, with a curriculum or not), a goal task's
/// episode columns (empty for a wander run) and a curriculum's tiers (empty without one).
pub(crate) fn read_run_metrics(
    path: &Path,
    several: bool,
    goal: bool,
    curriculum: bool,
) -> Result<(Vec<EpochMetrics>, Vec<GoalEpochMetrics>, Vec<Tier>)> {
    Ok(match (several, goal) {
        (false, false) => (read_metrics(path)?, Vec::new(), Vec::new()),
        (true, false) => (read_swarm_metrics(path)?, Vec::new(), Vec::new()),
        (false, true) => {
            let (rows, tiers) =
                read_with_tiers::<(EpochMetrics, GoalEpochMetrics)>(path, curriculum)?;
            let (metrics, goals) = rows.into_iter().unzip();
            (metrics, goals, tiers)
        }
        (true, true) => {
            let (rows, tiers) =
                read_with_tiers::<(EpochMetrics, RobotCollisionsColumn, GoalEpochMetrics)>(
                    path, curriculum,
                )?;
            let (metrics, goals) = rows.into_iter().map(|(m, _, g)| (m, g)).unzip();
            (metrics, goals, tiers)
        }
    })
}

/// Each row's epoch's robot-robot collisions, summed over `robots` (one pass; rows of epochs
/// not in `rows` are ignored): `metrics.csv`'s last column, and `Run.metrics`' in Python.
pub fn robot_collisions_per_epoch(rows: &[EpochMetrics], robots: &[RobotEpochMetrics]) -> Vec<u32> {
    let mut sums = vec![0u32; rows.len()];
    let Some(first) = rows.first().map(|m| m.epoch) else {
        return sums;
    };
    for r in robots {
        if let Some(sum) = r.epoch.checked_sub(first).and_then(|i| sums.get_mut(i)) {
            *sum += r.robot_collisions;
        }
    }
    sums
}

/// One robot's share of an epoch of a run of several robots (a row of `robots.csv`). The
/// summed row of `metrics.csv` adds these up: collisions, robot collisions, reward and steps
/// summed, shares and the loss weighted by steps, the longest stretch the longest of any robot,
/// coverage the share of free cells any robot visited.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RobotEpochMetrics {
    /// 1-based epoch.
    pub epoch: usize,
    /// 0-based robot: its start is the map's `starts[robot]`.
    pub robot: usize,
    /// Collisions with walls, obstacles and robots.
    pub collisions: u32,
    /// Of those, collisions with another robot.
    pub robot_collisions: u32,
    /// Total reward.
    pub reward: Real,
    /// Mean TD loss of the updates made on this robot's transitions.
    pub mean_td_loss: Real,
    /// Share of the three forward actions among its actions.
    pub forward_share: Real,
    /// Its longest stretch of steps without a collision.
    pub longest_free_steps: u32,
    /// Share of the map's free cells its centre visited.
    pub coverage: Real,
    /// Its steps in the epoch.
    pub steps: u32,
}

/// `robots.csv`: every robot's row of every epoch.
pub fn robots_csv(rows: &[RobotEpochMetrics]) -> String {
    csv_text(rows)
}

/// `robots.csv` of any run of several robots: every robot's row of every epoch, then, in a
/// goal run, each robot's episode columns (`goals`, one per row, in the same order; as
/// `metrics.csv` adds them). Rows without theirs (a run resumed from before they were kept)
/// leave the episode columns out. A wander run's is [`robots_csv`], byte for byte.
pub fn run_robots_csv(rows: &[RobotEpochMetrics], goals: Option<&[GoalEpochMetrics]>) -> String {
    match goals {
        Some(goals) if goals.len() == rows.len() => {
            let rows: Vec<(RobotEpochMetrics, GoalEpochMetrics)> =
                rows.iter().cloned().zip(goals.iter().cloned()).collect();
            csv_text(&rows)
        }
        _ => robots_csv(rows),
    }
}

/// The rows of `robots.csv`.
pub(crate) fn read_robots(path: &Path) -> Result<Vec<RobotEpochMetrics>> {
    read_csv(path)
}

/// The rows of any run's `robots.csv` (as [`run_robots_csv`] writes it), and a goal run's
/// episode columns of each (empty for a wander run, or a file written without them).
pub(crate) fn read_run_robots(
    path: &Path,
    goal: bool,
) -> Result<(Vec<RobotEpochMetrics>, Vec<GoalEpochMetrics>)> {
    let header = crate::input::read_text(path)?
        .lines()
        .next()
        .unwrap_or_default()
        .to_string();
    if goal && header != csv_header::<RobotEpochMetrics>() {
        return Ok(read_csv::<(RobotEpochMetrics, GoalEpochMetrics)>(path)?
            .into_iter()
            .unzip());
    }
    Ok((read_robots(path)?, Vec::new()))
}

/// Wall-clock cost of one epoch: varies from run to run, so it lives in `timing.csv`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EpochTiming {
    /// 1-based epoch.
    pub epoch: usize,
    /// Seconds the epoch took.
    pub wall_seconds: f64,
}

/// The timing table as CSV text.
pub fn timing_csv(rows: &[EpochTiming]) -> String {
    csv_text(rows)
}

/// The rows of `timing.csv`.
pub(crate) fn read_timing(path: &Path) -> Result<Vec<EpochTiming>> {
    read_csv(path)
}

/// Running sums over one epoch.
#[derive(Clone, Debug, Default)]
pub(crate) struct EpochAccumulator {
    pub collisions: u32,
    pub reward: Real,
    pub loss_sum: f64,
    pub forward: u32,
    pub steps: u32,
    pub stretch: u32,
    pub longest: u32,
}

impl EpochAccumulator {
    pub fn record(&mut self, reward: Real, collided: bool, forward: bool, loss: Real) {
        self.steps += 1;
        self.reward += reward;
        self.loss_sum += loss as f64;
        self.forward += forward as u32;
        if collided {
            self.collisions += 1;
            self.stretch = 0;
        } else {
            self.stretch += 1;
            self.longest = self.longest.max(self.stretch);
        }
    }

    /// The sums of several robots' epochs (in robot order): counts and sums added, the longest
    /// stretch the longest of any. One robot's epoch is its own, bit for bit.
    pub fn merged(parts: &[EpochAccumulator]) -> EpochAccumulator {
        let Some((first, rest)) = parts.split_first() else {
            return EpochAccumulator::default();
        };
        let mut all = first.clone();
        for p in rest {
            all.collisions += p.collisions;
            all.reward += p.reward;
            all.loss_sum += p.loss_sum;
            all.forward += p.forward;
            all.steps += p.steps;
            all.longest = all.longest.max(p.longest);
        }
        all
    }

    pub fn finish(&self, epoch: usize, temperature: Real, coverage: Real) -> EpochMetrics {
        let steps = self.steps.max(1) as f64;
        EpochMetrics {
            epoch,
            collisions: self.collisions,
            reward: self.reward,
            mean_td_loss: (self.loss_sum / steps) as Real,
            temperature,
            forward_share: (self.forward as f64 / steps) as Real,
            longest_free_steps: self.longest,
            coverage,
            steps: self.steps,
        }
    }
}
