//! A trial's state in its folder (running, done, diverged, stopped) and running one trial:
//! skipped when finished, continued from its checkpoint, or trained from scratch.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::{Trial, sweep_files};
use crate::experiment::{
    Algo, ExperimentConfig, Observer, RunOptions, ValidConfig, files, resume, train, write_atomic,
};
use crate::{Error, Result};

/// The epoch metrics a trial reports to a tuner after its epochs (Ray Tune's schedulers decide
/// on them; `epoch` is their time axis): columns of `metrics.csv`.
pub const TUNE_METRICS: &[&str] = &[
    "epoch",
    "collisions",
    "reward",
    "coverage",
    "forward_share",
    "mean_td_loss",
    "longest_free_steps",
];

/// What `trial.json` holds.
#[derive(Serialize, Deserialize)]
pub(super) struct TrialRecord {
    pub(super) index: usize,
    pub(super) name: String,
    pub(super) algo: Algo,
    pub(super) map: String,
    pub(super) seed: u64,
    pub(super) params: BTreeMap<String, Value>,
}

/// How a trial ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "lowercase")]
pub enum TrialStatus {
    /// Ran all its epochs.
    Done,
    /// Training diverged (non-finite weights); the folder keeps the last good checkpoint.
    Diverged {
        /// The 1-based epoch it diverged in.
        epoch: usize,
        /// The core's message.
        message: String,
    },
    /// Stopped before its last epoch by a scheduler (Ray Tune's ASHA, say): a decision, not a
    /// crash, so a restarted sweep does not run it again.
    Stopped {
        /// The last completed epoch.
        epoch: usize,
        /// Who stopped it and why.
        reason: String,
    },
}

impl TrialStatus {
    /// `done`, `diverged` or `stopped`: the table's `status` column.
    pub fn name(&self) -> &'static str {
        match self {
            TrialStatus::Done => "done",
            TrialStatus::Diverged { .. } => "diverged",
            TrialStatus::Stopped { .. } => "stopped",
        }
    }
}

/// What [`run_trial`] did.
#[derive(Clone, Debug, PartialEq)]
pub struct TrialRun {
    /// How the trial ended.
    pub status: TrialStatus,
    /// False when the trial was already finished and was skipped.
    pub ran: bool,
    /// True when it continued from a checkpoint left by an earlier, interrupted sweep.
    pub resumed: bool,
}

/// How a trial ended, if its folder says it did: `summary.json` (done) or `outcome.json`.
pub fn finished_status(dir: &Path) -> Result<Option<TrialStatus>> {
    let outcome = dir.join(sweep_files::OUTCOME);
    if outcome.exists() {
        let text = std::fs::read_to_string(&outcome).map_err(|e| Error::io(&outcome, e))?;
        let status = serde_json::from_str(&text)
            .map_err(|e| Error::bad_file(&outcome, format!("not a trial outcome: {e}")))?;
        return Ok(Some(status));
    }
    Ok(dir
        .join(files::SUMMARY)
        .exists()
        .then_some(TrialStatus::Done))
}

/// Record that the trial in `dir` ended without finishing; a restarted sweep skips it.
pub fn mark_trial(dir: &Path, status: &TrialStatus) -> Result<()> {
    let json = serde_json::to_string_pretty(status).expect("status serialises");
    write_atomic(&dir.join(sweep_files::OUTCOME), json.as_bytes())
}

/// Fail if `dir` holds a run of another config (the folder was reused by hand, or a comparison
/// is rerun with other settings into the same folder).
pub(super) fn check_folder(dir: &Path, trial: &Trial) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        return Err(Error::InvalidArgument(format!(
            "{}: the trial folder is a file; move it away",
            dir.display()
        )));
    }
    let config = dir.join(files::CONFIG);
    if config.exists() {
        let held = ExperimentConfig::load(&config)?;
        if *held != trial.config {
            return Err(Error::InvalidArgument(format!(
                "{} already holds a run of another config than trial {}; remove the folder, or overwrite it, to rerun it",
                dir.display(),
                trial.name
            )));
        }
    }
    Ok(())
}

/// Run one trial into its folder under `out`: skipped when finished, continued from its
/// checkpoint when an earlier sweep was interrupted in it, trained from scratch otherwise. A
/// trial that diverges is finished (status `diverged`); the observer asking to stop ends it with
/// [`Error::Interrupted`] after a checkpoint, as a run does.
pub fn run_trial(trial: &Trial, out: &Path, observer: &mut dyn Observer) -> Result<TrialRun> {
    run_trial_in(trial, out, false, observer)
}

/// [`run_trial`]; with `overwrite`, trained from scratch whatever its folder holds.
pub(super) fn run_trial_in(
    trial: &Trial,
    out: &Path,
    overwrite: bool,
    observer: &mut dyn Observer,
) -> Result<TrialRun> {
    let resumed = match open_trial(trial, out, overwrite)? {
        TrialStart::Finished(run) => return Ok(run),
        TrialStart::Resume => true,
        TrialStart::Fresh => false,
    };
    let dir = trial.dir(out);
    let result = if resumed {
        resume(&dir, observer)
    } else {
        train(
            &ValidConfig::new(trial.config.clone())?,
            &fresh(&dir),
            observer,
        )
    };
    conclude_trial(&dir, result.map(|_| ()), resumed)
}

/// How a trial's folder says it starts.
enum TrialStart {
    /// It is finished: skipped.
    Finished(TrialRun),
    /// From its checkpoint.
    Resume,
    /// From scratch.
    Fresh,
}

/// Prepares a trial's folder (its record written, end markers cleared with `overwrite`) and
/// says how it starts.
fn open_trial(trial: &Trial, out: &Path, overwrite: bool) -> Result<TrialStart> {
    let dir = trial.dir(out);
    if overwrite {
        // The end markers go first, so a rerun stopped half way is not taken for finished.
        for marker in [files::SUMMARY, sweep_files::OUTCOME] {
            let path = dir.join(marker);
            if path.exists() {
                std::fs::remove_file(&path).map_err(|e| Error::io(&path, e))?;
            }
        }
    } else if let Some(status) = finished_status(&dir)? {
        return Ok(TrialStart::Finished(TrialRun {
            status,
            ran: false,
            resumed: false,
        }));
    } else {
        check_folder(&dir, trial)?;
    }
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    let record = serde_json::to_string_pretty(&trial.record()).expect("record serialises");
    write_atomic(&dir.join(sweep_files::TRIAL), record.as_bytes())?;
    Ok(if !overwrite && dir.join(files::CHECKPOINT).exists() {
        TrialStart::Resume
    } else {
        TrialStart::Fresh
    })
}

/// Where a fresh trial trains: its folder, replacing what little an earlier start left there
/// (at most a config.toml or a first metrics.csv), or all of it when the caller overwrites.
fn fresh(dir: &Path) -> RunOptions {
    RunOptions {
        out: Some(dir.to_path_buf()),
        overwrite: true,
        tensorboard: None,
    }
}

/// The trial's run after its training ended with `result`: divergence is a finished trial
/// (marked in its folder), other errors are the caller's.
fn conclude_trial(dir: &Path, result: Result<()>, resumed: bool) -> Result<TrialRun> {
    let status = match result {
        Ok(()) => TrialStatus::Done,
        Err(Error::Diverged { epoch, message }) => {
            let status = TrialStatus::Diverged { epoch, message };
            mark_trial(dir, &status)?;
            status
        }
        Err(e) => return Err(e),
    };
    Ok(TrialRun {
        status,
        ran: true,
        resumed,
    })
}
