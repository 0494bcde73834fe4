//! The one observer of every long call from Python (`train`, `resume`, `compare`, `sweep_local`,
//! `run_trial`): Python progress callbacks, and stops by Ctrl-C or by a callback that raises or
//! answers `False`, each seen at an epoch boundary so the core writes its checkpoint first.
//!
//! Signals reach only the main thread: a run on the calling thread sees Ctrl-C in its epoch
//! callback; calls whose runs go to a pool's threads go through [`run_watched`], which waits on
//! the main thread and turns Ctrl-C into [`PyObserver::stop`].

use std::ops::ControlFlow;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict};
use rlnn_core::experiment::{
    EpochReport, Observer, SweepObserver, SweepReport, Trial, TrialRun, TrialStatus,
};

use crate::columns::row_dict;
use crate::errors::{CoreError, guarded};

/// Progress callbacks and stops of a run, or of many runs at once (it is shared by the pool's
/// threads, so its state is atomic).
pub struct PyObserver {
    /// Called after every epoch with the epoch's metrics, `epochs`, `wall_seconds` (and the
    /// trial's name as `trial`, with `algo` and `seed` when it is one of many).
    on_epoch: Option<Py<PyAny>>,
    /// The name of the one trial watched (`run_trial`), for the epoch dicts.
    trial: Option<String>,
    /// Called with a dict for every trial that ends or is skipped as finished.
    on_trial: Option<Py<PyAny>>,
    /// Every run stops at its next epoch boundary, and no new one starts.
    stop: AtomicBool,
    /// An epoch callback answering `False` stops the run (`run_trial`: a scheduler's decision).
    stop_on_false: bool,
    /// The epoch callback answered `False` (a decision, not an interruption).
    declined: AtomicBool,
    /// The first exception a callback raised (or Ctrl-C), raised once the core has returned.
    error: Mutex<Option<PyErr>>,
}

impl PyObserver {
    /// An observer calling `on_epoch` after every epoch and `on_trial` after every trial.
    pub fn new(on_epoch: Option<Py<PyAny>>, on_trial: Option<Py<PyAny>>) -> PyObserver {
        PyObserver {
            on_epoch,
            on_trial,
            trial: None,
            stop_on_false: false,
            stop: AtomicBool::new(false),
            declined: AtomicBool::new(false),
            error: Mutex::new(None),
        }
    }

    /// The same, and an epoch callback answering `False` stops the run.
    pub fn stopping_on_false(self) -> PyObserver {
        PyObserver {
            stop_on_false: true,
            ..self
        }
    }

    /// The same, watching the one trial `name` (its epoch dicts say `trial`).
    pub fn for_trial(self, name: &str) -> PyObserver {
        PyObserver {
            trial: Some(name.to_string()),
            ..self
        }
    }

    /// Stop every run at its next epoch boundary.
    pub fn stop(&self) {
        self.stop.store(true, Ordering::SeqCst);
    }

    /// Whether the epoch callback answered `False`.
    pub fn declined(&self) -> bool {
        self.declined.load(Ordering::SeqCst)
    }

    /// The first exception of a callback or of Ctrl-C, if any (taken: asked once).
    pub fn take_error(&self) -> Option<PyErr> {
        self.error.lock().expect("error slot").take()
    }

    fn fail(&self, error: PyErr) {
        self.stop();
        self.error.lock().expect("error slot").get_or_insert(error);
    }

    /// After an epoch: Ctrl-C is looked for, then the callback gets the epoch's dict, `tag`
    /// adding the run's own keys.
    fn epoch(
        &self,
        report: &EpochReport<'_>,
        tag: impl FnOnce(&Bound<'_, PyDict>) -> PyResult<()>,
    ) -> ControlFlow<()> {
        if self.stop.load(Ordering::SeqCst) {
            return ControlFlow::Break(());
        }
        Python::attach(|py| {
            let outcome = py.check_signals().and_then(|()| match &self.on_epoch {
                None => Ok(true),
                Some(cb) => {
                    let d = row_dict(py, report.metrics)?;
                    d.set_item("epochs", report.epochs)?;
                    d.set_item("wall_seconds", report.wall_seconds)?;
                    tag(&d)?;
                    let answer = cb.call1(py, (d,))?;
                    let answer = answer.bind(py);
                    // Only `False` itself stops; None (no answer) and anything else go on.
                    Ok(!self.stop_on_false
                        || !answer.is_instance_of::<PyBool>()
                        || answer.is_truthy()?)
                }
            });
            match outcome {
                Ok(true) => ControlFlow::Continue(()),
                Ok(false) => {
                    self.declined.store(true, Ordering::SeqCst);
                    self.stop();
                    ControlFlow::Break(())
                }
                Err(e) => {
                    self.fail(e);
                    ControlFlow::Break(())
                }
            }
        })
    }
}

/// A single run's epochs (`train`, `resume`, `run_trial`).
impl Observer for &PyObserver {
    fn epoch_done(&mut self, report: &EpochReport<'_>) -> ControlFlow<()> {
        self.epoch(report, |d| match &self.trial {
            Some(name) => d.set_item("trial", name),
            None => Ok(()),
        })
    }
}

/// Many runs' epochs and ends (`compare`, `sweep_local`), from the pool's threads.
impl SweepObserver for PyObserver {
    fn epoch_done(&self, trial: &Trial, report: &EpochReport<'_>) -> ControlFlow<()> {
        self.epoch(report, |d| {
            d.set_item("trial", &trial.name)?;
            d.set_item("algo", trial.config.algo.name())?;
            d.set_item("seed", trial.config.seed)
        })
    }

