//! Experiment helpers: `generate_map` (the core's seeded map generator), `evaluate` (a trained
//! run's greedy policy on any map), what `rlnn.experiments.generalise` is built from, and
//! `compare` (both learners over seeds on the core's sweep engine, what `rlnn.compare` runs).

use std::path::{Path, PathBuf};

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use rlnn_core::experiment::{
    Algo, ExperimentConfig, Learner, SweepOptions, ValidConfig, compare as compare_core,
    compare_trials, evaluate as evaluate_core, evaluate_episodes as evaluate_episodes_core,
    load_run_model, run_map,
};
use rlnn_core::world::{Map, MapGenerator, generate_map as generate_core};

use crate::arrays;
use crate::convert::{from_py, serialize_to_py};
use crate::env::seed_value;
use crate::errors::{CoreResultExt, argument_error, detach_guarded, guarded};
use crate::maps::{PyMap, resolve_map};
use crate::observer::{PyObserver, run_watched, watched_outcome};

/// A count argument (`obstacles`, `steps`): a non-negative int, or an `ArgumentError` naming it
/// (PyO3's own extraction raised `OverflowError` for a negative one).
fn count(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<usize> {
    arrays::integer(obj, what, |v| {
        argument_error(format!("{what} must be a non-negative integer, got {v}"))
    })
}

fn obstacles_value(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    count(obj, "obstacles")
}

fn steps_value(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    count(obj, "steps")
}

/// A random map from `seed`: discs, boxes and convex polygons with every gap at least `min_gap`
/// metres, the start pose always free. The same arguments give the same map.
#[pyfunction]
#[pyo3(signature = (seed, *, obstacles = 12, width = 8.0, height = 8.0, min_gap = 0.7, min_size = 0.2, max_size = 0.6))]
pub fn generate_map(
    #[pyo3(from_py_with = seed_value)] seed: u64,
    #[pyo3(from_py_with = obstacles_value)] obstacles: usize,
    width: f32,
    height: f32,
    min_gap: f32,
    min_size: f32,
    max_size: f32,
) -> PyResult<PyMap> {
    let params = MapGenerator {
        width,
        height,
        obstacles,
        min_gap,
        min_size,
        max_size,
        ..MapGenerator::default()
    };
    guarded(|| generate_core(&params, seed).or_raise()).map(|inner| PyMap { inner })
}

/// The config and trained learner of the run folder `run_dir`, and the maps to evaluate it on:
/// `maps`, or when None the run's own (as it trained on it, pinned).
fn load_run_and_maps(
    run_dir: &Path,
    maps: Option<Vec<Map>>,
) -> rlnn_core::Result<(ValidConfig, Learner, Vec<Map>)> {
    let (config, learner) = load_run_model(run_dir)?;
    let maps = match maps {
        Some(maps) => maps,
        None => vec![run_map(run_dir, &config, None)?],
    };
    Ok((config, learner, maps))
}

/// Run the trained policy of the run folder `run_dir` greedily (paper eq. 2) for `steps` steps on
/// `map` (default: the run's own), the env seeded with `seed`. Returns a dict with `collisions`,
/// `reward`, `coverage` (share of the map's free cells visited), `steps` and `forward_share`.
#[pyfunction]
#[pyo3(signature = (run_dir, *, map = None, steps = 1000, seed = 0))]
pub fn evaluate<'py>(
    py: Python<'py>,
    run_dir: PathBuf,
    map: Option<&Bound<'py, PyAny>>,
    #[pyo3(from_py_with = steps_value)] steps: usize,
    #[pyo3(from_py_with = seed_value)] seed: u64,
) -> PyResult<Bound<'py, PyAny>> {
    let map = map.map(resolve_map).transpose()?;
    let result = detach_guarded(py, move || -> rlnn_core::Result<_> {
        let (config, learner, maps) = load_run_and_maps(&run_dir, map.map(|m| vec![m]))?;
        evaluate_core(
            &learner,
            &maps[0],
            &config.env,
            &config.task,
            steps,
            seed,
            config.coverage_cell,
        )
    })?
    .or_raise()?;
    serialize_to_py(py, &result)
}

