//! The local backend: pending trials on a rayon pool, watched by a [`SweepObserver`].

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use rayon::prelude::*;

use super::table::write_sweep_table;
use super::trial::{check_folder, run_trial_in};
use super::{SweepSpec, Trial, TrialRun, finished_status};
use crate::experiment::{EpochReport, Observer};
use crate::{Error, Result};

/// Progress of a sweep's trials, called from the pool's threads.
pub trait SweepObserver: Sync {
    /// A trial is about to run.
    fn trial_started(&self, _trial: &Trial) {}
    /// After every epoch of a running trial; `Break` stops it (after a checkpoint).
    fn epoch_done(&self, _trial: &Trial, _report: &EpochReport<'_>) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
    /// A trial ended, or was skipped as finished.
    fn trial_done(&self, _trial: &Trial, _run: &TrialRun) {}
    /// Checked before each trial starts: true stops the sweep starting new ones.
    fn stop_requested(&self) -> bool {
        false
    }
}

/// An observer that watches nothing.
pub struct SilentSweep;

impl SweepObserver for SilentSweep {}

struct TrialObserver<'a> {
    inner: &'a dyn SweepObserver,
    trial: &'a Trial,
}

impl Observer for TrialObserver<'_> {
    fn epoch_done(&mut self, report: &EpochReport<'_>) -> ControlFlow<()> {
        self.inner.epoch_done(self.trial, report)
    }
}

/// How the local backend runs a sweep.
#[derive(Clone, Debug, Default)]
pub struct SweepOptions {
    /// Trials run at once, one per thread; 0: one per core.
    pub workers: usize,
    /// Run at most this many of the pending trials, then return (the rest wait for a restart).
    pub max_trials: Option<usize>,
    /// Train every trial from scratch, replacing what its folder holds, finished or not.
    pub overwrite: bool,
}

/// What [`run_sweep`] did.
#[derive(Clone, Debug)]
pub struct SweepReport {
    /// Trials in the spec.
    pub trials: usize,
    /// Already finished when the sweep started, so skipped.
    pub skipped: usize,
    /// Run (to their end) by this call.
    pub ran: usize,
    /// Of those, continued from an interrupted sweep's checkpoint.
    pub resumed: usize,
    /// Every trial is finished.
    pub complete: bool,
    /// Stopped by the observer (Ctrl-C) before the end.
    pub interrupted: bool,
    /// The combined table, written whatever happened, with a row per finished trial.
    pub table: PathBuf,
}

/// Run the spec's trials on a rayon pool into the sweep folder `out` ([`run_trials`]), then
/// write `sweep.csv` whatever happened, with a row per finished trial.
pub fn run_sweep(
    spec: &SweepSpec,
    out: &Path,
    options: &SweepOptions,
    observer: &dyn SweepObserver,
) -> Result<SweepReport> {
    let trials = spec.expand()?;
    run_trials(&trials, out, options, observer, write_sweep_table)
}

/// Run `trials` on a rayon pool of `options.workers` threads into the folder `out`, one run
/// folder per trial, then write the combined table with `table` (its path goes in the report).
/// Finished trials are skipped, so a restart after an interruption picks up where it stopped;
/// every trial's folder is checked before any trial starts. A trial's error other than
/// divergence ends the run (trials already running finish first) and is returned.
pub fn run_trials(
    trials: &[Trial],
    out: &Path,
    options: &SweepOptions,
    observer: &dyn SweepObserver,
    table: impl FnOnce(&[Trial], &Path) -> Result<PathBuf>,
) -> Result<SweepReport> {
    if out.exists() && !out.is_dir() {
        return Err(Error::InvalidArgument(format!(
            "{}: the output folder is a file; choose a folder",
            out.display()
        )));
    }
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let mut pending = Vec::new();
    let mut skipped = 0;
    if !options.overwrite {
        for trial in trials {
            check_folder(&trial.dir(out), trial)?;
        }
    }
    for trial in trials {
        let status = if options.overwrite {
            None
        } else {
            finished_status(&trial.dir(out))?
        };
        match status {
            Some(status) => {
                skipped += 1;
                observer.trial_done(
                    trial,
                    &TrialRun {
                        status,
                        ran: false,
                        resumed: false,
                    },
                );
            }
            None => pending.push(trial),
        }
    }
    let limit = options.max_trials.unwrap_or(usize::MAX).min(pending.len());
    let pending = &pending[..limit];
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.workers)
        .thread_name(|i| format!("rlnn-sweep-{i}"))
        .build()
        .map_err(|e| Error::InvalidArgument(format!("cannot start the sweep's threads: {e}")))?;
    let stop = AtomicBool::new(false);
    let interrupted = AtomicBool::new(false);
    let ran = AtomicUsize::new(0);
    let resumed = AtomicUsize::new(0);
    let first_error: Mutex<Option<Error>> = Mutex::new(None);
    pool.install(|| {
        pending.par_iter().with_max_len(1).for_each(|trial| {
            if stop.load(Ordering::SeqCst) || observer.stop_requested() {
                return;
            }
            observer.trial_started(trial);
            let mut tagged = TrialObserver {
                inner: observer,
                trial,
            };
            match run_trial_in(trial, out, options.overwrite, &mut tagged) {
                Ok(run) => {
                    ran.fetch_add(1, Ordering::SeqCst);
                    resumed.fetch_add(usize::from(run.resumed), Ordering::SeqCst);
                    observer.trial_done(trial, &run);
                }
                Err(Error::Interrupted { .. }) => {
                    interrupted.store(true, Ordering::SeqCst);
                    stop.store(true, Ordering::SeqCst);
                }
                Err(e) => {
                    stop.store(true, Ordering::SeqCst);
                    let mut slot = first_error.lock().expect("error slot");
                    if slot.is_none() {
                        *slot = Some(e);
                    }
                }
            }
        });
    });
    let table = table(trials, out)?;
    if let Some(e) = first_error.into_inner().expect("error slot") {
        return Err(e);
    }
    let ran = ran.into_inner();
    Ok(SweepReport {
        trials: trials.len(),
        skipped,
        ran,
        resumed: resumed.into_inner(),
        complete: skipped + ran == trials.len(),
        interrupted: interrupted.into_inner()
            || (observer.stop_requested() && skipped + ran < trials.len()),
        table,
    })
}
