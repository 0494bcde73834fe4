//! A training run end to end: the run folder, periodic checkpoints, resume, and the summary.
//!
//! A run folder holds `config.toml` (resolved), `metrics.csv`, `timing.csv`,
//! `trajectories.csv`, `model.safetensors`, `checkpoint.bin` and `summary.json`; a run of several
//! robots adds `robots.csv`, and `metrics.csv` a `robot_collisions` column.

use std::path::{Path, PathBuf};
use std::thread::JoinHandle;

use serde::{Deserialize, Serialize};

use super::checkpoint::{checkpoint_bytes, load_checkpoint, write_atomic};
use super::config::{Algo, ValidConfig};
use super::learner::Learner;
use super::metrics::{
    EpochMetrics, EpochTiming, RobotEpochMetrics, metrics_csv, robots_csv, swarm_metrics_csv,
    timing_csv,
};
use super::model::model_bytes;
use super::runner::{Observer, Trainer, TrainerState};
use super::trajectory::{Trajectory, trajectories_csv};
use crate::world::Map;
use crate::{Error, Result};

/// File names inside a run folder.
pub mod files {
    /// The resolved config.
    pub const CONFIG: &str = "config.toml";
    /// One row per epoch.
    pub const METRICS: &str = "metrics.csv";
    /// One row per robot per epoch, in a run of several robots.
    pub const ROBOTS: &str = "robots.csv";
    /// Wall time per epoch.
    pub const TIMING: &str = "timing.csv";
    /// Recorded trajectories.
    pub const TRAJECTORIES: &str = "trajectories.csv";
    /// The trained model (safetensors).
    pub const MODEL: &str = "model.safetensors";
    /// The latest checkpoint.
    pub const CHECKPOINT: &str = "checkpoint.bin";
    /// Summary figures.
    pub const SUMMARY: &str = "summary.json";
}

/// The result of a finished (or resumed and finished) run.
#[derive(Debug)]
pub struct RunOutput {
    /// The resolved config.
    pub config: ValidConfig,
    /// One row per epoch.
    pub metrics: Vec<EpochMetrics>,
    /// One row per robot per epoch (empty for one robot).
    pub robots: Vec<RobotEpochMetrics>,
    /// Wall time per epoch.
    pub timing: Vec<EpochTiming>,
    /// Recorded trajectories.
    pub trajectories: Vec<Trajectory>,
    /// The trained learner (the shared one, or robot 0's with independent learners).
    pub learner: Learner,
    /// With independent learners, those of robots 1 and up.
    pub other_learners: Vec<Learner>,
    /// The run folder, if one was written.
    pub dir: Option<PathBuf>,
    /// Summary figures.
    pub summary: Summary,
}

/// Means over windows of epochs, and costs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Learner.
    pub algo: Algo,
    /// Run seed.
    pub seed: u64,
    /// Map name.
    pub map: String,
    /// Epochs run.
    pub epochs: usize,
    /// Steps per epoch.
    pub steps_per_epoch: usize,
    /// Mean over the first (up to) 10 epochs.
    pub first_10: WindowMeans,
    /// Mean over the last (up to) 50 epochs.
    pub last_50: WindowMeans,
    /// Wall time of all epochs, in seconds.
    pub wall_seconds: f64,
    /// Env steps (with one learning update each) per wall second.
    pub steps_per_second: f64,
}

/// Means of the main metrics over some epochs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WindowMeans {
    /// Epochs averaged.
    pub epochs: usize,
    /// Collisions per epoch.
    pub collisions: f64,
    /// Reward per epoch.
    pub reward: f64,
    /// Coverage per epoch.
    pub coverage: f64,
    /// Share of forward actions.
    pub forward_share: f64,
}

impl WindowMeans {
    /// Means over `rows`.
    pub fn of(rows: &[EpochMetrics]) -> WindowMeans {
        let n = rows.len().max(1) as f64;
        let mean = |f: &dyn Fn(&EpochMetrics) -> f64| rows.iter().map(f).sum::<f64>() / n;
        WindowMeans {
            epochs: rows.len(),
            collisions: mean(&|m| m.collisions as f64),
            reward: mean(&|m| m.reward as f64),
            coverage: mean(&|m| m.coverage as f64),
            forward_share: mean(&|m| m.forward_share as f64),
        }
    }
}

