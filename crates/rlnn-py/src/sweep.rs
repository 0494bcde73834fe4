//! Sweeps from Python over the core's code: the spec parsed, checked and expanded by the core
//! (`expand_sweep`, `sweep_notices`), the local backend (`sweep_local`, the core's rayon pool),
//! for the Ray backend one trial at a time (`run_trial`, what each Ray Tune trial calls), and
//! the combined table (`write_sweep_table`). Long calls release the GIL; Ctrl-C stops trials at
//! an epoch boundary.

use std::collections::BTreeMap;
use std::path::PathBuf;

use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rlnn_core::Error;
use rlnn_core::experiment::{
    ExperimentConfig, OptionKind, SWEEP_OPTIONS, SweepOptions, SweepSpec, TensorBoard, Trial,
    TrialRun, TrialStatus, finished_status, mark_trial, run_sweep,
    write_sweep_table as core_write_table,
};
use serde_json::Value;

use crate::convert::{serialize_to_py, to_json, to_py};
use crate::errors::{CoreError, CoreResultExt, argument_error, detach_guarded, guarded};
use crate::observer::{PyObserver, run_watched, trial_event, watched_outcome};

/// A spec from a dict (the TOML's keys) or a path to a spec TOML file.
fn load_spec(spec: &Bound<'_, PyAny>) -> PyResult<SweepSpec> {
    if spec.cast::<PyDict>().is_ok() {
        let value = to_json(spec, "")?;
        return guarded(|| SweepSpec::from_value(value, "sweep spec", None).or_raise());
    }
    let path: PathBuf = spec.extract().map_err(|_| {
        argument_error(format!(
            "spec must be a dict or a path to a sweep TOML file, got {}",
            crate::arrays::describe(spec)
        ))
    })?;
    guarded(|| SweepSpec::load(&path).or_raise())
}

fn expand(spec: &SweepSpec) -> PyResult<Vec<Trial>> {
    guarded(|| spec.expand().or_raise())
}

fn trial_dict<'py>(py: Python<'py>, t: &Trial) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("index", t.index)?;
    d.set_item("name", &t.name)?;
    let params = PyDict::new(py);
    for (k, v) in &t.params {
        params.set_item(k, to_py(py, v)?)?;
    }
    d.set_item("params", params)?;
    d.set_item("algo", t.config.algo.name())?;
    d.set_item("map", &t.config.map)?;
    d.set_item("seed", t.config.seed)?;
    d.set_item("epochs", t.config.epochs)?;
    d.set_item("config", serialize_to_py(py, &t.config)?)?;
    d.set_item("config_toml", t.config.to_toml_string())?;
    Ok(d)
}

/// Every trial of `spec` (a dict or a path to a spec TOML), in order, as dicts with `index`,
/// `name`, `params`, `algo`, `map`, `seed`, `epochs`, `config` and `config_toml`; with the sweep
/// folder `out`, also `status`: how the trial ended there (`"done"`, `"diverged"`, `"stopped"`)
/// or None if it has not.
#[pyfunction]
#[pyo3(signature = (spec, out = None))]
pub fn expand_sweep<'py>(
    py: Python<'py>,
    spec: &Bound<'py, PyAny>,
    out: Option<PathBuf>,
) -> PyResult<Bound<'py, PyList>> {
    let spec = load_spec(spec)?;
    let list = PyList::empty(py);
    for t in expand(&spec)? {
        let d = trial_dict(py, &t)?;
        if let Some(out) = &out {
            let status = guarded(|| finished_status(&t.dir(out)).or_raise())?;
            d.set_item("status", status.as_ref().map(TrialStatus::name))?;
        }
        list.append(d)?;
    }
    Ok(list)
}

/// What `spec` (a dict or a path to a spec TOML) asks for that no longer has an effect (a
/// `lanes` key), one line each, for the caller to warn about once.
#[pyfunction]
pub fn sweep_notices(spec: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
    Ok(load_spec(spec)?.notices)
}

/// Run `spec`'s unfinished trials on this machine into the sweep folder `out`, `workers` at a
/// time (default: one per core), at most `max_trials` of them; write `sweep.csv`. `callback` is
/// called with a dict for every trial that ends or is skipped as finished. With `tensorboard`,
/// each trial's epochs also go to event files in `tensorboard/<trial name>/`. Returns counts.
#[pyfunction]
#[pyo3(signature = (spec, out, *, workers = None, max_trials = None, callback = None, tensorboard = None))]
pub fn sweep_local<'py>(
    py: Python<'py>,
    spec: &Bound<'py, PyAny>,
    out: PathBuf,
    workers: Option<usize>,
    max_trials: Option<usize>,
    callback: Option<Py<PyAny>>,
    tensorboard: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = load_spec(spec)?;
    // Expanding checks every trial before the output folder is touched.
    expand(&spec)?;
    if workers == Some(0) || max_trials == Some(0) {
        let key = if workers == Some(0) {
            "workers"
        } else {
            "max_trials"
        };
        return Err(argument_error(format!("{key} must be at least 1")));
    }
    let options = SweepOptions {
        workers: workers.unwrap_or(0),
        max_trials,
        overwrite: false,
        tensorboard,
    };
    let observer = PyObserver::new(None, callback);
    let watched = run_watched(py, &observer, || {
        run_sweep(&spec, &out, &options, &observer)
    })?;
    watched_outcome(py, &observer, watched, |report| {
        format!(
            "sweep interrupted with {} of {} trials unfinished; {} keeps them: run the same sweep again to continue",
            report.trials - report.skipped - report.ran,
            report.trials,
            out.display()
        )
    })
}

