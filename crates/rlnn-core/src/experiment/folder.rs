//! A run folder read back: its config, trained model, metrics, timing, trajectories and
//! summary, each parsed from the file the run wrote (see [`files`]), so that every front end
//! (CLI, Python) reads a run the one way the core writes it.

use std::path::{Path, PathBuf};

use super::config::{ExperimentConfig, ValidConfig};
use super::files;
use super::learner::Learner;
use super::metrics::{
    EpochMetrics, EpochTiming, RobotEpochMetrics, read_run_metrics, read_run_robots, read_timing,
};
use super::model::{load_model, load_model_file};
use super::run::Summary;
use super::trajectory::{Trajectory, TrajectoryGoal, read_goal_trajectories, read_trajectories};
use crate::task::GoalEpochMetrics;
use crate::world::Tier;
use crate::{Error, Result};

/// Everything a run folder holds.
#[derive(Debug)]
pub struct SavedRun {
    /// The resolved config (`config.toml`).
    pub config: ValidConfig,
    /// The trained learner (`model.safetensors`).
    pub learner: Learner,
    /// One row per finished epoch (`metrics.csv`).
    pub metrics: Vec<EpochMetrics>,
    /// One row per robot per finished epoch (`robots.csv`; empty for one robot).
    pub robots: Vec<RobotEpochMetrics>,
    /// A goal task's episode columns of `metrics.csv`, one row per finished epoch (empty for
    /// the wander task).
    pub goals: Vec<GoalEpochMetrics>,
    /// A goal run of several robots: each row of `robots` its episode columns (`robots.csv`'s
    /// last; empty otherwise).
    pub robot_goals: Vec<GoalEpochMetrics>,
    /// The tier each finished epoch trained on under the tiers curriculum (`metrics.csv`'s
    /// `tier` column; empty without one).
    pub tiers: Vec<Tier>,
    /// Wall time per epoch (`timing.csv`; empty if the file is absent).
    pub timing: Vec<EpochTiming>,
    /// Recorded trajectories (`trajectories.csv`; none if the file is absent).
    pub trajectories: Vec<Trajectory>,
    /// A goal run's recorded points' episodes, one list per trajectory (`trajectories.csv`'s
    /// last columns; empty under the wander task, or for a file written without them).
    pub trajectory_goals: Vec<Vec<TrajectoryGoal>>,
    /// Summary figures (`summary.json`), written when the run finished; `None` for a run that
    /// was interrupted or diverged.
    pub summary: Option<Summary>,
    /// The folder.
    pub dir: PathBuf,
}

fn no_folder(dir: &Path) -> Error {
    Error::io(
        dir,
        std::io::Error::new(std::io::ErrorKind::NotFound, "no such run folder"),
    )
}

/// The config and trained learner of a run folder (what `rlnn eval --model DIR` loads).
pub fn load_run_model(dir: &Path) -> Result<(ValidConfig, Learner)> {
    if !dir.is_dir() {
        return Err(no_folder(dir));
    }
    let config = ExperimentConfig::load(dir.join(files::CONFIG))?;
    let learner = load_model(
        &dir.join(files::MODEL),
        &config.rlnn,
        &config.tabular,
        config.observation_len(),
    )?;
    if learner.algo() != config.algo {
        return Err(Error::bad_file(
            dir.join(files::MODEL),
            format!(
                "holds a {} model but config.toml says algo = {}",
                learner.algo().name(),
                config.algo.name()
            ),
        ));
    }
    Ok((config, learner))
}

/// The learner of a model file (its shapes inferred, see [`load_model_file`]) or of a run
/// folder (its model with its config).
pub fn load_learner(path: &Path) -> Result<Learner> {
    if path.is_dir() {
        return load_run_model(path).map(|(_, learner)| learner);
    }
    load_model_file(path)
}

/// Read the whole run folder `dir`, written by `rlnn train` or `rlnn.train(out=...)`.
pub fn load_run(dir: &Path) -> Result<SavedRun> {
    let (config, learner) = load_run_model(dir)?;
    let metrics_path = dir.join(files::METRICS);
    let several = config.env.robots > 1;
    let curriculum = !config.task.curriculum.is_none();
    let (metrics, goals, tiers) =
        read_run_metrics(&metrics_path, several, config.task.is_goal(), curriculum)?;
    let (robots, robot_goals) = if several {
        read_run_robots(&dir.join(files::ROBOTS), config.task.is_goal())?
    } else {
        (Vec::new(), Vec::new())
    };
    let timing_path = dir.join(files::TIMING);
    let timing = if timing_path.exists() {
        read_timing(&timing_path)?
    } else {
        Vec::new()
    };
    let trajectories_path = dir.join(files::TRAJECTORIES);
    let (trajectories, trajectory_goals) = if !trajectories_path.exists() {
        (Vec::new(), Vec::new())
    } else if config.task.is_goal() {
        read_goal_trajectories(&trajectories_path)?
    } else {
        (read_trajectories(&trajectories_path)?, Vec::new())
    };
    let summary_path = dir.join(files::SUMMARY);
    let summary = if summary_path.exists() {
        let text = crate::input::read_text(&summary_path)?;
        let summary = serde_json::from_str(&text)
            .map_err(|e| Error::bad_file(&summary_path, format!("not a run summary ({e})")))?;
        Some(summary)
    } else {
        None
    };
    Ok(SavedRun {
        config,
        learner,
        metrics,
        robots,
        goals,
        robot_goals,
        tiers,
        timing,
        trajectories,
        trajectory_goals,
        summary,
        dir: dir.to_path_buf(),
    })
}
