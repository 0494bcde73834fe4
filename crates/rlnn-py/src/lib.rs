//! `rlnn._rlnn`: the Python bindings of rlnn-core, loaded by the `rlnn` package.
//!
//! - [`env`]: `Env`, the step API with numpy observations; [`vec_env`]: `VecEnv`, n worlds
//!   stepped in one call (the core's `rlnn_core::VecEnv`).
//! - [`train`]: `train`, `resume`, `resolve_config`, `load_run` (the pieces `rlnn.Run` is
//!   built from).
//! - [`model`]: `QNetwork` and `QTable`, trained models from safetensors files.
//! - [`maps`]: `Map`, `load_map`, `builtin_maps`, `nav_suite`.
//! - [`experiment`]: `generate_map`, `evaluate` (a trained run's greedy policy on any map),
//!   `compare` (both learners over seeds on the core's sweep engine).
//! - [`render`]: `FrameRenderer` (frames as numpy arrays, drawn by the core) and `write_gif`.
//! - [`observer`]: the one observer of long calls: progress callbacks, Ctrl-C.
//! - [`errors`]: the one mapping from the core's errors to Python exceptions, and panic guards.
//! - [`sweep`]: `expand_sweep`, `sweep_notices`, `sweep_local`, `run_trial`,
//!   `write_sweep_table`, `mark_trial_stopped`, `trial_status`, `SWEEP_OPTIONS`,
//!   `SWEEP_COLUMNS`, `TABLE_METRICS`, `TUNE_METRICS`, `LANES_REMOVED` (what `rlnn.sweep`
//!   runs, locally or on Ray, and the names it reads).
//! - [`world_view`]: the getters `Env` and `Swarm` share, written once.
//! - [`arrays`], [`convert`], [`columns`]: numpy checks at the boundary; Python data to and
//!   from serde; rows of core structs as dicts and numpy columns.

// pyo3's multiple-pymethods submits each `#[pymethods]` block through inventory, whose macro
// tests `target_os = "qnx"`, a value this toolchain's cfg list lacks: the warning is about
// inventory's expansion in every block, not about this crate's own cfgs.
#![allow(unexpected_cfgs)]

mod arrays;
mod columns;
mod convert;
mod env;
mod errors;
mod experiment;
mod maps;
mod model;
mod observer;
mod render;
mod swarm;
mod sweep;
mod train;
mod vec_env;
mod world_view;

use pyo3::prelude::*;

/// The module's Rust allocations (not Python's) go through mimalloc, as the `rlnn` CLI's do:
/// matrixmultiply allocates an aligned packing buffer for every batched product, which glibc
/// serves slowly. Memory never crosses allocators: a numpy array made from a Rust `Vec` is
/// freed by Rust.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// Raise a Rust panic inside a guarded call: lets the tests check that a panic becomes an
/// `rlnn.RlnnError` rather than an abort. Not part of the public API.
#[pyfunction]
fn _panic_for_test(message: &str) -> PyResult<()> {
    errors::guarded(|| panic!("{message}"))
}

/// The same, inside a call that releases the GIL.
#[pyfunction]
fn _panic_detached_for_test(py: Python<'_>, message: &str) -> PyResult<()> {
    errors::detach_guarded(py, || panic!("{message}"))
}

/// Native core of the rlnn package (import `rlnn` instead).
#[pymodule]
fn _rlnn(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    m.add_class::<env::PyEnv>()?;
    m.add_class::<vec_env::PyVecEnv>()?;
    m.add_class::<swarm::PySwarm>()?;
    m.add_class::<maps::PyMap>()?;
    m.add_class::<model::PyQNetwork>()?;
    m.add_class::<model::PyQTable>()?;
    m.add_function(wrap_pyfunction!(model::export_onnx, m)?)?;
    m.add_class::<render::PyFrameRenderer>()?;
    m.add_function(wrap_pyfunction!(render::write_gif, m)?)?;
    m.add_function(wrap_pyfunction!(maps::load_map, m)?)?;
    m.add_function(wrap_pyfunction!(maps::builtin_maps, m)?)?;
    m.add_function(wrap_pyfunction!(maps::nav_suite, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::generate_map, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::evaluate_episodes, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::compare, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::compare_seeds, m)?)?;
    m.add_function(wrap_pyfunction!(env::check_action, m)?)?;
    m.add_function(wrap_pyfunction!(env::check_continuous_action, m)?)?;
    m.add_function(wrap_pyfunction!(train::train, m)?)?;
    m.add_function(wrap_pyfunction!(train::resume, m)?)?;
    m.add_function(wrap_pyfunction!(train::resolve_config, m)?)?;
    m.add_function(wrap_pyfunction!(train::load_run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::expand_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_local, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::run_trial, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_notices, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::write_sweep_table, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::mark_trial_stopped, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::trial_status, m)?)?;
    m.add("SWEEP_OPTIONS", sweep::sweep_options(m.py())?)?;
    m.add(
        "SWEEP_COLUMNS",
        rlnn_core::experiment::SWEEP_COLUMNS.to_vec(),
    )?;
    m.add(
        "TABLE_METRICS",
        rlnn_core::experiment::TABLE_METRICS.to_vec(),
    )?;
    m.add("TUNE_METRICS", rlnn_core::experiment::TUNE_METRICS.to_vec())?;
    m.add("LANES_REMOVED", rlnn_core::experiment::LANES_REMOVED)?;
    m.add("MAX_SEEDS", rlnn_core::experiment::MAX_SEEDS)?;
    m.add_function(wrap_pyfunction!(_panic_for_test, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_detached_for_test, m)?)?;
    Ok(())
}
