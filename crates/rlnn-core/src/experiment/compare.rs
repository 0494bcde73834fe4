//! Both learners on the same map and seeds, the data of paper Figure 8: a sweep over learners and
//! seeds on the sweep engine, each run in `<algo>-seed<k>/` and every epoch in `compare.csv`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::config::{Algo, ExperimentConfig};
use super::metrics::EpochMetrics;
use super::sweep::{
    MAX_SEEDS, SweepObserver, SweepOptions, SweepReport, Trial, finished_status, read_metrics,
    run_trials,
};
use crate::{Error, Result};

/// The table of a comparison, in its folder.
pub const COMPARE_TABLE: &str = "compare.csv";

/// The folder name of one run of a comparison.
pub fn run_name(algo: Algo, seed: u64) -> String {
    format!("{}-seed{}", algo.name(), seed)
}

/// Seeds `0..count` of a comparison, refused past [`MAX_SEEDS`] before the list is built; `key`
/// names the count for the message (`--seeds`, `seeds`).
pub fn compare_seeds(key: &str, count: u64) -> Result<Vec<u64>> {
    if count == 0 {
        return Err(Error::InvalidArgument(format!("{key} must be at least 1")));
    }
    if count > MAX_SEEDS {
        return Err(Error::InvalidArgument(format!(
            "{key} is {count}, more than {MAX_SEEDS}, the most seeds a comparison runs"
        )));
    }
    Ok((0..count).collect())
}

/// The runs of a comparison as trials: every (algo, seed) of `algos` x `seeds` (seeds fastest)
/// from `config`, named by [`run_name`]. Every config and the map are checked here, before any
/// run starts.
pub fn compare_trials(
    config: &ExperimentConfig,
    algos: &[Algo],
    seeds: &[u64],
) -> Result<Vec<Trial>> {
    for (what, len) in [("algos", algos.len()), ("seeds", seeds.len())] {
        if len == 0 {
            return Err(Error::InvalidArgument(format!(
                "a comparison needs at least one of {what}"
            )));
        }
    }
    if seeds.len() as u64 > MAX_SEEDS {
        return Err(Error::InvalidArgument(format!(
            "seeds lists {} seeds, more than {MAX_SEEDS}, the most a comparison runs",
            seeds.len()
        )));
    }
    if let Some(s) = seeds
        .iter()
        .enumerate()
        .find(|(i, s)| seeds[..*i].contains(s))
    {
        return Err(Error::InvalidArgument(format!("seeds list {} twice", s.1)));
    }
    if let Some(a) = algos
        .iter()
        .enumerate()
        .find(|(i, a)| algos[..*i].contains(a))
    {
        return Err(Error::InvalidArgument(format!(
            "algos list {} twice",
            a.1.name()
        )));
    }
    config.load_map()?;
    let mut trials = Vec::with_capacity(algos.len() * seeds.len());
    for &algo in algos {
        for &seed in seeds {
            let mut config = ExperimentConfig {
                algo,
                seed,
                ..config.clone()
            };
            config.validate()?;
            config.resolve_inputs();
            trials.push(Trial {
                index: trials.len(),
                name: run_name(algo, seed),
                params: Default::default(),
                config,
            });
        }
    }
    Ok(trials)
}

/// Train every run of [`compare_trials`] into `out` on the sweep engine's rayon pool (finished
/// runs are skipped and interrupted ones resume, unless `options.overwrite`), then write
/// `out/compare.csv` from the finished runs' folders.
pub fn compare(
    config: &ExperimentConfig,
    algos: &[Algo],
    seeds: &[u64],
    out: &Path,
    options: &SweepOptions,
    observer: &dyn SweepObserver,
) -> Result<SweepReport> {
    let trials = compare_trials(config, algos, seeds)?;
    run_trials(&trials, out, options, observer, write_compare_table)
}

