//! A training run end to end: the run folder, periodic checkpoints, resume, and the summary.
//!
//! A run folder holds `config.toml` (resolved), `metrics.csv`, `timing.csv`,
//! `trajectories.csv`, `model.safetensors`, `checkpoint.bin` and `summary.json`; a run of several
//! robots adds `robots.csv` (with a goal task's episode columns per robot), and `metrics.csv` a
//! `robot_collisions` column; a run of a map file or with an event folder adds `pins.toml`
//! ([`super::pins`]).

use std::path::{Path, PathBuf};
use std::thread::JoinHandle;

use serde::{Deserialize, Serialize};

use super::checkpoint::{checkpoint_bytes, load_checkpoint, write_atomic};
use super::config::{Algo, ExperimentConfig, ValidConfig};
use super::files;
use super::learner::Learner;
use super::metrics::{
    EpochMetrics, EpochTiming, RobotEpochMetrics, run_metrics_csv, run_robots_csv, timing_csv,
};
use super::model::model_bytes;
use super::pins::{RunPins, run_map};
use super::runner::{Observer, Trainer, TrainerState};
use super::tensorboard::TensorBoard;
use super::trajectory::{Trajectory, goal_trajectories_csv, trajectories_csv};
use crate::task::GoalEpochMetrics;
use crate::world::{Map, Tier};
use crate::{Error, Result};

/// The result of a finished (or resumed and finished) run.
#[derive(Debug)]
pub struct RunOutput {
    /// The resolved config.
    pub config: ValidConfig,
    /// One row per epoch.
    pub metrics: Vec<EpochMetrics>,
    /// One row per robot per epoch (empty for one robot).
    pub robots: Vec<RobotEpochMetrics>,
    /// A goal task's episode columns, one row per epoch (empty for the wander task).
    pub goals: Vec<GoalEpochMetrics>,
    /// A goal run of several robots: each row of `robots` its episode columns (empty
    /// otherwise).
    pub robot_goals: Vec<GoalEpochMetrics>,
    /// The tier each epoch trained on under the tiers curriculum (empty without one).
    pub tiers: Vec<Tier>,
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
    /// Also write each epoch to a TensorBoard event file in this folder; the run folder pins
    /// it, so a resume writes there too.
    pub tensorboard: Option<PathBuf>,
}

