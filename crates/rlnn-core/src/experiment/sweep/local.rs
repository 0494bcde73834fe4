//! The local backend: pending trials on a rayon pool, watched by a [`SweepObserver`].

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use super::table::write_sweep_table;
use super::trial::{TrialStart, check_folder, conclude_trial, fresh, open_trial, run_trial_in};
use super::{SweepSpec, Trial, TrialRun, finished_status};
use crate::experiment::{
    EpochReport, LaneRun, Observer, TensorBoard, ValidConfig, drive_lanes, fits_lanes, lane_key,
    reopen_run, start_run,
};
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
    /// The most runs of one lane group ([`crate::experiment::drive_lanes`]): trials that share
    /// their config but for the seed train in lockstep, lane k bit-identical to the trial run
    /// alone. 0 or 1 (the default): every trial alone, since lane groups train at best 1.1x
    /// faster end to end and about even on full runs (docs/BENCHMARKS.md, "Lanes"), and hold
    /// every lane's replay buffer at once.
    pub lanes: usize,
    /// Write each trial's epochs to a TensorBoard event file in `<this folder>/<trial name>/`,
    /// so TensorBoard shows the trials side by side. Events change no result.
    pub tensorboard: Option<PathBuf>,
}

/// The folder of a trial's event files under the sweep's TensorBoard folder `root`.
pub fn trial_events_dir(root: &Path, trial: &Trial) -> PathBuf {
    root.join(&trial.name)
}

/// A unit of the pool's work: one trial alone, or trials that may share lane groups (with
/// their configs, validated once here).
enum Work<'a> {
    Alone(&'a Trial),
    Lanes(Vec<(&'a Trial, ValidConfig)>),
}

/// The pending trials in lane groups for `threads` workers, by their index in `pending`: those
/// that can share a group (RLNN on SGD, one config but the seed, [`fits_lanes`]) in groups of at
/// most `cap`, split so that every worker gets one; then every other trial alone (a config the
/// core refuses fails alone, with its own message). Each group keeps its trials' validated
/// configs.
fn grouped(
    pending: &[&Trial],
    cap: usize,
    threads: usize,
) -> (Vec<Vec<(usize, ValidConfig)>>, Vec<usize>) {
    let mut alone = Vec::new();
    let mut keyed: Vec<(String, Vec<(usize, ValidConfig)>)> = Vec::new();
    for (i, &trial) in pending.iter().enumerate() {
        match ValidConfig::new(trial.config.clone()) {
            Ok(config) if cap > 1 && fits_lanes(&config) => {
                let key = lane_key(&config);
                match keyed.iter_mut().find(|(k, _)| *k == key) {
                    Some((_, trials)) => trials.push((i, config)),
                    None => keyed.push((key, vec![(i, config)])),
                }
            }
            _ => alone.push(i),
        }
    }
    let mut groups = Vec::new();
    for (_, trials) in keyed {
        let size = cap.min(trials.len().div_ceil(threads.max(1)));
        let mut trials = trials.into_iter().peekable();
        while trials.peek().is_some() {
            groups.push(trials.by_ref().take(size).collect());
        }
    }
    (groups, alone)
}

/// How a sweep backend splits `pending` trials for `threads` workers when a lane group may hold
/// up to `cap` of them: groups of indices into `pending`, the lane groups first (the longest
/// work), then every trial that trains alone as a group of one. The local backend's plan; the
/// Ray backend runs each group as one Tune trial.
pub fn lane_groups(pending: &[&Trial], cap: usize, threads: usize) -> Vec<Vec<usize>> {
    let (groups, alone) = grouped(pending, cap, threads);
    let groups = groups
        .into_iter()
        .map(|group| group.into_iter().map(|(i, _)| i).collect());
    groups.chain(alone.into_iter().map(|i| vec![i])).collect()
}

/// The pending trials as work for `threads` threads ([`lane_groups`]).
fn plan<'a>(pending: &[&'a Trial], options: &SweepOptions, threads: usize) -> Vec<Work<'a>> {
    let (groups, alone) = grouped(pending, options.lanes.max(1), threads);
    let mut work: Vec<Work<'a>> = groups
        .into_iter()
        .map(|group| match <[_; 1]>::try_from(group) {
            Ok([(one, _)]) => Work::Alone(pending[one]),
            Err(many) => Work::Lanes(many.into_iter().map(|(i, c)| (pending[i], c)).collect()),
        })
        .collect();
    work.extend(alone.into_iter().map(|i| Work::Alone(pending[i])));
    work
}

