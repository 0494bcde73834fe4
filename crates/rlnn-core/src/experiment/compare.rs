//! Both learners on the same map and seeds, the data of paper Figure 8: a sweep over learners and
//! seeds on the sweep engine, each run in `<algo>-seed<k>/` and every epoch in `compare.csv`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::config::{Algo, ExperimentConfig};
use super::metrics::EpochMetrics;
use super::sweep::{
    SweepObserver, SweepOptions, SweepReport, Trial, finished_status, read_metrics, run_trials,
};
use crate::{Error, Result};

/// The table of a comparison, in its folder.
pub const COMPARE_TABLE: &str = "compare.csv";

/// The folder name of one run of a comparison.
pub fn run_name(algo: Algo, seed: u64) -> String {
    format!("{}-seed{}", algo.name(), seed)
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
            let config = ExperimentConfig {
                algo,
                seed,
                ..config.clone()
            };
            config.validate()?;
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
    let mut text = format!("algo,seed,{}\n", EpochMetrics::CSV_HEADER);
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
