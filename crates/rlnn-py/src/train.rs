//! Training from Python over the same core code as `rlnn train`: the config resolved from a dict,
//! a TOML path or the defaults, keyword overrides on top (as the CLI's flags), the GIL released
//! while it runs, Ctrl-C and progress callbacks seen at every epoch boundary.

use std::path::PathBuf;

use numpy::PyArray1;
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rlnn_core::Error;
use rlnn_core::experiment::{
    self, Algo, EpochMetrics, EpochTiming, ExperimentConfig, Learner, Learners, Observer,
    Overrides, RobotEpochMetrics, RunOptions, RunOutput, SavedRun, Summary, Trajectory,
    ValidConfig,
};
use rlnn_core::task::GoalEpochMetrics;
use rlnn_core::world::Tier;

use crate::columns::columns;
use crate::convert::{from_py, serialize_to_py};
use crate::errors::{CoreError, CoreResultExt, argument_error, detach_guarded, guarded};
use crate::model::model_object;
use crate::observer::PyObserver;

/// The experiment config from `None` (defaults), a dict of the TOML schema, or a path, as
/// given (its values are checked with the overrides over them), and the file it came from.
fn base_config(config: Option<&Bound<'_, PyAny>>) -> PyResult<(ExperimentConfig, Option<String>)> {
    match config {
        None => Ok((ExperimentConfig::default(), None)),
        Some(o) if o.is_none() => Ok((ExperimentConfig::default(), None)),
        Some(o) if o.cast::<PyDict>().is_ok() => {
            let mut config: ExperimentConfig = from_py(o, "config dict")?;
            let given = crate::env::sets_key(o, "env", "on_collision")?;
            config.task.resolve_on_collision(&mut config.env, given);
            Ok((config, None))
        }
        Some(o) => {
            let path: PathBuf = o.extract().map_err(|_| {
                argument_error(format!(
                    "config must be None, a dict or a path to an experiment TOML file, got {}",
                    crate::arrays::describe(o)
                ))
            })?;
            let config = guarded(|| ExperimentConfig::read(&path).or_raise())?;
            Ok((config, Some(path.display().to_string())))
        }
    }
}

/// A whole-number keyword override (`epochs=...`): an int out of the key's range is a
/// `ConfigError` naming the key, as the same value in a config dict would be.
fn count<T: TryFrom<i128>>(obj: Option<&Bound<'_, PyAny>>, key: &str) -> PyResult<Option<T>> {
    obj.map(|o| {
        crate::arrays::integer(o, key, |v| {
            CoreError(Error::config(
                key,
                format!("must be a whole number in 0..2**64, got {v}"),
            ))
            .into()
        })
    })
    .transpose()
}

/// `config` with `overrides` over it, validated, its map checked to load.
fn resolve(config: Option<&Bound<'_, PyAny>>, overrides: Overrides) -> PyResult<ValidConfig> {
    let (base, source) = base_config(config)?;
    guarded(|| {
        let c = overrides.apply(base, source.as_deref()).or_raise()?;
        c.load_map().or_raise()?;
        Ok(c)
    })
}

/// Run `work` (a core training call) with the GIL released, then turn its result into the dict
/// `rlnn.Run` is built from; a stop by Ctrl-C or by the callback raises after the checkpoint.
fn run_detached(
    py: Python<'_>,
    callback: Option<Py<PyAny>>,
    out: Option<PathBuf>,
    work: impl FnOnce(&mut dyn Observer) -> rlnn_core::Result<RunOutput> + Send,
) -> PyResult<Py<PyDict>> {
    let observer = PyObserver::new(callback, None);
    let result = detach_guarded(py, || {
        let mut watcher = &observer;
        work(&mut watcher)
    })?;
    match result {
        Ok(output) => Ok(output_dict(py, output)?.unbind()),
        Err(Error::Interrupted { epoch }) => {
            let kept = match &out {
                Some(dir) => format!(
                    "; the checkpoint in {} keeps it (resume with rlnn.resume({:?}))",
                    dir.display(),
                    dir.display().to_string()
                ),
                None => " (no output folder was given, so nothing was kept)".to_string(),
            };
            match observer.take_error() {
                Some(e) if !e.is_instance_of::<PyKeyboardInterrupt>(py) => Err(e),
                _ => Err(PyKeyboardInterrupt::new_err(format!(
                    "training interrupted after epoch {epoch}{kept}"
                ))),
            }
        }
        Err(e) => Err(CoreError(e).into()),
    }
}