/// Run the trained policy of the run folder `run_dir` greedily for `episodes` whole episodes of
/// its goal task on `map` (default: the run's own), the env reset with seed `seed + k` for
/// episode k (its start, goal, noise and movers). Returns one dict per episode: `seed`,
/// `outcome` ("reached", "collided" or "timeout"), `start`, `goal`, `steps`, `distance` (to
/// the goal at the end), `travelled` and `shortest` (metres) and `spl`. `map` may be a list
/// of maps: then a list of such lists, one per map, the run loaded once.
#[pyfunction]
#[pyo3(signature = (run_dir, *, map = None, episodes = 10, seed = 0))]
pub fn evaluate_episodes<'py>(
    py: Python<'py>,
    run_dir: PathBuf,
    map: Option<&Bound<'py, PyAny>>,
    #[pyo3(from_py_with = episodes_value)] episodes: usize,
    #[pyo3(from_py_with = seed_value)] seed: u64,
) -> PyResult<Bound<'py, PyAny>> {
    let several =
        map.is_some_and(|m| m.is_instance_of::<PyList>() || m.is_instance_of::<PyTuple>());
    let maps: Option<Vec<_>> = match map {
        Some(m) if several => Some(
            m.try_iter()?
                .map(|m| resolve_map(&m?))
                .collect::<PyResult<_>>()?,
        ),
        Some(m) => Some(vec![resolve_map(m)?]),
        None => None,
    };
    let per_map = detach_guarded(py, move || -> rlnn_core::Result<_> {
        let (config, learner, maps) = load_run_and_maps(&run_dir, maps)?;
        let seeds: Vec<u64> = (0..episodes as u64).map(|k| seed.wrapping_add(k)).collect();
        maps.iter()
            .map(|map| evaluate_episodes_core(&learner, map, &config.env, &config.task, &seeds))
            .collect::<rlnn_core::Result<Vec<_>>>()
    })?
    .or_raise()?;
    match several {
        true => serialize_to_py(py, &per_map),
        false => serialize_to_py(py, &per_map[0]),
    }
}

fn episodes_value(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    count(obj, "episodes")
}

fn algo_value(name: &str) -> PyResult<Algo> {
    Algo::ALL
        .into_iter()
        .find(|a| a.name() == name)
        .ok_or_else(|| {
            argument_error(format!(
                "algos must hold \"rlnn\" or \"tabular\", got {name:?}"
            ))
        })
}

/// Seeds `0..count` of a comparison: a count past the core's `MAX_SEEDS` is refused before
/// the list is built.
#[pyfunction]
pub fn compare_seeds(count: &Bound<'_, PyAny>) -> PyResult<Vec<u64>> {
    let count: u64 = arrays::integer(count, "seeds", |v| {
        argument_error(format!(
            "seeds must be a count from 1 to {} (the most seeds a comparison runs), got {v}",
            rlnn_core::experiment::MAX_SEEDS
        ))
    })?;
    rlnn_core::experiment::compare_seeds("seeds", count).or_raise()
}

/// Train every (algo, seed) of `algos` x `seeds` from `config` (a resolved config dict, as
/// `resolve_config` returns) into `out/<algo>-seed<k>/` on the core's sweep engine, `workers`
/// runs at once (default: one per core), then write `out/compare.csv`. Finished runs are skipped
/// and interrupted ones continue, unless `overwrite`. `callback` gets every epoch's metrics with
/// `trial` (the run's folder name), `algo` and `seed`, from the pool's threads; an exception it
/// raises stops every run. Returns the counts, the table's path and the run folders in order.
#[pyfunction]
#[pyo3(signature = (config, out, *, algos, seeds, overwrite = false, workers = None, callback = None))]
#[allow(clippy::too_many_arguments)]
pub fn compare<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyDict>,
    out: PathBuf,
    algos: Vec<String>,
    seeds: Vec<u64>,
    overwrite: bool,
    workers: Option<usize>,
    callback: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let config: ExperimentConfig = from_py(config.as_any(), "config dict")?;
    let algos = algos
        .iter()
        .map(|a| algo_value(a))
        .collect::<PyResult<Vec<Algo>>>()?;
    if workers == Some(0) {
        return Err(argument_error("workers must be at least 1"));
    }
    // Every config, the map and the list of runs are checked before anything is written.
    let trials = guarded(|| {
        config.validate().or_raise()?;
        compare_trials(&config, &algos, &seeds).or_raise()
    })?;
    let options = SweepOptions {
        workers: workers.unwrap_or(0),
        max_trials: None,
        overwrite,
        tensorboard: None,
    };
    let observer = PyObserver::new(callback, None);
    let watched = run_watched(py, &observer, || {
        compare_core(&config, &algos, &seeds, &out, &options, &observer)
    })?;
    let d = watched_outcome(py, &observer, watched, |report| {
        format!(
            "comparison interrupted with {} of {} runs unfinished; {} keeps their checkpoints: run the same comparison again to continue",
            report.trials - report.skipped - report.ran,
            report.trials,
            out.display()
        )
    })?;
    let runs: Vec<String> = trials
        .iter()
        .map(|t| t.dir(&out).display().to_string())
        .collect();
    d.set_item("runs", runs)?;
    Ok(d)
}