fn summarise(config: &ValidConfig, map: &Map, state: &TrainerState) -> Summary {
    let m = &state.metrics;
    let wall_seconds: f64 = state.timing.iter().map(|t| t.wall_seconds).sum();
    let steps: f64 = m.iter().map(|r| r.steps as f64).sum();
    Summary {
        algo: config.algo,
        seed: config.seed,
        map: map.name.clone(),
        epochs: m.len(),
        steps_per_epoch: config.steps_per_epoch,
        first_10: WindowMeans::of(&m[..m.len().min(10)]),
        last_50: WindowMeans::of(&m[m.len().saturating_sub(50)..]),
        wall_seconds,
        steps_per_second: if wall_seconds > 0.0 {
            steps / wall_seconds
        } else {
            0.0
        },
    }
}

/// Where a run writes, and whether it may replace a run already there.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// The run folder; `None` keeps everything in memory.
    pub out: Option<PathBuf>,
    /// Replace the files of an earlier run in `out` (otherwise that is an error).
    pub overwrite: bool,
}

/// Check `dir` can hold a new run, creating it; fails before any training if it cannot.
pub(super) fn prepare_dir(dir: &Path, overwrite: bool) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        return Err(Error::InvalidArgument(format!(
            "{}: the output folder is a file; choose a folder",
            dir.display()
        )));
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    if !overwrite && (dir.join(files::CHECKPOINT).exists() || dir.join(files::METRICS).exists()) {
        return Err(Error::InvalidArgument(format!(
            "{} already holds a run; resume it (`rlnn train --resume {}`), or choose another output folder",
            dir.display(),
            dir.display()
        )));
    }
    Ok(())
}

/// The run folder's files (but the config and the summary) from the trainer's current state,
/// encoded: each path with its bytes, the checkpoint last.
fn output_files(dir: &Path, trainer: &mut Trainer) -> Result<Vec<(PathBuf, Vec<u8>)>> {
    let config = trainer.config().clone();
    let state = trainer.snapshot();
    let checkpoint = dir.join(files::CHECKPOINT);
    let checkpoint_data = checkpoint_bytes(&checkpoint, &config, state)?;
    let mut out = Vec::with_capacity(7);
    match &state.robots {
        None => out.push((
            dir.join(files::METRICS),
            metrics_csv(&state.metrics).into_bytes(),
        )),
        Some(robots) => {
            out.push((
                dir.join(files::METRICS),
                swarm_metrics_csv(&state.metrics, &robots.metrics).into_bytes(),
            ));
            out.push((
                dir.join(files::ROBOTS),
                robots_csv(&robots.metrics).into_bytes(),
            ));
        }
    }
    out.extend([
        (
            dir.join(files::TIMING),
            timing_csv(&state.timing).into_bytes(),
        ),
        (
            dir.join(files::TRAJECTORIES),
            trajectories_csv(&state.trajectories).into_bytes(),
        ),
        (dir.join(files::MODEL), model_bytes(&state.learner)),
        (checkpoint, checkpoint_data),
    ]);
    Ok(out)
}

fn write_files(files: &[(PathBuf, Vec<u8>)]) -> Result<()> {
    files
        .iter()
        .try_for_each(|(path, bytes)| write_atomic(path, bytes))
}

/// Write every file of the run folder from the trainer's current state.
fn write_outputs(dir: &Path, trainer: &mut Trainer) -> Result<()> {
    write_files(&output_files(dir, trainer)?)
}

/// Periodic checkpoints, written on a thread of their own while training goes on: each is
/// encoded first (so it is exactly the state of its epoch), then its files are written and
/// synced to disk. At most one is in flight: the next one, and everything after training, waits
/// for it, and a failed write is reported there. Dropping waits too, so no write outlives the
/// run.
#[derive(Default)]
struct BackgroundWrites(Option<JoinHandle<Result<()>>>);

impl BackgroundWrites {
    fn start(&mut self, files: Vec<(PathBuf, Vec<u8>)>) -> Result<()> {
        self.wait()?;
        self.0 = Some(std::thread::spawn(move || write_files(&files)));
        Ok(())
    }

    fn wait(&mut self) -> Result<()> {
        match self.0.take() {
            None => Ok(()),
            Some(writer) => writer
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic)),
        }
    }
}

impl Drop for BackgroundWrites {
    fn drop(&mut self) {
        if let Some(writer) = self.0.take() {
            let _ = writer.join();
        }
    }
}

/// Train `config` from scratch.
pub fn train(
    config: &ValidConfig,
    options: &RunOptions,
    observer: &mut dyn Observer,
) -> Result<RunOutput> {
    let trainer = start_run(config, options)?;
    drive(trainer, options.out.as_deref(), observer)
}

/// A fresh run of `config`, its folder (if any) prepared and its config written, not yet
/// trained.
pub fn start_run(config: &ValidConfig, options: &RunOptions) -> Result<Trainer> {
    let map = config.load_map()?;
    if let Some(dir) = &options.out {
        prepare_dir(dir, options.overwrite)?;
        write_atomic(&dir.join(files::CONFIG), config.to_toml_string().as_bytes())?;
    }
    Trainer::new(config, &map)
}

