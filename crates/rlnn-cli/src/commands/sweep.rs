//! `rlnn sweep`: the spec checked and expanded by the core and run here (`--backend local`, the
//! core's rayon backend), or the whole command line handed to Python and Ray Tune
//! (`--backend ray`, [`hand_over`]).

use std::ffi::OsString;
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};

use rlnn_core::experiment::{
    EpochReport, OptionKind, SWEEP_OPTIONS, SweepObserver, SweepOptions, SweepSpec, Trial,
    TrialRun, TrialStatus, run_sweep,
};

use super::{CommandResult, Failure};
use crate::cli::{Backend, SweepArgs};

/// The environment variable naming the Python of `--backend ray` (default: the active
/// virtualenv's, else `python3`).
pub const PYTHON_VAR: &str = "RLNN_PYTHON";

pub fn sweep(args: SweepArgs) -> CommandResult {
    // Parse and expand first: a bad spec fails here, naming the key, before anything is written.
    let spec = SweepSpec::load(&args.spec).map_err(|e| e.to_string())?;
    let trials = spec.expand().map_err(|e| e.to_string())?;
    super::print_notices(&spec.notices, args.lanes.is_some());
    for option in SWEEP_OPTIONS {
        if option.kind == OptionKind::Count && args.options.count(option.flag) == Some(0) {
            return Err(format!("--{} must be at least 1", option.flag).into());
        }
    }
    if args.dry_run {
        use std::io::Write as _;
        let mut stdout = std::io::stdout().lock();
        for t in &trials {
            let mut line = t.name.clone();
            for (k, v) in &t.params {
                line.push_str(&format!("  {k}={v}"));
            }
            let c = &t.config;
            let written = writeln!(
                stdout,
                "{line}  algo={} map={} seed={}",
                c.algo.name(),
                c.map,
                c.seed
            );
            if written.is_err() {
                break; // a closed pipe (`| head`): nothing more to say
            }
        }
        return Ok(());
    }
    match args.backend {
        Backend::Local => local(&spec, trials.len(), &args),
        // `main` hands every `--backend ray` command line over before clap parses it.
        Backend::Ray => hand_over(&std::env::args_os().skip(2).collect::<Vec<_>>()),
    }
}

fn local(spec: &SweepSpec, count: usize, args: &SweepArgs) -> CommandResult {
    let options = SweepOptions {
        workers: args.options.count("workers").unwrap_or(0),
        max_trials: args.options.count("max-trials"),
        overwrite: false,
        tensorboard: args.options.given.get("tensorboard").map(PathBuf::from),
    };
    let progress = Lines {
        quiet: args.quiet,
        total: count,
        finished: AtomicUsize::new(0),
    };
    crate::progress::install_stop_handler();
    let report = run_sweep(spec, &args.out, &options, &progress).map_err(|e| e.to_string())?;
    let left = report.trials - report.skipped - report.ran;
    if report.interrupted {
        return Err(Failure::Interrupted(format!(
            "sweep interrupted with {left} of {} trials unfinished; rerun the same command to continue (finished trials are skipped)",
            report.trials
        )));
    }
    if !args.quiet {
        let rest = if left > 0 {
            format!("; {left} left (--max-trials): rerun to continue")
        } else {
            String::new()
        };
        eprintln!(
            "{} trials: {} run, {} already finished{rest}; wrote {}",
            report.trials,
            report.ran,
            report.skipped,
            report.table.display()
        );
    }
    Ok(())
}

/// One line per trial as it ends; Ctrl-C stops running trials at their next epoch.
struct Lines {
    quiet: bool,
    total: usize,
    finished: AtomicUsize,
}

impl SweepObserver for Lines {
    fn epoch_done(&self, _: &Trial, _: &EpochReport<'_>) -> ControlFlow<()> {
        if crate::progress::stop_requested() {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }

    fn trial_done(&self, trial: &Trial, run: &TrialRun) {
        let n = self.finished.fetch_add(1, Ordering::SeqCst) + 1;
        // Trials finished by an earlier run are counted, not listed (the last line says how
        // many there were).
        if self.quiet || !run.ran {
            return;
        }
        let what = match &run.status {
            TrialStatus::Done => "done".to_string(),
            TrialStatus::Diverged { epoch, .. } => format!("diverged at epoch {epoch}"),
            TrialStatus::Stopped { epoch, .. } => format!("stopped at epoch {epoch}"),
        };
        eprintln!("[{n}/{}] {} {what}", self.total, trial.name);
    }

    fn stop_requested(&self) -> bool {
        crate::progress::stop_requested()
    }
}

/// The Python that runs `--backend ray`: `RLNN_PYTHON`, else the active virtualenv's, else
/// `python3` on PATH.
fn python() -> OsString {
    if let Some(python) = std::env::var_os(PYTHON_VAR) {
        return python;
    }
    let venv = std::env::var_os("VIRTUAL_ENV").map(|v| PathBuf::from(v).join("bin").join("python"));
    match venv {
        Some(python) if python.is_file() => python.into_os_string(),
        _ => "python3".into(),
    }
}

/// Hand an `rlnn sweep` command line (`args`, the arguments after `sweep`) to
/// `python -m rlnn sweep`, which takes the same arguments and Ray's own options, after checking
/// that Python can import rlnn and ray.
pub fn hand_over(args: &[OsString]) -> CommandResult {
    let python = python();
    let shown = python.to_string_lossy().into_owned();
    let fix = format!(
        "install them (pip install 'rlnn[ray]') or set {PYTHON_VAR} to a Python that has them"
    );
    let probe = Command::new(&python)
        .args(["-c", "import rlnn, ray"])
        .output();
    match probe {
        Err(e) => {
            return Err(format!(
                "--backend ray runs Python, but `{shown}` cannot be started ({e}); {fix}"
            )
            .into());
        }
        Ok(out) if !out.status.success() => {
            let err = String::from_utf8_lossy(&out.stderr);
            let last = err.trim_end().lines().last().unwrap_or("").trim();
            return Err(format!(
                "--backend ray needs Python with rlnn and ray, and `{shown}` cannot import them ({last}); {fix}"
            )
            .into());
        }
        Ok(_) => {}
    }
    let mut command = Command::new(&python);
    command.args(["-m", "rlnn", "sweep"]).args(args);
    run_instead(command, &shown)
}

/// Become `command` (its exit code is this process's; Ctrl-C reaches only it).
#[cfg(unix)]
fn run_instead(mut command: Command, shown: &str) -> CommandResult {
    use std::os::unix::process::CommandExt as _;
    let e = command.exec();
    Err(format!("cannot run `{shown}`: {e}").into())
}

/// Run `command` and exit with its code.
#[cfg(not(unix))]
fn run_instead(mut command: Command, shown: &str) -> CommandResult {
    let status = command
        .status()
        .map_err(|e| format!("cannot run `{shown}`: {e}"))?;
    match status.code() {
        Some(0) => Ok(()),
        Some(code) => Err(Failure::Exit(u8::try_from(code).unwrap_or(1))),
        None => Err(Failure::Exit(130)),
    }
}