/// Check that `dir` can hold a new run, without creating anything.
fn check_dir(dir: &Path, overwrite: bool) -> Result<()> {
    if dir.as_os_str().is_empty() {
        return Err(Error::InvalidArgument(
            "the output folder is an empty path; name a folder".into(),
        ));
    }
    if dir.exists() && !dir.is_dir() {
        return Err(Error::InvalidArgument(format!(
            "{}: the output folder is a file; choose a folder",
            dir.display()
        )));
    }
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
    let robots = state.robots.as_ref().map(|r| &r.metrics[..]);
    let goals = state.task.as_ref().map(|t| &t.metrics[..]);
    let tiers = state
        .task
        .as_ref()
        .and_then(|t| t.curriculum.as_ref())
        .map(|c| &c.epoch_tiers[..]);
    out.push((
        dir.join(files::METRICS),
        run_metrics_csv(&state.metrics, robots, goals, tiers).into_bytes(),
    ));
    if let Some(robots) = robots {
        let goals = state.task.as_ref().map(|t| &t.robot_metrics[..]);
        out.push((
            dir.join(files::ROBOTS),
            run_robots_csv(robots, goals).into_bytes(),
        ));
    }
    out.extend([
        (
            dir.join(files::TIMING),
            timing_csv(&state.timing).into_bytes(),
        ),
        (
            dir.join(files::TRAJECTORIES),
            match &state.task {
                Some(task) => goal_trajectories_csv(&state.trajectories, &task.trajectory_goals),
                None => trajectories_csv(&state.trajectories),
            }
            .into_bytes(),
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

/// Train `config` from scratch (with an event file when `options.tensorboard` is set).
/// Everything that can refuse the run is checked before its folder or event file is made, so
/// a refusal leaves nothing behind.
pub fn train(
    config: &ValidConfig,
    options: &RunOptions,
    observer: &mut dyn Observer,
) -> Result<RunOutput> {
    let (trainer, pins) = ready_run(config, options)?;
    TensorBoard::watch(options.tensorboard.as_deref(), observer, |o| {
        if let Some(dir) = &options.out {
            create_run_dir(dir, config, &pins)?;
        }
        drive(trainer, options.out.as_deref(), o)
    })
}

/// A fresh run of `config`, its folder (if any) made and its config and pins written, not yet
/// trained (`options.tensorboard` is only pinned: the caller watches the run).
pub fn start_run(config: &ValidConfig, options: &RunOptions) -> Result<Trainer> {
    let (trainer, pins) = ready_run(config, options)?;
    if let Some(dir) = &options.out {
        create_run_dir(dir, config, &pins)?;
    }
    Ok(trainer)
}

/// The trainer and pins of a fresh run, every check done and nothing written.
fn ready_run(config: &ValidConfig, options: &RunOptions) -> Result<(Trainer, RunPins)> {
    let map = config.load_map()?;
    let trainer = Trainer::new(config, &map)?;
    let pins = match &options.out {
        Some(dir) => {
            check_dir(dir, options.overwrite)?;
            RunPins::of_run(config, options.tensorboard.as_deref())?
        }
        None => RunPins::default(),
    };
    Ok((trainer, pins))
}

fn create_run_dir(dir: &Path, config: &ValidConfig, pins: &RunPins) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    write_atomic(&dir.join(files::CONFIG), config.to_toml_string().as_bytes())?;
    pins.write(dir)
}

/// Continue the run in `dir` from its checkpoint to its configured epochs. The result is
/// bit-identical to a run never interrupted. Events go on to the folder the run pinned, if any.
pub fn resume(dir: &Path, observer: &mut dyn Observer) -> Result<RunOutput> {
    resume_with(dir, None, observer)
}

/// [`resume`], writing events to `tensorboard` when it is given (and pinning it for later
/// resumes), else to the folder the run pinned.
pub fn resume_with(
    dir: &Path,
    tensorboard: Option<&Path>,
    observer: &mut dyn Observer,
) -> Result<RunOutput> {
    let trainer = reopen_run(dir)?;
    let mut pins = RunPins::read(dir)?;
    let pinned = pins.clone();
    if let Some(events) = tensorboard {
        pins.tensorboard = Some(std::path::absolute(events).map_err(|e| Error::io(events, e))?);
    }
    TensorBoard::watch(pins.tensorboard.clone().as_deref(), observer, |o| {
        if pins != pinned {
            pins.write(dir)?;
        }
        drive(trainer, Some(dir), o)
    })
}

/// The run in `dir` as its checkpoint left it, not yet trained further: its map the one the
/// folder pins ([`super::pins`]), and its checkpoint refused if it is another run's.
pub fn reopen_run(dir: &Path) -> Result<Trainer> {
    let checkpoint = dir.join(files::CHECKPOINT);
    let (config, state) = load_checkpoint(&checkpoint)?;
    check_same_run(dir, &checkpoint, &config)?;
    let map = run_map(dir, &config, None)?;
    Trainer::from_state(&config, &map, state)
}

/// Refuse a checkpoint whose embedded config is not the run folder's `config.toml` (one
/// copied in from another run): resumed, it would continue that other run in this folder. A
/// folder without a `config.toml` resumes from its checkpoint alone, as before.
fn check_same_run(dir: &Path, checkpoint: &Path, config: &ValidConfig) -> Result<()> {
    let path = dir.join(files::CONFIG);
    if !path.exists() {
        return Ok(());
    }
    let folder = ExperimentConfig::read(&path)?;
    if folder == **config {
        return Ok(());
    }
    Err(Error::bad_file(
        checkpoint,
        format!(
            "belongs to another run: its config differs from {} ({}); copy back this run's \
             checkpoint, or train again",
            path.display(),
            first_difference(&config.to_toml_string(), &folder.to_toml_string())
        ),
    ))
}

/// The first key whose line differs between two configs as TOML: `seed = 3 here, 0 there`.
fn first_difference(checkpoint: &str, folder: &str) -> String {
    let mut table = String::new();
    let mut b = folder.lines();
    for a in checkpoint.lines() {
        let other = b.next().unwrap_or_default();
        if a.starts_with('[') {
            table = a.trim_matches(|c| c == '[' || c == ']').to_string();
        }
        if a != other {
            return match (a.split_once(" = "), other.split_once(" = ")) {
                (Some((key, here)), Some((key2, there))) if key == key2 => {
                    let dotted = if table.is_empty() {
                        key.to_string()
                    } else {
                        format!("{table}.{key}")
                    };
                    format!("`{dotted}` is {here} in the checkpoint, {there} in the folder")
                }
                _ => format!("`{a}` in the checkpoint, `{other}` in the folder"),
            };
        }
    }
    "the folder's has more keys".into()
}

/// After a divergence in epoch `good + 1`, make the run folder's files those of epoch `good`,
/// the last with finite weights, so that it is what `--resume` starts from. The periodic
/// checkpoint there may be up to `checkpoint_every - 1` epochs older (or absent); training is
/// deterministic, so running again from it (or from scratch) to `good` rebuilds that epoch's
/// state exactly. That costs those epochs once more, and only when a run diverges.
fn keep_last_good(dir: &Path, config: &ValidConfig, good: usize) -> Result<()> {
    let map = run_map(dir, config, None)?;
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
    let tiers = state
        .task
        .as_ref()
        .and_then(|t| t.curriculum.as_ref())
        .map(|c| c.epoch_tiers.clone())
        .unwrap_or_default();
    let (goals, robot_goals) = state
        .task
        .map(|t| (t.metrics, t.robot_metrics))
        .unwrap_or_default();
    Ok(RunOutput {
        config,
        metrics: state.metrics,
        robots,
        goals,
        robot_goals,
        tiers,
        timing: state.timing,
        trajectories: state.trajectories,
        learner: state.learner,
        other_learners,
        dir: dir.map(Path::to_path_buf),
        summary,
    })
}
