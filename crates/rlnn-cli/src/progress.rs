//! Progress output: a bar on a terminal, plain lines otherwise, nothing with --quiet.

use std::io::IsTerminal;
use std::ops::ControlFlow;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use rlnn_core::experiment::{EpochReport, Observer, SweepObserver, Trial, TrialRun};

/// Set by Ctrl-C (or SIGTERM): runs stop at the next epoch boundary, after a checkpoint.
static STOP: AtomicBool = AtomicBool::new(false);

/// Route Ctrl-C and SIGTERM to [`STOP`] instead of killing the process mid-epoch. A second
/// Ctrl-C while stopping exits at once (the last checkpoint stands).
pub fn install_stop_handler() {
    let _ = ctrlc::set_handler(|| {
        if STOP.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("\nstopping after this epoch (Ctrl-C again to quit now)");
    });
}

/// Whether a stop was asked for.
pub fn stop_requested() -> bool {
    STOP.load(Ordering::SeqCst)
}

fn flow() -> ControlFlow<()> {
    if stop_requested() {
        ControlFlow::Break(())
    } else {
        ControlFlow::Continue(())
    }
}

fn style() -> ProgressStyle {
    ProgressStyle::with_template("{prefix:>16} [{bar:30}] {pos}/{len} epochs  {msg}  ETA {eta}")
        .expect("valid template")
        .progress_chars("=> ")
}

fn message(report: &EpochReport<'_>) -> String {
    let m = report.metrics;
    let rate = m.steps as f64 / report.wall_seconds.max(1e-9);
    format!(
        "collisions {:>4}  reward {:>7.2}  {:>9.0} steps/s",
        m.collisions, m.reward, rate
    )
}

/// Progress of one run.
pub struct RunProgress {
    bar: Option<ProgressBar>,
    plain: bool,
    label: String,
    last_line: Instant,
}

impl RunProgress {
    pub fn new(label: &str, epochs: usize, done: usize, quiet: bool) -> RunProgress {
        let tty = std::io::stderr().is_terminal();
        let bar = (!quiet && tty).then(|| {
            let bar =
                ProgressBar::with_draw_target(Some(epochs as u64), ProgressDrawTarget::stderr());
            bar.set_style(style());
            bar.set_prefix(label.to_string());
            bar.set_position(done as u64);
            bar
        });
        RunProgress {
            bar,
            plain: !quiet && !tty,
            label: label.to_string(),
            last_line: Instant::now(),
        }
    }

    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish();
        }
    }
}

impl Observer for RunProgress {
    fn epoch_done(&mut self, report: &EpochReport<'_>) -> ControlFlow<()> {
        if let Some(bar) = &self.bar {
            bar.set_position(report.metrics.epoch as u64);
            bar.set_message(message(report));
        } else if self.plain {
            // Plain lines for logs: every epoch for short runs, else about one a second.
            let last = report.metrics.epoch == report.epochs;
            if report.epochs <= 50 || last || self.last_line.elapsed().as_secs_f64() >= 1.0 {
                eprintln!(
                    "{} epoch {}/{}  {}",
                    self.label,
                    report.metrics.epoch,
                    report.epochs,
                    message(report)
                );
                self.last_line = Instant::now();
            }
        }
        flow()
    }
}

/// Progress of several runs at once (a comparison's): one bar each on a terminal.
pub struct ParallelProgress {
    bars: Vec<(String, ProgressBar)>,
    plain: bool,
    last_line: Mutex<Instant>,
    _multi: Option<MultiProgress>,
}

impl ParallelProgress {
    pub fn new(trials: &[Trial], epochs: usize, quiet: bool) -> ParallelProgress {
        let tty = std::io::stderr().is_terminal();
        if quiet || !tty {
            return ParallelProgress {
                bars: Vec::new(),
                plain: !quiet,
                last_line: Mutex::new(Instant::now()),
                _multi: None,
            };
        }
        let multi = MultiProgress::new();
        let bars = trials
            .iter()
            .map(|t| {
                let bar = multi.add(ProgressBar::new(epochs as u64));
                bar.set_style(style());
                bar.set_prefix(label(t));
                (t.name.clone(), bar)
            })
            .collect();
        ParallelProgress {
            bars,
            plain: false,
            last_line: Mutex::new(Instant::now()),
            _multi: Some(multi),
        }
    }

    pub fn finish(&self) {
        self.bars.iter().for_each(|(_, b)| b.finish());
    }
}

fn label(trial: &Trial) -> String {
    format!("{} seed {}", trial.config.algo.name(), trial.config.seed)
}

impl SweepObserver for ParallelProgress {
    fn epoch_done(&self, trial: &Trial, report: &EpochReport<'_>) -> ControlFlow<()> {
        if let Some((_, bar)) = self.bars.iter().find(|(k, _)| *k == trial.name) {
            bar.set_position(report.metrics.epoch as u64);
            bar.set_message(message(report));
        } else if self.plain {
            let mut last = self.last_line.lock().expect("progress lock");
            if report.epochs <= 50
                || report.metrics.epoch == report.epochs
                || last.elapsed().as_secs_f64() >= 2.0
            {
                eprintln!(
                    "{} epoch {}/{}  {}",
                    label(trial),
                    report.metrics.epoch,
                    report.epochs,
                    message(report)
                );
                *last = Instant::now();
            }
        }
        flow()
    }

    fn trial_done(&self, trial: &Trial, run: &TrialRun) {
        if run.ran {
            return;
        }
        // Finished by an earlier run: its bar is full, or a line says so.
        if let Some((_, bar)) = self.bars.iter().find(|(k, _)| *k == trial.name) {
            bar.set_position(bar.length().unwrap_or(0));
            bar.set_message("already finished");
        } else if self.plain {
            eprintln!("{} already finished ({})", label(trial), run.status.name());
        }
    }

    fn stop_requested(&self) -> bool {
        stop_requested()
    }
}
