//! The local backend: pending trials on a rayon pool, watched by a [`SweepObserver`].

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use super::table::write_sweep_table;
use super::trial::{check_folder, run_trial_in};
use super::{SweepSpec, Trial, TrialRun, finished_status};
use crate::experiment::{EpochReport, Observer, TensorBoard};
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
    /// Write each trial's epochs to a TensorBoard event file in `<this folder>/<trial name>/`,
    /// so TensorBoard shows the trials side by side. Events change no result.
    pub tensorboard: Option<PathBuf>,
}

/// The folder of a trial's event files under the sweep's TensorBoard folder `root`.
pub fn trial_events_dir(root: &Path, trial: &Trial) -> PathBuf {
    root.join(&trial.name)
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
    // The event folder's root first: a sweep it refuses leaves no sweep folder or table.
    if let Some(root) = &options.tensorboard {
        crate::experiment::tensorboard::make_events_dir(root)?;
    }
    make_sweep_folder(out)?;
    let (pending, skipped) = pending_trials(trials, out, options, observer)?;
    let limit = options.max_trials.unwrap_or(usize::MAX).min(pending.len());
    let tally = run_pending(&pending[..limit], out, options, observer)?;
    let table = table(trials, out)?;
    if let Some(e) = tally.first_error.into_inner().expect("error slot") {
        return Err(e);
    }
    let ran = tally.ran.into_inner();
    Ok(SweepReport {
        trials: trials.len(),
        skipped,
        ran,
        resumed: tally.resumed.into_inner(),
        complete: skipped + ran == trials.len(),
        interrupted: tally.interrupted.into_inner()
            || (observer.stop_requested() && skipped + ran < trials.len()),
        table,
    })
}

/// Creates the sweep folder `out`; fails if it is a file.
fn make_sweep_folder(out: &Path) -> Result<()> {
    if out.exists() && !out.is_dir() {
        return Err(Error::InvalidArgument(format!(
            "{}: the output folder is a file; choose a folder",
            out.display()
        )));
    }
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))
}

/// The trials still to run, in order, and how many were skipped as finished (each reported to
/// the observer as done). Checks every trial's folder first, unless the sweep overwrites them.
fn pending_trials<'a>(
    trials: &'a [Trial],
    out: &Path,
    options: &SweepOptions,
    observer: &dyn SweepObserver,
) -> Result<(Vec<&'a Trial>, usize)> {
    if options.overwrite {
        return Ok((trials.iter().collect(), 0));
    }
    for trial in trials {
        check_folder(&trial.dir(out), trial)?;
    }
    let mut pending = Vec::new();
    let mut skipped = 0;
    for trial in trials {
        match finished_status(&trial.dir(out))? {
            Some(status) => {
                skipped += 1;
                let run = TrialRun {
                    status,
                    ran: false,
                    resumed: false,
                };
                observer.trial_done(trial, &run);
            }
            None => pending.push(trial),
        }
    }
    Ok((pending, skipped))
}

/// What the pool's threads have done so far, shared between them.
#[derive(Default)]
struct Tally {
    /// No new trial starts: an error, or an interruption.
    stop: AtomicBool,
    interrupted: AtomicBool,
    ran: AtomicUsize,
    resumed: AtomicUsize,
    first_error: Mutex<Option<Error>>,
}

impl Tally {
    /// Counts a trial's outcome: an interruption or another error stops the sweep starting
    /// trials, and the first error is kept for the caller.
    fn record(&self, trial: &Trial, outcome: Result<TrialRun>, observer: &dyn SweepObserver) {
        match outcome {
            Ok(run) => {
                self.ran.fetch_add(1, Ordering::SeqCst);
                self.resumed
                    .fetch_add(usize::from(run.resumed), Ordering::SeqCst);
                observer.trial_done(trial, &run);
            }
            Err(Error::Interrupted { .. }) => {
                self.interrupted.store(true, Ordering::SeqCst);
                self.stop.store(true, Ordering::SeqCst);
            }
            Err(e) => {
                self.stop.store(true, Ordering::SeqCst);
                let mut slot = self.first_error.lock().expect("error slot");
                if slot.is_none() {
                    *slot = Some(e);
                }
            }
        }
    }
}

/// Run `pending` on a pool of `options.workers` threads, each taking the next trial in order
/// (so they start in the spec's order), until all have run or the sweep stops.
fn run_pending(
    pending: &[&Trial],
    out: &Path,
    options: &SweepOptions,
    observer: &dyn SweepObserver,
) -> Result<Tally> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.workers)
        .thread_name(|i| format!("rlnn-sweep-{i}"))
        .build()
        .map_err(|e| Error::InvalidArgument(format!("cannot start the sweep's threads: {e}")))?;
    let tally = Tally::default();
    let next = AtomicUsize::new(0);
    pool.broadcast(|_| {
        while let Some(&trial) = pending.get(next.fetch_add(1, Ordering::SeqCst)) {
            if tally.stop.load(Ordering::SeqCst) || observer.stop_requested() {
                continue;
            }
            observer.trial_started(trial);
            let outcome = run_watched_trial(trial, out, options, observer);
            tally.record(trial, outcome, observer);
        }
    });
    Ok(tally)
}

/// Run one trial into its folder, its epochs going to `observer` (and to its event files).
fn run_watched_trial(
    trial: &Trial,
    out: &Path,
    options: &SweepOptions,
    observer: &dyn SweepObserver,
) -> Result<TrialRun> {
    let mut tagged = TrialObserver {
        inner: observer,
        trial,
    };
    let events = options
        .tensorboard
        .as_ref()
        .map(|root| trial_events_dir(root, trial));
    TensorBoard::watch(events.as_deref(), &mut tagged, |o| {
        run_trial_in(trial, out, options.overwrite, o)
    })
}
