//! A run folder read back: its config, trained model, metrics, timing, trajectories and
//! summary, each parsed from the file the run wrote (see [`files`]), so that every front end
//! (CLI, Python) reads a run the one way the core writes it.

use std::path::{Path, PathBuf};

use super::config::{ExperimentConfig, ValidConfig};
use super::learner::Learner;
use super::metrics::{EpochMetrics, EpochTiming, RobotEpochMetrics, TIMING_CSV_HEADER};
use super::model::{load_model, load_model_file};
use super::run::{Summary, files};
use super::trajectory::{TRAJECTORY_CSV_HEADER, Trajectory, TrajectoryKind, TrajectoryPoint};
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
    /// Wall time per epoch (`timing.csv`; empty if the file is absent).
    pub timing: Vec<EpochTiming>,
    /// Recorded trajectories (`trajectories.csv`; none if the file is absent).
    pub trajectories: Vec<Trajectory>,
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
        config.env.sensors.angles_deg.len(),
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
    let metrics = if several {
        // The summed rows, then robot_collisions (which robots.csv holds robot by robot).
        let header = format!("{},robot_collisions", EpochMetrics::CSV_HEADER);
        rows(&metrics_path, &header, |row| {
            EpochMetrics::from_csv_row(row.trim_end().rsplit_once(',')?.0)
        })?
    } else {
        rows(&metrics_path, EpochMetrics::CSV_HEADER, |row| {
            EpochMetrics::from_csv_row(row)
        })?
    };
    let robots = if several {
        rows(
            &dir.join(files::ROBOTS),
            RobotEpochMetrics::CSV_HEADER,
            RobotEpochMetrics::from_csv_row,
        )?
    } else {
        Vec::new()
    };
    let timing_path = dir.join(files::TIMING);
    let timing = if timing_path.exists() {
        rows(&timing_path, TIMING_CSV_HEADER, |row| {
            let (epoch, seconds) = row.split_once(',')?;
            Some(EpochTiming {
                epoch: epoch.parse().ok()?,
                wall_seconds: seconds.parse().ok()?,
            })
        })?
    } else {
        Vec::new()
    };
    let trajectories_path = dir.join(files::TRAJECTORIES);
    let trajectories = if trajectories_path.exists() {
        trajectories(&trajectories_path)?
    } else {
        Vec::new()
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
        timing,
        trajectories,
        summary,
        dir: dir.to_path_buf(),
    })
}

/// The rows of the CSV file `path` under `header`, each parsed by `parse`; a bad header or row
/// is an error naming the file and the line.
fn rows<T>(path: &Path, header: &str, parse: impl Fn(&str) -> Option<T>) -> Result<Vec<T>> {
    let text = crate::input::read_text(path)?;
    let mut lines = text.lines();
    if lines.next().map(str::trim_end) != Some(header) {
        return Err(Error::bad_file(
            path,
            format!("line 1: expected the header `{header}`"),
        ));
    }
    lines
        .enumerate()
        .filter(|(_, line)| !line.trim().is_empty())
        .map(|(i, line)| {
            parse(line.trim_end()).ok_or_else(|| {
                Error::bad_file(
                    path,
                    format!(
                        "line {}: not a row of `{header}`: {}",
                        i + 2,
                        crate::one_line(line)
                    ),
                )
            })
        })
        .collect()
}

/// `trajectories.csv` back into trajectories: consecutive rows of one epoch and kind are one
/// trajectory, as [`super::trajectories_csv`] writes them.
fn trajectories(path: &Path) -> Result<Vec<Trajectory>> {
    let points = rows(path, TRAJECTORY_CSV_HEADER, |row| {
        let f: Vec<&str> = row.split(',').collect();
        let [epoch, kind, step, x, y, theta, collision] = f.as_slice() else {
            return None;
        };
        let kind = [TrajectoryKind::Longest, TrajectoryKind::Full]
            .into_iter()
            .find(|k| k.name() == *kind)?;
        let point = TrajectoryPoint {
            step: step.parse().ok()?,
            x: x.parse().ok()?,
            y: y.parse().ok()?,
            theta: theta.parse().ok()?,
            collision: match *collision {
                "0" => false,
                "1" => true,
                _ => return None,
            },
        };
        Some((epoch.parse::<usize>().ok()?, kind, point))
    })?;
    let mut out: Vec<Trajectory> = Vec::new();
    for (epoch, kind, point) in points {
        match out.last_mut() {
            Some(t) if t.epoch == epoch && t.kind == kind => t.points.push(point),
            _ => out.push(Trajectory {
                epoch,
                kind,
                points: vec![point],
            }),
        }
    }
    Ok(out)
}