/// A trial back from its dict (one of `expand_sweep`'s), checked against its name.
fn trial_from_dict(trial: &Bound<'_, PyDict>) -> PyResult<Trial> {
    let item = |key: &str| {
        trial.get_item(key)?.ok_or_else(|| {
            argument_error(format!(
                "trial dict has no `{key}` (use one from expand_sweep)"
            ))
        })
    };
    let index: usize = item("index")?.extract()?;
    let name: String = item("name")?.extract()?;
    let toml: String = item("config_toml")?.extract()?;
    let params = match to_json(&item("params")?, "params")? {
        Value::Object(map) => map.into_iter().collect::<BTreeMap<String, Value>>(),
        _ => return Err(argument_error("trial `params` must be a dict")),
    };
    guarded(|| {
        let config = ExperimentConfig::from_toml_str(&toml, &name)
            .or_raise()?
            .into_inner();
        Trial::from_parts(index, &name, params, config).or_raise()
    })
}

/// Run one trial (a dict from `expand_sweep`) into its folder under the sweep folder `out`:
/// skipped when finished, resumed from its checkpoint when half done. `callback` gets every
/// epoch's metrics; returning `False` stops the trial for good (recorded as `stopped`, with
/// `stop_reason`, default "stopped by the caller"). With `tensorboard`, its epochs also go to an
/// event file in that folder (the trial's own). Returns the trial's status.
#[pyfunction]
#[pyo3(signature = (trial, out, *, callback = None, stop_reason = None, tensorboard = None))]
pub fn run_trial<'py>(
    py: Python<'py>,
    trial: &Bound<'py, PyDict>,
    out: PathBuf,
    callback: Option<Py<PyAny>>,
    stop_reason: Option<String>,
    tensorboard: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let trial = trial_from_dict(trial)?;
    let observer = PyObserver::new(callback, None)
        .for_trial(&trial.name)
        .stopping_on_false();
    let result = detach_guarded(py, || {
        let mut watcher = &observer;
        TensorBoard::watch(tensorboard.as_deref(), &mut watcher, |o| {
            rlnn_core::experiment::run_trial(&trial, &out, o)
        })
    })?;
    let run = match result {
        Ok(run) => run,
        Err(Error::Interrupted { epoch }) => {
            if let Some(e) = observer.take_error() {
                return Err(e);
            }
            if !observer.declined() {
                return Err(PyKeyboardInterrupt::new_err(format!(
                    "trial {} interrupted after epoch {epoch}; its checkpoint stands and a rerun continues it",
                    trial.name
                )));
            }
            let status = TrialStatus::Stopped {
                epoch,
                reason: stop_reason.unwrap_or_else(|| "stopped by the caller".to_string()),
            };
            guarded(|| mark_trial(&trial.dir(&out), &status).or_raise())?;
            TrialRun {
                status,
                ran: true,
                resumed: false,
            }
        }
        Err(e) => return Err(CoreError(e).into()),
    };
    trial_event(py, &run)
}

/// Write `sweep.csv` in the sweep folder `out` from the finished trials' folders; returns its
/// path.
#[pyfunction]
pub fn write_sweep_table(spec: &Bound<'_, PyAny>, out: PathBuf) -> PyResult<String> {
    let spec = load_spec(spec)?;
    let trials = expand(&spec)?;
    guarded(|| {
        core_write_table(&trials, &out)
            .map(|p| p.display().to_string())
            .or_raise()
    })
}

/// Record that a Tune scheduler stopped `trial` (a dict from `expand_sweep`) after `epoch`, in
/// its folder under `out`, so a rerun of the sweep skips it. Does nothing to a trial that
/// finished anyway or never started.
#[pyfunction]
pub fn mark_trial_stopped(
    trial: &Bound<'_, PyDict>,
    out: PathBuf,
    epoch: usize,
    reason: String,
) -> PyResult<bool> {
    let trial = trial_from_dict(trial)?;
    let dir = trial.dir(&out);
    guarded(|| {
        if !dir.is_dir() || finished_status(&dir).or_raise()?.is_some() {
            return Ok(false);
        }
        mark_trial(&dir, &TrialStatus::Stopped { epoch, reason }).or_raise()?;
        Ok(true)
    })
}

/// How `trial` (a dict from `expand_sweep`) ended in the sweep folder `out`: `"done"`,
/// `"diverged"`, `"stopped"`, or None if it has not.
#[pyfunction]
pub fn trial_status(trial: &Bound<'_, PyDict>, out: PathBuf) -> PyResult<Option<&'static str>> {
    let trial = trial_from_dict(trial)?;
    let status = guarded(|| finished_status(&trial.dir(&out)).or_raise())?;
    Ok(status.as_ref().map(TrialStatus::name))
}

/// The sweep backends' options, from the core's one table (what `rlnn sweep` builds its flags
/// from; Ray's own are `rlnn._ray`'s): dicts with `flag` (`max-trials`), `keyword`
/// (`max_trials`), `help`, `kind` (`"text"` or `"count"`) and `metavar`.
pub fn sweep_options(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    let list = PyList::empty(py);
    for o in SWEEP_OPTIONS {
        let d = PyDict::new(py);
        d.set_item("flag", o.flag)?;
        d.set_item("keyword", o.keyword())?;
        d.set_item("help", o.help)?;
        let kind = match o.kind {
            OptionKind::Text => "text",
            OptionKind::Count => "count",
        };
        d.set_item("kind", kind)?;
        d.set_item("metavar", o.value_name)?;
        list.append(d)?;
    }
    Ok(list)
}
