//! Progress output: a bar on a terminal, plain lines otherwise, nothing with --quiet.

use std::io::IsTerminal;
use std::ops::ControlFlow;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use indicatif::{HumanDuration, MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use rlnn_core::experiment::{EpochReport, Observer, SweepObserver, Trial, TrialRun};

/// Set by Ctrl-C (or SIGTERM): runs stop at the next epoch boundary, after a checkpoint.
static STOP: AtomicBool = AtomicBool::new(false);

/// Route Ctrl-C and SIGTERM to [`STOP`] instead of killing the process mid-epoch. A second
/// Ctrl-C while stopping exits at once (the last checkpoint stands).
pub fn install_stop_handler() {
    install_stop_handler_saying("stopping after this epoch");
}

/// [`install_stop_handler`], with `note` saying what stops at the first Ctrl-C.
pub fn install_stop_handler_saying(note: &'static str) {
    let _ = ctrlc::set_handler(move || {
        if STOP.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("\n{note} (Ctrl-C again to quit now)");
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

/// A bar's line is drawn whole by [`fit`], so the template is the message alone.
fn style() -> ProgressStyle {
    ProgressStyle::with_template("{msg}").expect("valid template")
}

/// The plain line's metrics, as printed where stderr is no terminal.
fn message(report: &EpochReport<'_>) -> String {
    let m = report.metrics;
    format!(
        "collisions {:>4}  reward {:>7.2}  {:>9.0} steps/s",
        m.collisions,
        m.reward,
        rate(report)
    )
}

fn rate(report: &EpochReport<'_>) -> f64 {
    report.metrics.steps as f64 / report.wall_seconds.max(1e-9)
}

/// The width of the terminal on stderr, read at every line so that a resized window is followed.
fn terminal_width() -> usize {
    usize::from(console::Term::stderr().size().1)
}

/// One field of a terminal's progress line, in the order the line shows them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Field {
    Label,
    Bar,
    Epochs,
    Collisions,
    Reward,
    Rate,
    Eta,
    Note,
}

/// What a field shows: text, or a bar of the fraction done that takes the width left over.
enum Part {
    Text(String),
    Bar(f64),
}

const BAR_MIN: usize = 10;
const BAR_MAX: usize = 30;
const GAP: &str = "  ";

impl Part {
    fn width(&self) -> usize {
        match self {
            Part::Text(text) => text.chars().count(),
            Part::Bar(_) => BAR_MIN + 2,
        }
    }
}

/// The line of `parts` (most wanted first) that fits `width` columns: parts are taken in order
/// while they fit, so a narrower terminal drops the least wanted first rather than wrapping,
/// and a bar widens into the room left. Narrower than the first part alone, the line is cut.
fn fit(width: usize, parts: Vec<(Field, Part)>) -> String {
    let mut kept: Vec<(Field, Part)> = Vec::new();
    let mut used = 0;
    for (field, part) in parts {
        let need = part.width() + if kept.is_empty() { 0 } else { GAP.len() };
        if !kept.is_empty() && used + need > width {
            break;
        }
        used += need;
        kept.push((field, part));
    }
    let room = width.saturating_sub(used);
    kept.sort_by_key(|(field, _)| *field);
    let texts: Vec<String> = kept
        .into_iter()
        .map(|(_, part)| match part {
            Part::Text(text) => text,
            Part::Bar(fraction) => bar(fraction, (BAR_MIN + room).min(BAR_MAX)),
        })
        .collect();
    texts.join(GAP).chars().take(width).collect()
}

/// `[=====>    ]`, `inner` columns between the brackets.
fn bar(fraction: f64, inner: usize) -> String {
    let done = ((fraction.clamp(0.0, 1.0) * inner as f64) as usize).min(inner);
    let mut text = String::with_capacity(inner + 2);
    text.push('[');
    text.push_str(&"=".repeat(done));
    if done < inner {
        text.push('>');
        text.push_str(&" ".repeat(inner - done - 1));
    }
    text.push(']');
    text
}

/// `label`, padded to the bars' common width, and the epoch count: the parts every line keeps.
fn head(label: &str, label_width: usize, epoch: usize, epochs: usize) -> [(Field, Part); 2] {
    let digits = epochs.to_string().len();
    [
        (
            Field::Epochs,
            Part::Text(format!("{epoch:>digits$}/{epochs} epochs")),
        ),
        (Field::Label, Part::Text(format!("{label:>label_width$}"))),
    ]
}

/// The parts of an epoch's line, most wanted first: the count and whose run it is, what the
/// run has learnt, when it ends, then the bar (the count already says how far) and the speed.
fn epoch_parts(
    label: &str,
    label_width: usize,
    report: &EpochReport<'_>,
    eta: Duration,
) -> Vec<(Field, Part)> {
    let m = report.metrics;
    let mut parts = Vec::from(head(label, label_width, m.epoch, report.epochs));
    parts.extend([
        (
            Field::Collisions,
            Part::Text(format!("collisions {:>4}", m.collisions)),
        ),
        (
            Field::Reward,
            Part::Text(format!("reward {:>7.2}", m.reward)),
        ),
        (
            Field::Eta,
            Part::Text(format!("ETA {:>3}", format!("{:#}", HumanDuration(eta)))),
        ),
        (
            Field::Bar,
            Part::Bar(m.epoch as f64 / report.epochs.max(1) as f64),
        ),
        (
            Field::Rate,
            Part::Text(format!("{:>9.0} steps/s", rate(report))),
        ),
    ]);
    parts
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
            let parts = epoch_parts(&self.label, self.label.len(), report, bar.eta());
            bar.set_message(fit(terminal_width(), parts));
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
    /// The widest label, to which every bar's label is padded so that the bars line up.
    label_width: usize,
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
                label_width: 0,
                plain: !quiet,
                last_line: Mutex::new(Instant::now()),
                _multi: None,
            };
        }
        let multi = MultiProgress::new();
        let label_width = trials.iter().map(|t| label(t).len()).max().unwrap_or(0);
        let width = terminal_width();
        let bars = trials
            .iter()
            .map(|t| {
                let bar = multi.add(ProgressBar::new(epochs as u64));
                bar.set_style(style());
                bar.set_message(fit(
                    width,
                    Vec::from(head(&label(t), label_width, 0, epochs)),
                ));
                (t.name.clone(), bar)
            })
            .collect();
        ParallelProgress {
            bars,
            label_width,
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
            let parts = epoch_parts(&label(trial), self.label_width, report, bar.eta());
            bar.set_message(fit(terminal_width(), parts));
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
            let epochs = bar.length().unwrap_or(0);
            bar.set_position(epochs);
            let epochs = epochs as usize;
            let mut parts = Vec::from(head(&label(trial), self.label_width, epochs, epochs));
            parts.push((Field::Note, Part::Text("already finished".into())));
            parts.push((Field::Bar, Part::Bar(1.0)));
            bar.set_message(fit(terminal_width(), parts));
        } else if self.plain {
            eprintln!("{} already finished ({})", label(trial), run.status.name());
        }
    }

    fn stop_requested(&self) -> bool {
        stop_requested()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rlnn_core::experiment::EpochMetrics;

    /// A comparison's widest label, halfway through, with a wide reward and speed.
    fn line(width: usize) -> String {
        let metrics = EpochMetrics {
            epoch: 250,
            collisions: 12,
            reward: -123.45,
            steps: 1000,
            ..EpochMetrics::default()
        };
        let report = EpochReport {
            metrics: &metrics,
            epochs: 500,
            wall_seconds: 0.001,
        };
        let eta = Duration::from_secs(125);
        fit(width, epoch_parts("tabular seed 119", 16, &report, eta))
    }

    #[test]
    fn at_120_columns_the_line_shows_every_field_and_the_bar_takes_the_room_left() {
        let line = line(120);
        assert_eq!(
            line,
            "tabular seed 119  [===========>           ]  250/500 epochs  collisions   12  \
             reward -123.45    1000000 steps/s  ETA  2m"
        );
        assert_eq!(line.chars().count(), 120);
    }

    #[test]
    fn at_80_columns_the_bar_and_the_speed_are_dropped() {
        assert_eq!(
            line(80),
            "tabular seed 119  250/500 epochs  collisions   12  reward -123.45  ETA  2m"
        );
    }

    #[test]
    fn at_40_columns_only_the_label_and_the_epoch_count_are_left() {
        assert_eq!(line(40), "tabular seed 119  250/500 epochs");
    }

    #[test]
    fn no_line_is_wider_than_its_terminal() {
        for width in 0..=200 {
            let line = line(width);
            assert!(line.chars().count() <= width, "{width}: {line:?}");
        }
        assert_eq!(line(10), "250/500 ep");
    }

    #[test]
    fn a_bar_is_full_at_the_end_and_empty_at_the_start() {
        assert_eq!(bar(1.0, 10), "[==========]");
        assert_eq!(bar(0.0, 10), "[>         ]");
        assert_eq!(bar(0.5, 4), "[==> ]");
    }
}