/// The pieces of a run, what `rlnn.Run` is built from.
struct RunParts<'a> {
    config: &'a ValidConfig,
    metrics: &'a [EpochMetrics],
    robots: &'a [RobotEpochMetrics],
    goals: &'a [GoalEpochMetrics],
    robot_goals: &'a [GoalEpochMetrics],
    tiers: &'a [Tier],
    timing: &'a [EpochTiming],
    trajectories: &'a [Trajectory],
    summary: Option<&'a Summary>,
    dir: Option<&'a std::path::Path>,
}

fn run_dict<'py>(
    py: Python<'py>,
    run: RunParts<'_>,
    learner: Learner,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("config", serialize_to_py(py, run.config)?)?;
    // The core's own types, so values are bit-identical to the CLI's files.
    let metrics = columns(py, run.metrics)?;
    if !run.robots.is_empty() {
        // As metrics.csv's last column: each epoch's robot-robot collisions over the robots.
        let per_epoch = experiment::robot_collisions_per_epoch(run.metrics, run.robots);
        let per_epoch = per_epoch.into_iter().map(i64::from);
        metrics.set_item("robot_collisions", PyArray1::from_iter(py, per_epoch))?;
        let robots = columns(py, run.robots)?;
        // As robots.csv: a goal run's episode columns after each robot's own, unless its rows
        // predate them (then the file has none either).
        if run.config.task.is_goal() && run.robot_goals.len() == run.robots.len() {
            robots.update(columns(py, run.robot_goals)?.as_mapping())?;
        }
        d.set_item("robots", robots)?;
    } else {
        d.set_item("robots", py.None())?;
    }
    // As metrics.csv: a goal task's episode columns, then a curriculum's `tier`.
    if run.config.task.is_goal() {
        metrics.update(columns(py, run.goals)?.as_mapping())?;
    }
    if !run.config.task.curriculum.is_none() {
        let names: Vec<&str> = run.tiers.iter().map(|t| t.name()).collect();
        let tiers = py.import("numpy")?.call_method1("array", (names, "U"))?;
        metrics.set_item("tier", tiers)?;
    }
    d.set_item("metrics", metrics)?;
    d.set_item(
        "wall_seconds",
        PyArray1::from_iter(py, run.timing.iter().map(|t| t.wall_seconds)),
    )?;
    d.set_item("trajectories", trajectories(py, run.trajectories)?)?;
    d.set_item(
        "summary",
        run.summary.map(|s| serialize_to_py(py, s)).transpose()?,
    )?;
    d.set_item("dir", run.dir.map(|p| p.display().to_string()))?;
    d.set_item("model", model_object(py, learner, run.config)?)?;
    Ok(d)
}

fn output_dict(py: Python<'_>, output: RunOutput) -> PyResult<Bound<'_, PyDict>> {
    let parts = RunParts {
        config: &output.config,
        metrics: &output.metrics,
        robots: &output.robots,
        goals: &output.goals,
        robot_goals: &output.robot_goals,
        tiers: &output.tiers,
        timing: &output.timing,
        trajectories: &output.trajectories,
        summary: Some(&output.summary),
        dir: output.dir.as_deref(),
    };
    run_dict(py, parts, output.learner)
}

/// Each trajectory as a dict: `epoch`, `kind` and its points' columns.
fn trajectories<'py>(py: Python<'py>, list: &[Trajectory]) -> PyResult<Bound<'py, PyList>> {
    let out = PyList::empty(py);
    for t in list {
        let d = columns(py, &t.points)?;
        d.set_item("epoch", t.epoch)?;
        d.set_item("kind", t.kind.name())?;
        out.append(d)?;
    }
    Ok(out)
}

