//! `sweep.csv`: one row per finished trial, its parameters and final metrics, read back from the
//! trials' folders.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::Value;

use super::{Trial, finished_status, sweep_files};
use crate::experiment::{EpochMetrics, WindowMeans, files, write_atomic};
use crate::{Error, Result};

/// The trial's own columns of `sweep.csv`, before one column per swept parameter.
pub const SWEEP_COLUMNS: &[&str] = &["trial", "name", "status", "algo", "map", "seed"];

/// The final-metric columns of `sweep.csv`, after the trial's own and its parameters'.
pub const TABLE_METRICS: &[&str] = &[
    "epochs",
    "last50_collisions",
    "last50_reward",
    "last50_coverage",
    "last50_forward_share",
    "final_collisions",
    "final_reward",
    "final_coverage",
];

fn csv_cell(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

fn value_cell(value: &Value) -> String {
    match value {
        Value::String(s) => csv_cell(s),
        Value::Null => String::new(),
        other => csv_cell(&other.to_string()),
    }
}

pub(in crate::experiment) fn read_metrics(path: &Path) -> Result<Vec<EpochMetrics>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    text.lines()
        .skip(1)
        .filter(|l| !l.is_empty())
        .map(|l| {
            EpochMetrics::from_csv_row(l)
                .ok_or_else(|| Error::bad_file(path, format!("not a metrics row: {l}")))
        })
        .collect()
}

/// `sweep.csv` for `trials` under `out`: [`SWEEP_COLUMNS`], one column per swept parameter
/// (by dotted key), then [`TABLE_METRICS`] (the means over the last up to 50
/// epochs, as in `summary.json`, and the last epoch's values). One row per finished trial, read
/// from its `metrics.csv`, so the table is a deterministic function of the spec: the same bytes
/// from either backend, and after any number of interruptions.
pub fn sweep_table(trials: &[Trial], out: &Path) -> Result<String> {
    let keys: Vec<&String> = trials
        .first()
        .map(|t| t.params.keys().collect())
        .unwrap_or_default();
    let mut text = SWEEP_COLUMNS.join(",");
    for k in &keys {
        let _ = write!(text, ",{}", csv_cell(k));
    }
    let _ = writeln!(text, ",{}", TABLE_METRICS.join(","));
    for trial in trials {
        let dir = trial.dir(out);
        let Some(status) = finished_status(&dir)? else {
            continue;
        };
        let metrics_path = dir.join(files::METRICS);
        let metrics = if metrics_path.exists() {
            read_metrics(&metrics_path)?
        } else {
            Vec::new()
        };
        let c = &trial.config;
        let _ = write!(
            text,
            "{},{},{},{},{},{}",
            trial.index,
            trial.name,
            status.name(),
            c.algo.name(),
            csv_cell(&c.map),
            c.seed
        );
        for k in &keys {
            let _ = write!(
                text,
                ",{}",
                value_cell(trial.params.get(*k).unwrap_or(&Value::Null))
            );
        }
        let last = WindowMeans::of(&metrics[metrics.len().saturating_sub(50)..]);
        let _ = write!(text, ",{}", metrics.len());
        if metrics.is_empty() {
            text.push_str(",,,,,,,\n");
            continue;
        }
        let fin = metrics.last().expect("not empty");
        let _ = writeln!(
            text,
            ",{},{},{},{},{},{},{}",
            last.collisions,
            last.reward,
            last.coverage,
            last.forward_share,
            fin.collisions,
            fin.reward,
            fin.coverage
        );
    }
    Ok(text)
}

/// Write [`sweep_table`] to `out/sweep.csv`, atomically; returns its path.
pub fn write_sweep_table(trials: &[Trial], out: &Path) -> Result<PathBuf> {
    let path = out.join(sweep_files::TABLE);
    write_atomic(&path, sweep_table(trials, out)?.as_bytes())?;
    Ok(path)
}
