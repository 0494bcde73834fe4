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
    self, Algo, EpochMetrics, ExperimentConfig, Observer, RunOptions, RunOutput, Trajectory,
};

use crate::convert::{from_py, serialize_to_py};
use crate::errors::{CoreError, CoreResultExt, argument_error, detach_guarded, guarded};
use crate::model::model_object;
use crate::observer::PyObserver;

/// The experiment config from `None` (defaults), a dict of the TOML schema, or a path.
fn base_config(config: Option<&Bound<'_, PyAny>>) -> PyResult<ExperimentConfig> {
    match config {
        None => Ok(ExperimentConfig::default()),
        Some(o) if o.is_none() => Ok(ExperimentConfig::default()),
        Some(o) if o.cast::<PyDict>().is_ok() => from_py(o, "config dict"),
        Some(o) => {
            let path: PathBuf = o.extract().map_err(|_| {
                argument_error(format!(
                    "config must be None, a dict or a path to an experiment TOML file, got {}",
                    crate::arrays::describe(o)
                ))
            })?;
            guarded(|| ExperimentConfig::load(&path).or_raise())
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

/// Keyword overrides of a run's config, as the CLI's flags.
#[derive(Default)]
struct Overrides {
    map: Option<String>,
    algo: Option<String>,
    epochs: Option<usize>,
    steps_per_epoch: Option<usize>,
    seed: Option<u64>,
    checkpoint_every: Option<usize>,
}

fn resolve(config: Option<&Bound<'_, PyAny>>, o: Overrides) -> PyResult<ExperimentConfig> {
    let mut c = base_config(config)?;
    if let Some(map) = o.map {
        c.map = map;
    }
    if let Some(algo) = o.algo {
        c.algo = match algo.as_str() {
            "rlnn" => Algo::Rlnn,
            "tabular" => Algo::Tabular,
            other => {
                return Err(CoreError(Error::config(
                    "algo",
                    format!("must be \"rlnn\" or \"tabular\", got {other:?}"),
                ))
                .into());
            }
        };
    }
    if let Some(v) = o.epochs {
        c.epochs = v;
    }
    if let Some(v) = o.steps_per_epoch {
        c.steps_per_epoch = v;
    }
    if let Some(v) = o.seed {
        c.seed = v;
    }
    if let Some(v) = o.checkpoint_every {
        c.checkpoint_every = v;
    }
    guarded(|| {
        c.validate().or_raise()?;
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
    let result = detach_guarded(py, || work(&mut &observer))?;
    match result {
        Ok(output) => Ok(run_dict(py, output)?.unbind()),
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

fn run_dict<'py>(py: Python<'py>, output: RunOutput) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("config", serialize_to_py(py, &output.config)?)?;
    d.set_item("metrics", metric_columns(py, &output.metrics)?)?;
    d.set_item(
        "wall_seconds",
        PyArray1::from_iter(py, output.timing.iter().map(|t| t.wall_seconds)),
    )?;
    d.set_item("trajectories", trajectories(py, &output.trajectories)?)?;
    d.set_item("summary", serialize_to_py(py, &output.summary)?)?;
    d.set_item("dir", output.dir.as_ref().map(|p| p.display().to_string()))?;
    d.set_item("model", model_object(py, output.learner)?)?;
    Ok(d)
}

/// The metrics table as columns in `metrics.csv`'s order: counts int64, the rest float32 (the
/// core's own type, so values are bit-identical to the CLI's file).
fn metric_columns<'py>(py: Python<'py>, rows: &[EpochMetrics]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let int = |f: fn(&EpochMetrics) -> i64| PyArray1::from_iter(py, rows.iter().map(f));
    let float = |f: fn(&EpochMetrics) -> f32| PyArray1::from_iter(py, rows.iter().map(f));
    d.set_item("epoch", int(|m| m.epoch as i64))?;
    d.set_item("collisions", int(|m| m.collisions as i64))?;
    d.set_item("reward", float(|m| m.reward))?;
    d.set_item("mean_td_loss", float(|m| m.mean_td_loss))?;
    d.set_item("temperature", float(|m| m.temperature))?;
    d.set_item("forward_share", float(|m| m.forward_share))?;
    d.set_item("longest_free_steps", int(|m| m.longest_free_steps as i64))?;
    d.set_item("coverage", float(|m| m.coverage))?;
    d.set_item("steps", int(|m| m.steps as i64))?;
    Ok(d)
}

fn trajectories<'py>(py: Python<'py>, list: &[Trajectory]) -> PyResult<Bound<'py, PyList>> {
    let out = PyList::empty(py);
    for t in list {
        let d = PyDict::new(py);
        d.set_item("epoch", t.epoch)?;
        d.set_item("kind", t.kind.name())?;
        d.set_item(
            "step",
            PyArray1::from_iter(py, t.points.iter().map(|p| p.step as i64)),
        )?;
        d.set_item("x", PyArray1::from_iter(py, t.points.iter().map(|p| p.x)))?;
        d.set_item("y", PyArray1::from_iter(py, t.points.iter().map(|p| p.y)))?;
        d.set_item(
            "theta",
            PyArray1::from_iter(py, t.points.iter().map(|p| p.theta)),
        )?;
        d.set_item(
            "collision",
            PyArray1::from_iter(py, t.points.iter().map(|p| p.collision)),
        )?;
        out.append(d)?;
    }
    Ok(out)
}

/// Train a learner (the core of `rlnn.train`); returns the pieces of an `rlnn.Run` as a dict.
#[pyfunction]
#[pyo3(signature = (config = None, *, map = None, algo = None, epochs = None, steps_per_epoch = None, seed = None, checkpoint_every = None, out = None, overwrite = false, callback = None))]
#[allow(clippy::too_many_arguments)]
pub fn train(
    py: Python<'_>,
    config: Option<&Bound<'_, PyAny>>,
    map: Option<PathBuf>,
    algo: Option<String>,
    epochs: Option<&Bound<'_, PyAny>>,
    steps_per_epoch: Option<&Bound<'_, PyAny>>,
    seed: Option<&Bound<'_, PyAny>>,
    checkpoint_every: Option<&Bound<'_, PyAny>>,
    out: Option<PathBuf>,
    overwrite: bool,
    callback: Option<Py<PyAny>>,
) -> PyResult<Py<PyDict>> {
    let map = map.map(|p| p.display().to_string());
    let config = resolve(
        config,
        Overrides {
            map,
            algo,
            epochs: count(epochs, "epochs")?,
            steps_per_epoch: count(steps_per_epoch, "steps_per_epoch")?,
            seed: count(seed, "seed")?,
            checkpoint_every: count(checkpoint_every, "checkpoint_every")?,
        },
    )?;
    let options = RunOptions {
        out: out.clone(),
        overwrite,
    };
    run_detached(py, callback, out, move |observer| {
        experiment::train(&config, &options, observer)
    })
}

/// Continue the run in folder `dir` from its checkpoint to its configured epochs.
#[pyfunction]
#[pyo3(signature = (dir, *, callback = None))]
pub fn resume(py: Python<'_>, dir: PathBuf, callback: Option<Py<PyAny>>) -> PyResult<Py<PyDict>> {
    let out = Some(dir.clone());
    run_detached(py, callback, out, move |observer| {
        experiment::resume(&dir, observer)
    })
}

/// The resolved config of `config` and the overrides, as a dict, without training.
#[pyfunction]
#[pyo3(signature = (config = None, *, map = None, algo = None, epochs = None, steps_per_epoch = None, seed = None, checkpoint_every = None))]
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
) -> PyResult<Bound<'py, PyAny>> {
    let map = map.map(|p| p.display().to_string());
    let config = resolve(
        config,
        Overrides {
            map,
            algo,
            epochs: count(epochs, "epochs")?,
            steps_per_epoch: count(steps_per_epoch, "steps_per_epoch")?,
            seed: count(seed, "seed")?,
            checkpoint_every: count(checkpoint_every, "checkpoint_every")?,
        },
    )?;
    serialize_to_py(py, &config)
}
