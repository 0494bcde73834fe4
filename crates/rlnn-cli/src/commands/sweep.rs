//! `rlnn sweep`: the spec checked and expanded by the core, then run here (`--backend local`,
//! the core's rayon backend) or handed to Python and Ray Tune (`--backend ray`).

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

/// The environment variable naming the Python of `--backend ray` (default `python3`).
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
        Backend::Local => {
            let ray_only = SWEEP_OPTIONS
                .iter()
                .find(|o| o.ray_only && args.options.given.contains_key(o.flag));
            if let Some(option) = ray_only {
                return Err(format!(
                    "--{} is for --backend ray; the local backend runs here",
                    option.flag
                )
                .into());
            }
            local(&spec, trials.len(), &args)
        }
        Backend::Ray => ray(&args),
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

/// Hand the sweep to `python -m rlnn sweep` (which runs it on Ray Tune through the same core
/// code), after checking that Python can import rlnn and ray.
fn ray(args: &SweepArgs) -> CommandResult {
    let python = std::env::var(PYTHON_VAR).unwrap_or_else(|_| "python3".to_string());
    let probe = Command::new(&python)
        .args(["-c", "import rlnn, ray"])
        .output();
    let fix = format!(
        "install them (pip install 'rlnn[ray]') or set {PYTHON_VAR} to a Python that has them"
    );
    match probe {
        Err(e) => {
            return Err(format!(
                "--backend ray runs Python, but `{python}` cannot be started ({e}); {fix}"
            )
            .into());
        }
        Ok(out) if !out.status.success() => {
            let err = String::from_utf8_lossy(&out.stderr);
            let last = err
                .trim_end()
                .lines()
                .last()
                .unwrap_or("")
                .trim()
                .to_string();
            return Err(format!(
                "--backend ray needs Python with rlnn and ray, and `{python}` cannot import them ({last}); {fix}"
            )
            .into());
        }
        Ok(_) => {}
    }
    let mut command = Command::new(&python);
    command
        .args(["-m", "rlnn", "sweep"])
        .arg(&args.spec)
        .arg("--out")
        .arg(&args.out)
        .args(["--backend", "ray"]);
    // Every given option, in the table's order: Python's argparse is built from the same table.
    for option in SWEEP_OPTIONS {
        if let Some(value) = args.options.given.get(option.flag) {
            command.arg(format!("--{}", option.flag)).arg(value);
        }
    }
    if args.quiet {
        command.arg("--quiet");
    }
    let status = command
        .status()
        .map_err(|e| format!("cannot run `{python}`: {e}"))?;
    match status.code() {
        Some(0) => Ok(()),
        Some(code) => Err(Failure::Exit(u8::try_from(code).unwrap_or(1))),
        // Killed by a signal (Ctrl-C reaches the child too).
        None => Err(Failure::Exit(130)),
    }
}
