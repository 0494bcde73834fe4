//! Sweeps: many runs over hyperparameters, maps, algorithms and seeds, from one spec.
//!
//! A spec (TOML, or the same data from Python) names a base config, the swept parameters (each
//! a list, one axis of a grid, or a distribution drawn `samples` times), and the seeds, maps and
//! algorithms. [`SweepSpec`] parses and checks it against the config's real keys and types, so a
//! bad spec fails before any trial starts, naming the key. [`SweepSpec::expand`] turns it into
//! [`Trial`]s deterministically: the same spec always gives the same trials, names and configs.
//!
//! Each trial is a normal run folder (`run.rs`) named `trial-<index>-<hash of its config>` under
//! the sweep folder, plus `trial.json` (its parameters). A trial is finished when its folder holds
//! `summary.json`, or `outcome.json` for a trial that diverged or was stopped by a scheduler; a
//! restarted sweep skips finished trials and resumes half-done ones from their checkpoints.
//! [`run_trial`] runs one trial (what a Ray task calls); [`run_trials`] runs pending ones on a
//! rayon pool (the local backend, and `compare`); [`write_sweep_table`] writes `sweep.csv`.

mod axis;
mod expand;
mod keys;
mod local;
mod options;
mod params;
mod spec;
mod table;
mod trial;

pub use axis::Axis;
pub use expand::Trial;
pub use local::{
    SilentSweep, SweepObserver, SweepOptions, SweepReport, run_sweep, run_trials, trial_events_dir,
};
pub use options::{BackendOption, OptionKind, SWEEP_OPTIONS};
pub use spec::{LANES_KEY, LANES_REMOVED, MAX_SEEDS, MAX_TRIALS, SweepSpec, spec_keys};
pub(super) use table::read_metrics;
pub use table::{SWEEP_COLUMNS, TABLE_METRICS, sweep_table, write_sweep_table};
pub use trial::{TUNE_METRICS, TrialRun, TrialStatus, finished_status, mark_trial, run_trial};

/// File names of a sweep folder and of its trial folders (beside a run folder's
/// [`files`](super::files)).
pub mod sweep_files {
    /// The combined table: one row per finished trial, its parameters and final metrics.
    pub const TABLE: &str = "sweep.csv";
    /// In a trial folder: the trial's index, name, parameters, seed, map and algorithm.
    pub const TRIAL: &str = "trial.json";
    /// In a trial folder: why a trial ended without finishing (diverged, stopped early).
    pub const OUTCOME: &str = "outcome.json";
}
