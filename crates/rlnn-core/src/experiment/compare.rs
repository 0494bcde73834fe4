//! Both learners on the same map and seeds, in parallel: the data of paper Figure 8.

use std::fmt::Write as _;
use std::path::PathBuf;

use rayon::prelude::*;

use super::config::{Algo, ExperimentConfig, ValidConfig};
use super::metrics::EpochMetrics;
use super::run::{RunOptions, RunOutput, train};
use super::runner::{EpochReport, Observer};
use crate::Result;

/// Progress of one of several parallel runs.
pub trait ParallelObserver: Sync {
    /// Called after every epoch of run (`algo`, `seed`); returning `Break` stops that run.
    fn epoch_done(
        &self,
        algo: Algo,
        seed: u64,
        report: &EpochReport<'_>,
    ) -> std::ops::ControlFlow<()>;
}

impl<F: Fn(Algo, u64, &EpochReport<'_>) -> std::ops::ControlFlow<()> + Sync> ParallelObserver
    for F
{
    fn epoch_done(
        &self,
        algo: Algo,
        seed: u64,
        report: &EpochReport<'_>,
    ) -> std::ops::ControlFlow<()> {
        self(algo, seed, report)
    }
}

struct Tagged<'a> {
    inner: &'a dyn ParallelObserver,
    algo: Algo,
    seed: u64,
}

impl Observer for Tagged<'_> {
    fn epoch_done(&mut self, report: &EpochReport<'_>) -> std::ops::ControlFlow<()> {
        self.inner.epoch_done(self.algo, self.seed, report)
    }
}

/// The folder name of one run of a comparison.
pub fn run_name(algo: Algo, seed: u64) -> String {
    format!("{}-seed{}", algo.name(), seed)
}

/// Train every (algo, seed) pair of `algos` x `seeds` from `config`, one run per rayon thread.
/// With `out`, each run writes `out/<algo>-seed<k>/` and the combined `out/compare.csv`.
pub fn compare(
    config: &ExperimentConfig,
    algos: &[Algo],
    seeds: &[u64],
    out: Option<PathBuf>,
    overwrite: bool,
    observer: &dyn ParallelObserver,
) -> Result<Vec<RunOutput>> {
    let jobs: Vec<(Algo, u64)> = algos
        .iter()
        .flat_map(|a| seeds.iter().map(move |s| (*a, *s)))
        .collect();
    // Validate everything before any run starts.
    let configs: Vec<ValidConfig> = jobs
        .iter()
        .map(|&(algo, seed)| {
            ValidConfig::new(ExperimentConfig {
                algo,
                seed,
                ..config.clone()
            })
        })
        .collect::<Result<_>>()?;
    config.load_map()?;
    // And every run folder: a folder that already holds a run used to stop the comparison only
    // when its job came up, after the others had trained (and printed their progress).
    if let Some(dir) = &out {
        for c in &configs {
            super::run::prepare_dir(&dir.join(run_name(c.algo, c.seed)), overwrite)?;
        }
    }
    let outputs: Vec<Result<RunOutput>> = configs
        .par_iter()
        .map(|c| {
            let options = RunOptions {
                out: out.as_ref().map(|d| d.join(run_name(c.algo, c.seed))),
                overwrite,
            };
            let mut tagged = Tagged {
                inner: observer,
                algo: c.algo,
                seed: c.seed,
            };
            train(c, &options, &mut tagged)
        })
        .collect();
    let outputs: Vec<RunOutput> = outputs.into_iter().collect::<Result<_>>()?;
    if let Some(dir) = &out {
        super::checkpoint::write_atomic(
            &dir.join("compare.csv"),
            compare_csv(&outputs).as_bytes(),
        )?;
    }
    Ok(outputs)
}

/// `algo,seed,<metrics columns>`: every epoch of every run.
pub fn compare_csv(outputs: &[RunOutput]) -> String {
    let mut text = format!("algo,seed,{}\n", EpochMetrics::CSV_HEADER);
    for o in outputs {
        for m in &o.metrics {
            let _ = writeln!(
                text,
                "{},{},{}",
                o.config.algo.name(),
                o.config.seed,
                m.csv_row()
            );
        }
    }
    text
}