/// Continue the run in `dir` from its checkpoint to its configured epochs. The result is
/// bit-identical to a run never interrupted.
pub fn resume(dir: &Path, observer: &mut dyn Observer) -> Result<RunOutput> {
    drive(reopen_run(dir)?, Some(dir), observer)
}

/// The run in `dir` as its checkpoint left it, not yet trained further.
pub fn reopen_run(dir: &Path) -> Result<Trainer> {
    let (config, state) = load_checkpoint(&dir.join(files::CHECKPOINT))?;
    let map = config.load_map()?;
    Trainer::from_state(&config, &map, state)
}

/// After a divergence in epoch `good + 1`, make the run folder's files those of epoch `good`,
/// the last with finite weights, so that it is what `--resume` starts from. The periodic
/// checkpoint there may be up to `checkpoint_every - 1` epochs older (or absent); training is
/// deterministic, so running again from it (or from scratch) to `good` rebuilds that epoch's
/// state exactly. That costs those epochs once more, and only when a run diverges.
fn keep_last_good(dir: &Path, config: &ValidConfig, good: usize) -> Result<()> {
    let map = config.load_map()?;
    let mut trainer = match load_checkpoint(&dir.join(files::CHECKPOINT)) {
        Ok((_, state)) if state.epoch == good => return Ok(()),
        Ok((saved, state)) if state.epoch < good => Trainer::from_state(&saved, &map, state)?,
        _ => Trainer::new(config, &map)?,
    };
    while trainer.epoch() < good {
        trainer.run_epoch()?;
    }
    write_outputs(dir, &mut trainer)
}

/// The error of a run that diverged in `epoch`, its folder (if any) left at the last good
/// epoch.
fn diverged(dir: Option<&Path>, config: &ValidConfig, epoch: usize, message: String) -> Error {
    let message = match dir {
        Some(dir) if epoch > 1 => match keep_last_good(dir, config, epoch - 1) {
            Ok(()) => format!(
                "{message}; {} holds epoch {}, the last good one",
                dir.join(files::CHECKPOINT).display(),
                epoch - 1
            ),
            Err(e) => return e,
        },
        _ => message,
    };
    Error::Diverged { epoch, message }
}

/// Whether a periodic checkpoint is due after the trainer's last epoch.
fn checkpoint_due(trainer: &Trainer) -> bool {
    let every = trainer.config().checkpoint_every;
    every > 0 && trainer.epoch().is_multiple_of(every) && !trainer.is_done()
}

fn drive(
    mut trainer: Trainer,
    dir: Option<&Path>,
    observer: &mut dyn Observer,
) -> Result<RunOutput> {
    let mut writes = BackgroundWrites::default();
    let outcome = trainer.run(observer, |t| match dir {
        Some(dir) if checkpoint_due(t) => writes.start(output_files(dir, t)?),
        _ => Ok(()),
    });
    // Before anything else reads or writes the folder, the last periodic checkpoint is on disk
    // (or its failure is the run's error).
    writes.wait()?;
    match outcome {
        Ok(()) => finish_run(trainer, dir),
        Err(e @ Error::Interrupted { .. }) => {
            if let Some(dir) = dir {
                write_outputs(dir, &mut trainer)?;
            }
            Err(e)
        }
        Err(Error::Diverged { epoch, message }) => {
            Err(diverged(dir, trainer.config(), epoch, message))
        }
        Err(e) => Err(e),
    }
}

/// The end of a run that ran all its epochs: its folder's files and summary written.
fn finish_run(mut trainer: Trainer, dir: Option<&Path>) -> Result<RunOutput> {
    if let Some(dir) = dir {
        write_outputs(dir, &mut trainer)?;
    }
    let config = trainer.config().clone();
    let map = trainer.map().clone();
    let state = trainer.into_state();
    let summary = summarise(&config, &map, &state);
    if let Some(dir) = dir {
        let json = serde_json::to_string_pretty(&summary).expect("summary serialises");
        write_atomic(&dir.join(files::SUMMARY), json.as_bytes())?;
    }
    let (robots, other_learners) = state
        .robots
        .map(|r| (r.metrics, r.learners))
        .unwrap_or_default();
    Ok(RunOutput {
        config,
        metrics: state.metrics,
        robots,
        timing: state.timing,
        trajectories: state.trajectories,
        learner: state.learner,
        other_learners,
        dir: dir.map(Path::to_path_buf),
        summary,
    })
}