/// Train a learner (the core of `rlnn.train`) from `config` (None, a dict or a TOML path, as
/// `resolve_config` takes it; `rlnn.train` passes the dict that call returned with its keyword
/// overrides in); returns the pieces of an `rlnn.Run` as a dict.
#[pyfunction]
#[pyo3(signature = (config = None, *, out = None, overwrite = false, callback = None, tensorboard = None))]
pub fn train(
    py: Python<'_>,
    config: Option<&Bound<'_, PyAny>>,
    out: Option<PathBuf>,
    overwrite: bool,
    callback: Option<Py<PyAny>>,
    tensorboard: Option<PathBuf>,
) -> PyResult<Py<PyDict>> {
    let config = resolve(config, Overrides::default())?;
    let options = RunOptions {
        out: out.clone(),
        overwrite,
        tensorboard,
    };
    run_detached(py, callback, out, move |observer| {
        experiment::train(&config, &options, observer)
    })
}

/// Continue the run in folder `dir` from its checkpoint to its configured epochs.
#[pyfunction]
#[pyo3(signature = (dir, *, callback = None, tensorboard = None))]
pub fn resume(
    py: Python<'_>,
    dir: PathBuf,
    callback: Option<Py<PyAny>>,
    tensorboard: Option<PathBuf>,
) -> PyResult<Py<PyDict>> {
    let out = Some(dir.clone());
    run_detached(py, callback, out, move |observer| {
        experiment::resume_with(&dir, tensorboard.as_deref(), observer)
    })
}

/// The learners of their config name; any other name is a `ConfigError` naming `learners`.
fn learners_of(name: &str) -> PyResult<Learners> {
    [Learners::Shared, Learners::Independent]
        .into_iter()
        .find(|l| l.name() == name)
        .ok_or_else(|| {
            CoreError(Error::config(
                "learners",
                format!("must be \"shared\" or \"independent\", got {name:?}"),
            ))
            .into()
        })
}

/// The resolved config of `config` and the overrides, as a dict, without training.
#[pyfunction]
#[pyo3(signature = (config = None, *, map = None, algo = None, epochs = None, steps_per_epoch = None, seed = None, checkpoint_every = None, robots = None, learners = None, start = None))]
#[allow(clippy::too_many_arguments)]
pub fn resolve_config<'py>(
    py: Python<'py>,
    config: Option<&Bound<'py, PyAny>>,
    map: Option<PathBuf>,
    algo: Option<String>,
    epochs: Option<&Bound<'_, PyAny>>,
    steps_per_epoch: Option<&Bound<'_, PyAny>>,
    seed: Option<&Bound<'_, PyAny>>,
    checkpoint_every: Option<&Bound<'_, PyAny>>,
    robots: Option<&Bound<'_, PyAny>>,
    learners: Option<String>,
    start: Option<&Bound<'_, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    // The keyword overrides, as the CLI's flags (`rlnn.train` passes its own through here).
    let overrides = Overrides {
        map: map.map(|p| p.display().to_string()),
        algo: algo
            .map(|name| name.parse::<Algo>().or_raise())
            .transpose()?,
        epochs: count(epochs, "epochs")?,
        steps_per_epoch: count(steps_per_epoch, "steps_per_epoch")?,
        seed: count(seed, "seed")?,
        checkpoint_every: count(checkpoint_every, "checkpoint_every")?,
        robots: count(robots, "env.robots")?,
        learners: learners.map(|name| learners_of(&name)).transpose()?,
        start: start
            .filter(|s| !s.is_none())
            .map(crate::maps::start_pose)
            .transpose()?,
    };
    let config = resolve(config, overrides)?;
    serialize_to_py(py, &config)
}

/// Read the run folder `dir` (what `rlnn train` or `rlnn.train(out=...)` wrote); returns the
/// pieces of an `rlnn.Run` as a dict, as `train` does (`summary` is None for a run that did not
/// finish).
#[pyfunction]
pub fn load_run(py: Python<'_>, dir: PathBuf) -> PyResult<Py<PyDict>> {
    let run: SavedRun = detach_guarded(py, move || experiment::load_run(&dir))?.or_raise()?;
    let parts = RunParts {
        config: &run.config,
        metrics: &run.metrics,
        robots: &run.robots,
        goals: &run.goals,
        robot_goals: &run.robot_goals,
        tiers: &run.tiers,
        timing: &run.timing,
        trajectories: &run.trajectories,
        summary: run.summary.as_ref(),
        dir: Some(&run.dir),
    };
    Ok(run_dict(py, parts, run.learner)?.unbind())
}
