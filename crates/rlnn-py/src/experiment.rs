//! Experiment helpers: `generate_map` (the core's seeded map generator) and `evaluate` (a
//! trained run's greedy policy on any map), what `rlnn.experiments.generalise` is built from.

use std::path::PathBuf;

use pyo3::prelude::*;
use rlnn_core::experiment::{evaluate as evaluate_core, load_run_model};
use rlnn_core::world::{MapGenerator, generate_map as generate_core};

use crate::arrays;
use crate::convert::serialize_to_py;
use crate::env::seed_value;
use crate::errors::{CoreResultExt, argument_error, detach_guarded, guarded};
use crate::maps::{PyMap, resolve_map};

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
        let (config, learner) = load_run_model(&run_dir)?;
        let map = match map {
            Some(m) => m,
            None => config.load_map()?,
        };
        evaluate_core(
            &learner,
            &map,
            &config.env,
            steps,
            seed,
            config.coverage_cell,
        )
    })?
    .or_raise()?;
    serialize_to_py(py, &result)
}