/// `algo,seed,<metrics columns>`: every epoch of every finished run of `trials` under `out`, in
/// the trials' order.
pub fn compare_table(trials: &[Trial], out: &Path) -> Result<String> {
    let mut text = format!("algo,seed,{}\n", EpochMetrics::csv_header());
    for trial in trials {
        let dir = trial.dir(out);
        if finished_status(&dir)?.is_none() {
            continue;
        }
        for m in read_metrics(&dir.join(super::files::METRICS))? {
            let _ = writeln!(
                text,
                "{},{},{}",
                trial.config.algo.name(),
                trial.config.seed,
                m.csv_row()
            );
        }
    }
    Ok(text)
}

/// Write [`compare_table`] to `out/compare.csv`, atomically; returns its path.
pub fn write_compare_table(trials: &[Trial], out: &Path) -> Result<PathBuf> {
    let path = out.join(COMPARE_TABLE);
    super::checkpoint::write_atomic(&path, compare_table(trials, out)?.as_bytes())?;
    Ok(path)
}

/// Epochs at the end of a run that the summary judges it by.
const LAST: usize = 50;

/// The summary of a comparison, per learner over its finished runs: the mean and the IQM of the
/// last 50 epochs' collisions and reward with 95% bootstrap intervals ([`crate::stats`]), the
/// runs without a collision in those epochs, and the probability that an RLNN run beats a
/// tabular one. Markdown, as `rlnn compare` prints it and writes to `summary.md`.
pub fn compare_summary(trials: &[Trial], out: &Path) -> Result<String> {
    use crate::stats::{self, Interval};
    let mut by_algo: Vec<(Algo, Vec<f64>, Vec<f64>)> = Vec::new();
    for trial in trials {
        let dir = trial.dir(out);
        if finished_status(&dir)?.is_none() {
            continue;
        }
        let metrics = read_metrics(&dir.join(super::files::METRICS))?;
        let tail = &metrics[metrics.len().saturating_sub(LAST)..];
        let mean =
            |f: fn(&EpochMetrics) -> f64| tail.iter().map(f).sum::<f64>() / tail.len() as f64;
        let collisions = mean(|m| m.collisions as f64);
        let reward = mean(|m| m.reward as f64);
        match by_algo.iter_mut().find(|(a, ..)| *a == trial.config.algo) {
            Some((_, c, r)) => {
                c.push(collisions);
                r.push(reward);
            }
            None => by_algo.push((trial.config.algo, vec![collisions], vec![reward])),
        }
    }
    let show = |i: Option<Interval>, values: &[f64]| match i {
        Some(i) => i.to_string(),
        None => format!("{:.3}", stats::mean(values)),
    };
    let mut text = format!(
        "| learner | runs | clean (no collision in the last {LAST} epochs) | collisions, last {LAST}: mean [95% CI] \
         | IQM [95% CI] | reward, last {LAST}: mean [95% CI] | IQM [95% CI] |\n|---|---|---|---|---|---|---|\n"
    );
    for (algo, collisions, reward) in &by_algo {
        let clean = collisions.iter().filter(|&&c| c == 0.0).count();
        let _ = writeln!(
            text,
            "| {} | {} | {clean}/{} | {} | {} | {} | {} |",
            algo.name(),
            collisions.len(),
            collisions.len(),
            show(stats::bootstrap(collisions, stats::mean, 0), collisions),
            show(stats::bootstrap(collisions, stats::iqm, 0), collisions),
            show(stats::bootstrap(reward, stats::mean, 0), reward),
            show(stats::bootstrap(reward, stats::iqm, 0), reward),
        );
    }
    let find = |algo| by_algo.iter().find(|(a, ..)| *a == algo);
    if let (Some((_, rc, rr)), Some((_, tc, tr))) = (find(Algo::Rlnn), find(Algo::Tabular)) {
        // Fewer collisions is better: compare the negated values.
        let neg = |v: &[f64]| v.iter().map(|x| -x).collect::<Vec<_>>();
        if let (Some(fewer), Some(more)) = (
            stats::probability_of_improvement(&neg(rc), &neg(tc), 0),
            stats::probability_of_improvement(rr, tr, 0),
        ) {
            let _ = writeln!(
                text,
                "\nProbability that an RLNN run beats a tabular run over the last {LAST} epochs (ties count half; 0.5: \
                 neither is better): fewer collisions {fewer}, more reward {more}."
            );
        }
    }
    Ok(text)
}