    fn trial_done(&self, trial: &Trial, run: &TrialRun) {
        let Some(cb) = &self.on_trial else {
            return;
        };
        Python::attach(|py| {
            let outcome = trial_event(py, run).and_then(|d| {
                d.set_item("name", &trial.name)?;
                d.set_item("index", trial.index)?;
                cb.call1(py, (d,)).map(drop)
            });
            if let Err(e) = outcome {
                self.fail(e);
            }
        });
    }

    fn stop_requested(&self) -> bool {
        self.stop.load(Ordering::SeqCst)
    }
}

/// How a trial ended, as the dict `run_trial` returns and trial callbacks get: `status`, `ran`,
/// `resumed`, and `epoch` and `message` for a trial that diverged or was stopped.
pub fn trial_event<'py>(py: Python<'py>, run: &TrialRun) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("status", run.status.name())?;
    d.set_item("ran", run.ran)?;
    d.set_item("resumed", run.resumed)?;
    match &run.status {
        TrialStatus::Done => {}
        TrialStatus::Diverged { epoch, message } => {
            d.set_item("epoch", epoch)?;
            d.set_item("message", message)?;
        }
        TrialStatus::Stopped { epoch, reason } => {
            d.set_item("epoch", epoch)?;
            d.set_item("message", reason)?;
        }
    }
    Ok(d)
}

/// Run `work` (runs on a pool's threads, watched by `observer`) on a thread of its own while
/// this, the main thread, waits with the GIL released and looks for Ctrl-C between naps, which
/// stops the runs at their next epoch. Returns what `work` returned, and the Ctrl-C if one came.
pub fn run_watched<T: Send>(
    py: Python<'_>,
    observer: &PyObserver,
    work: impl FnOnce() -> T + Send,
) -> PyResult<(T, Option<PyErr>)> {
    let mut interrupt: Option<PyErr> = None;
    let joined = std::thread::scope(|s| {
        let handle = s.spawn(work);
        while !handle.is_finished() {
            py.detach(|| std::thread::sleep(Duration::from_millis(20)));
            if interrupt.is_none()
                && let Err(e) = py.check_signals()
            {
                interrupt = Some(e);
                observer.stop();
            }
        }
        handle.join()
    });
    match joined {
        Ok(result) => Ok((result, interrupt)),
        Err(payload) => guarded(|| std::panic::resume_unwind(payload)),
    }
}

/// The outcome of many runs watched by [`run_watched`], as a dict (`trials`, `ran`, `skipped`,
/// `resumed`, `complete`, `table`): a callback's exception first, then the core's error, then a
/// Ctrl-C as `KeyboardInterrupt` with the message `interrupted` writes from the report.
pub fn watched_outcome<'py>(
    py: Python<'py>,
    observer: &PyObserver,
    (result, interrupt): (rlnn_core::Result<SweepReport>, Option<PyErr>),
    interrupted: impl FnOnce(&SweepReport) -> String,
) -> PyResult<Bound<'py, PyDict>> {
    if let Some(e) = observer.take_error() {
        return Err(e);
    }
    let report = result.map_err(CoreError)?;
    if let Some(e) = interrupt {
        if !e.is_instance_of::<PyKeyboardInterrupt>(py) {
            return Err(e);
        }
        return Err(PyKeyboardInterrupt::new_err(interrupted(&report)));
    }
    let d = PyDict::new(py);
    d.set_item("trials", report.trials)?;
    d.set_item("ran", report.ran)?;
    d.set_item("skipped", report.skipped)?;
    d.set_item("resumed", report.resumed)?;
    d.set_item("complete", report.complete)?;
    d.set_item("table", report.table.display().to_string())?;
    Ok(d)
}
