//! Per-epoch metrics (paper Figure 8 and more) and their CSV form.

use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use crate::Real;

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
    /// The CSV header; it starts `epoch,collisions,reward`.
    pub const CSV_HEADER: &'static str = "epoch,collisions,reward,mean_td_loss,temperature,forward_share,longest_free_steps,coverage,steps";

    /// One CSV row. Floats print in Rust's shortest round-trip form, so the file holds the
    /// exact values.
    pub fn csv_row(&self) -> String {
        format!(
            "{},{},{},{},{},{},{},{},{}",
            self.epoch,
            self.collisions,
            self.reward,
            self.mean_td_loss,
            self.temperature,
            self.forward_share,
            self.longest_free_steps,
            self.coverage,
            self.steps
        )
    }

    /// Parse a row written by [`EpochMetrics::csv_row`] back, exactly (the floats are in their
    /// shortest round-trip form); `None` if it is not one.
    pub fn from_csv_row(row: &str) -> Option<EpochMetrics> {
        let mut f = row.trim_end().split(',');
        let mut next = || f.next();
        let m = EpochMetrics {
            epoch: next()?.parse().ok()?,
            collisions: next()?.parse().ok()?,
            reward: next()?.parse().ok()?,
            mean_td_loss: next()?.parse().ok()?,
            temperature: next()?.parse().ok()?,
            forward_share: next()?.parse().ok()?,
            longest_free_steps: next()?.parse().ok()?,
            coverage: next()?.parse().ok()?,
            steps: next()?.parse().ok()?,
        };
        next().is_none().then_some(m)
    }
}

/// The whole metrics table as CSV text.
pub fn metrics_csv(rows: &[EpochMetrics]) -> String {
    let mut out = String::with_capacity(64 * (rows.len() + 1));
    out.push_str(EpochMetrics::CSV_HEADER);
    out.push('\n');
    for row in rows {
        let _ = writeln!(out, "{}", row.csv_row());
    }
    out
}

/// Wall-clock cost of one epoch: varies from run to run, so it lives in `timing.csv`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpochTiming {
    /// 1-based epoch.
    pub epoch: usize,
    /// Seconds the epoch took.
    pub wall_seconds: f64,
}

/// The CSV header of `timing.csv`.
pub const TIMING_CSV_HEADER: &str = "epoch,wall_seconds";

/// The timing table as CSV text.
pub fn timing_csv(rows: &[EpochTiming]) -> String {
    let mut out = format!("{TIMING_CSV_HEADER}\n");
    for row in rows {
        let _ = writeln!(out, "{},{}", row.epoch, row.wall_seconds);
    }
    out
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