/// Train trials of one config but the seed in lane groups, into their folders: each trial
/// fresh or from its checkpoint, those at the same epoch in one group. Each trial's outcome,
/// by its index in `trials`.
fn run_group(
    trials: &[(&Trial, ValidConfig)],
    out: &Path,
    options: &SweepOptions,
    observer: &dyn SweepObserver,
) -> Result<Vec<(usize, Result<TrialRun>)>> {
    let overwrite = options.overwrite;
    let mut outcomes = Vec::new();
    // (index, resumed, trainer), the trainer opened once: a checkpoint says its epoch.
    let mut opened = Vec::new();
    for (k, (trial, config)) in trials.iter().enumerate() {
        let dir = trial.dir(out);
        match open_trial(trial, out, overwrite)? {
            TrialStart::Finished(run) => outcomes.push((k, Ok(run))),
            TrialStart::Resume => opened.push((k, true, reopen_run(&dir)?)),
            TrialStart::Fresh => opened.push((k, false, start_run(config, &fresh(&dir))?)),
        }
    }
    while !opened.is_empty() {
        let epoch = opened[0].2.epoch();
        let (group, rest): (Vec<_>, Vec<_>) =
            opened.into_iter().partition(|(_, _, t)| t.epoch() == epoch);
        opened = rest;
        let mut observers: Vec<TrialObserver<'_>> = group
            .iter()
            .map(|&(k, ..)| TrialObserver {
                inner: observer,
                trial: trials[k].0,
            })
            .collect();
        let mut boards = Vec::with_capacity(group.len());
        for (&(k, ..), tagged) in group.iter().zip(&mut observers) {
            let events = options
                .tensorboard
                .as_ref()
                .map(|root| trial_events_dir(root, trials[k].0));
            boards.push(TensorBoard::optional(events.as_deref(), tagged)?);
        }
        let mut runs = Vec::with_capacity(group.len());
        let mut started = Vec::with_capacity(group.len());
        for ((k, resumed, trainer), board) in group.into_iter().zip(&mut boards) {
            observer.trial_started(trials[k].0);
            started.push((k, resumed));
            runs.push(LaneRun {
                trainer,
                dir: Some(trials[k].0.dir(out)),
                observer: board,
            });
        }
        let results = drive_lanes(runs)?;
        for (((k, resumed), result), board) in started.into_iter().zip(results).zip(boards) {
            // A failed event write stopped the group; it is that trial's error.
            let result = board.finish().and(result.map(|_| ()));
            let run = conclude_trial(&trials[k].0.dir(out), result, resumed);
            outcomes.push((k, run));
        }
    }
    Ok(outcomes)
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
    /// Of those, trained in lane groups ([`SweepOptions::lanes`]).
    pub in_lanes: usize,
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
    let in_lanes = AtomicUsize::new(0);
    let work = plan(pending, options, pool.current_num_threads());
    let record = |trial: &Trial, outcome: Result<TrialRun>| match outcome {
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
    };
    // Every thread takes the next piece of work in the plan's order, so the longest (the lane
    // groups) start first. A parallel iterator splits the list in halves instead, and a group
    // late in one half waited for the other thread to finish the short trials of its own half:
    // a 32-seed comparison in groups of 16 took 15.5 s where its work fits in 13.
    let next = AtomicUsize::new(0);
    pool.broadcast(|_| {
        while let Some(work) = work.get(next.fetch_add(1, Ordering::SeqCst)) {
            if stop.load(Ordering::SeqCst) || observer.stop_requested() {
                continue;
            }
            match work {
                Work::Alone(trial) => {
                    observer.trial_started(trial);
                    let mut tagged = TrialObserver {
                        inner: observer,
                        trial,
                    };
                    let events = options
                        .tensorboard
                        .as_ref()
                        .map(|root| trial_events_dir(root, trial));
                    let outcome = TensorBoard::watch(events.as_deref(), &mut tagged, |o| {
                        run_trial_in(trial, out, options.overwrite, o)
                    });
                    record(trial, outcome);
                }
                Work::Lanes(group) => match run_group(group, out, options, observer) {
                    Ok(outcomes) => {
                        for (k, outcome) in outcomes {
                            if outcome.as_ref().is_ok_and(|run| run.ran) {
                                in_lanes.fetch_add(1, Ordering::SeqCst);
                            }
                            record(group[k].0, outcome);
                        }
                    }
                    Err(e) => record(group[0].0, Err(e)),
                },
            }
        }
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
        in_lanes: in_lanes.into_inner(),
        complete: skipped + ran == trials.len(),
        interrupted: interrupted.into_inner()
            || (observer.stop_requested() && skipped + ran < trials.len()),
        table,
    })
}
