//! Sweeps: many runs over hyperparameters, maps, algorithms and seeds, from one spec.
//!
//! A spec (TOML, or the same data from Python) names a base config, the swept parameters (each
//! a list, one axis of a grid, or a distribution drawn `samples` times), and the seeds, maps and
//! algorithms. [`SweepSpec`] parses and checks it against the config's real keys and types, so a
//! bad spec fails before any trial starts, naming the key. [`SweepSpec::expand`] turns it into
//! [`Trial`]s deterministically: the same spec always gives the same trials, names and configs.
//!
//! Each trial is a normal run folder (`run.rs`) named `trial-<index>-<hash of its config>` under
//! the sweep folder, plus `trial.json` (its parameters). A trial is finished when its folder holds
//! `summary.json`, or `outcome.json` for a trial that diverged or was stopped by a scheduler; a
//! restarted sweep skips finished trials and resumes half-done ones from their checkpoints.
//! [`run_trial`] runs one trial (what a Ray task calls); [`run_sweep`] runs the pending ones on a
//! rayon pool (the local backend); [`write_sweep_table`] writes the combined `sweep.csv`.

use std::collections::{BTreeMap, HashMap};
use std::fmt::Write as _;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::checkpoint::write_atomic;
use super::config::{Algo, ExperimentConfig, ValidConfig};
use super::metrics::EpochMetrics;
use super::run::{RunOptions, WindowMeans, files, resume, train};
use super::runner::{EpochReport, Observer};
use super::seeding::stream_seed;
use crate::hash::fnv1a;
use crate::world::Map;
use crate::{Error, Result};

/// File names of a sweep folder and of its trial folders (beside a run folder's [`files`]).
pub mod sweep_files {
    /// The combined table: one row per finished trial, its parameters and final metrics.
    pub const TABLE: &str = "sweep.csv";
    /// In a trial folder: the trial's index, name, parameters, seed, map and algorithm.
    pub const TRIAL: &str = "trial.json";
    /// In a trial folder: why a trial ended without finishing (diverged, stopped early).
    pub const OUTCOME: &str = "outcome.json";
}

/// The top-level keys of a spec.
pub const SPEC_KEYS: &[&str] = &[
    "config",
    "base",
    "params",
    "samples",
    "sample_seed",
    "seeds",
    "maps",
    "algos",
];

/// More trials than this is almost surely a typo in a spec (a grid with one axis too many).
pub const MAX_TRIALS: usize = 100_000;

/// How a swept parameter takes its values.
#[derive(Clone, Debug, PartialEq)]
pub enum Axis {
    /// One axis of the grid: every value, in order.
    Grid(Vec<Value>),
    /// Drawn uniformly from `[low, high)`; rounded to the nearest integer for integer keys.
    Uniform {
        /// Lower bound.
        low: f64,
        /// Upper bound.
        high: f64,
        /// The key takes integers.
        integer: bool,
    },
    /// Drawn so that its logarithm is uniform in `[ln low, ln high)`; rounded for integer keys.
    LogUniform {
        /// Lower bound, > 0.
        low: f64,
        /// Upper bound.
        high: f64,
        /// The key takes integers.
        integer: bool,
    },
    /// One of the values, each equally likely.
    Choice(Vec<Value>),
}

impl Axis {
    fn is_distribution(&self) -> bool {
        !matches!(self, Axis::Grid(_))
    }

    /// The name of the distribution in specs (`"list"` for a grid axis).
    pub fn kind(&self) -> &'static str {
        match self {
            Axis::Grid(_) => "list",
            Axis::Uniform { .. } => "uniform",
            Axis::LogUniform { .. } => "log_uniform",
            Axis::Choice(_) => "choice",
        }
    }

    fn draw(&self, rng: &mut Pcg64) -> Value {
        let number = |x: f64, integer: bool| {
            if integer {
                Value::from(x.round() as i64)
            } else {
                Value::from(x)
            }
        };
        match self {
            Axis::Grid(values) => values[0].clone(),
            Axis::Uniform { low, high, integer } => {
                number(low + (high - low) * rng.random::<f64>(), *integer)
            }
            Axis::LogUniform { low, high, integer } => {
                let (a, b) = (low.ln(), high.ln());
                number((a + (b - a) * rng.random::<f64>()).exp(), *integer)
            }
            Axis::Choice(values) => values[rng.random_range(0..values.len())].clone(),
        }
    }
}

/// A parsed and checked sweep spec.
#[derive(Clone, Debug)]
pub struct SweepSpec {
    /// Where the spec came from (a file, or `sweep spec` for data from Python), for messages.
    pub source_name: String,
    /// The config every trial starts from: `config` (a file) with `base` over it.
    pub base: ExperimentConfig,
    /// The swept parameters by dotted config key, in key order.
    pub params: BTreeMap<String, Axis>,
    /// Draws from the distributions; each draw is crossed with the whole grid.
    pub samples: usize,
    /// Seed of the draws.
    pub sample_seed: u64,
    /// Run seeds of every parameter combination.
    pub seeds: Vec<u64>,
    /// Maps of every parameter combination.
    pub maps: Vec<String>,
    /// Learners of every parameter combination.
    pub algos: Vec<Algo>,
    base_json: Value,
    defaults: BTreeMap<String, Value>,
}

/// One run of a sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct Trial {
    /// Position in the expansion, from 0.
    pub index: usize,
    /// Folder name: `trial-<index>-<8 hex digits of a hash of the config>`.
    pub name: String,
    /// The swept parameters' values, as the trial's config holds them.
    pub params: BTreeMap<String, Value>,
    /// The full, validated config of the run.
    pub config: ExperimentConfig,
}

/// What `trial.json` holds.
#[derive(Serialize, Deserialize)]
struct TrialRecord {
    index: usize,
    name: String,
    algo: Algo,
    map: String,
    seed: u64,
    params: BTreeMap<String, Value>,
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

fn spec_error(source_name: &str, key: impl Into<String>, message: impl Into<String>) -> Error {
    Error::InvalidSweep {
        source_name: source_name.to_string(),
        key: key.into(),
        message: message.into(),
    }
}

/// The config as JSON, through JSON text so every `f32` reads back as its shortest form (0.95,
/// not 0.949999988079071).
fn config_json(config: &ExperimentConfig) -> Value {
    let text = serde_json::to_string(config).expect("the config always serialises");
    serde_json::from_str(&text).expect("and parses back")
}

/// Every leaf key of a config JSON (tables recursed, arrays are values), with its value.
fn flatten(value: &Value, prefix: &str, out: &mut BTreeMap<String, Value>) {
    match value {
        Value::Object(map) => {
            for (k, v) in map {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(v, &key, out);
            }
        }
        other => {
            out.insert(prefix.to_string(), other.clone());
        }
    }
}

fn get<'a>(value: &'a Value, key: &str) -> Option<&'a Value> {
    key.split('.').try_fold(value, |v, part| v.get(part))
}

/// Merge `new` into `slot`: tables key by key (keeping the keys `new` does not name), anything
/// else replaced.
fn merge(slot: &mut Value, new: &Value) {
    match (slot, new) {
        (Value::Object(old), Value::Object(update)) => {
            for (k, v) in update {
                merge(old.entry(k.clone()).or_insert(Value::Null), v);
            }
        }
        (slot, new) => *slot = new.clone(),
    }
}

/// Set dotted `key` of `value` to `new` (merged, if both are tables); `""` is the root.
fn set(value: &mut Value, key: &str, new: &Value) {
    let mut at = value;
    for part in key.split('.').filter(|p| !p.is_empty()) {
        if !at.is_object() {
            *at = Value::Object(serde_json::Map::new());
        }
        at = at
            .as_object_mut()
            .expect("made an object")
            .entry(part.to_string())
            .or_insert(Value::Null);
    }
    merge(at, new);
}

fn short(value: &Value) -> String {
    let text = value.to_string();
    if text.chars().count() > 60 {
        let cut: String = text.chars().take(57).collect();
        format!("{cut}...")
    } else {
        text
    }
}

/// Edit distance, for "did you mean" hints on unknown keys.
fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != *cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

fn closest<'a>(key: &str, known: impl Iterator<Item = &'a String>) -> Option<&'a String> {
    let last = key.rsplit('.').next().unwrap_or(key);
    known
        .map(|k| {
            let k_last = k.rsplit('.').next().unwrap_or(k);
            (distance(key, k).min(distance(last, k_last) + 1), k)
        })
        .filter(|(d, _)| *d <= 3)
        .min_by_key(|(d, _)| *d)
        .map(|(_, k)| k)
}

fn type_name(value: &Value) -> &'static str {
    match value {
        Value::Null => "nothing",
        Value::Bool(_) => "a bool",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "a list",
        Value::Object(_) => "a table",
    }
}

fn number(value: &Value) -> Option<f64> {
    value.as_f64().filter(|x| x.is_finite())
}

impl SweepSpec {
    /// Read a spec file (TOML). A relative `config` path is read from the spec's folder.
    pub fn load(path: impl AsRef<Path>) -> Result<SweepSpec> {
        let path = path.as_ref();
        let text = crate::input::read_text(path)?;
        SweepSpec::from_toml_str(&text, &path.display().to_string(), path.parent())
    }

    /// Parse a spec from TOML text; `base_dir` is where a relative `config` path is found.
    pub fn from_toml_str(
        text: &str,
        source_name: &str,
        base_dir: Option<&Path>,
    ) -> Result<SweepSpec> {
        let value: Value =
            toml::from_str(text).map_err(|e| crate::input::toml_error(&e, source_name))?;
        SweepSpec::from_value(value, source_name, base_dir)
    }

    /// Parse a spec from its data (a TOML document or a Python dict as JSON). Every key is
    /// checked here: an unknown key, an empty list, a wrong type or a bad distribution is an
    /// [`Error::InvalidSweep`] naming it.
    pub fn from_value(
        value: Value,
        source_name: &str,
        base_dir: Option<&Path>,
    ) -> Result<SweepSpec> {
        let err = |key: &str, message: String| spec_error(source_name, key, message);
        let Value::Object(top) = value else {
            return Err(err(
                "<spec>",
                format!("must be a table of keys, got {}", type_name(&value)),
            ));
        };
        for key in top.keys() {
            if !SPEC_KEYS.contains(&key.as_str()) {
                let known: Vec<String> = SPEC_KEYS.iter().map(|s| s.to_string()).collect();
                let hint = closest(key, known.iter())
                    .map(|k| format!(" (did you mean `{k}`?)"))
                    .unwrap_or_default();
                return Err(err(
                    key,
                    format!(
                        "unknown sweep key{hint}; a spec has {}",
                        SPEC_KEYS.join(", ")
                    ),
                ));
            }
        }

        // The base config: the file, then `base` over it, each key checked.
        let mut base = match top.get("config") {
            None => ExperimentConfig::default(),
            Some(Value::String(p)) => {
                let path = match base_dir {
                    Some(dir) if Path::new(p).is_relative() => dir.join(p),
                    _ => PathBuf::from(p),
                };
                ExperimentConfig::load(&path)
                    .map(ValidConfig::into_inner)
                    .map_err(|e| match e {
                        Error::Io { .. } => err("config", e.to_string()),
                        e => e,
                    })?
            }
            Some(other) => {
                return Err(err(
                    "config",
                    format!(
                        "must be a path to a config TOML file, got {}",
                        type_name(other)
                    ),
                ));
            }
        };
        let mut defaults = BTreeMap::new();
        flatten(
            &config_json(&ExperimentConfig::default()),
            "",
            &mut defaults,
        );
        let mut spec = SweepSpec {
            source_name: source_name.to_string(),
            base: base.clone(),
            params: BTreeMap::new(),
            samples: 1,
            sample_seed: 0,
            seeds: Vec::new(),
            maps: Vec::new(),
            algos: Vec::new(),
            base_json: config_json(&base),
            defaults,
        };
        match top.get("base") {
            None => {}
            Some(Value::Object(table)) => {
                let mut leaves = BTreeMap::new();
                flatten(&Value::Object(table.clone()), "", &mut leaves);
                for (key, value) in &leaves {
                    spec.check_key(&format!("base.{key}"), key)?;
                    spec.check_value(&format!("base.{key}"), key, value)?;
                }
                let mut json = spec.base_json.clone();
                set(&mut json, "", &Value::Object(table.clone()));
                base = serde_json::from_value(json.clone())
                    .map_err(|e| err("base", format!("does not fit the config: {e}")))?;
                spec.base = base.clone();
                spec.base_json = config_json(&base);
            }
            Some(other) => {
                return Err(err(
                    "base",
                    format!(
                        "must be a table of config keys (as in `rlnn config`), got {}",
                        type_name(other)
                    ),
                ));
            }
        }

        match top.get("params") {
            None => {}
            Some(Value::Object(table)) => spec.parse_params(table, "")?,
            Some(other) => {
                return Err(err(
                    "params",
                    format!(
                        "must be a table of dotted config keys, got {}",
                        type_name(other)
                    ),
                ));
            }
        }

        spec.samples = match top.get("samples") {
            None => 1,
            Some(v) => match v.as_u64() {
                Some(n) if n >= 1 => n as usize,
                _ => {
                    return Err(err(
                        "samples",
                        format!("must be an integer >= 1, got {}", short(v)),
                    ));
                }
            },
        };
        if spec.samples > 1 && !spec.params.values().any(Axis::is_distribution) {
            return Err(err(
                "samples",
                format!(
                    "is {} but no parameter has a distribution (uniform, log_uniform, choice) to draw from; \
                     the trials would repeat",
                    spec.samples
                ),
            ));
        }
        spec.sample_seed = match top.get("sample_seed") {
            None => 0,
            Some(v) => v.as_u64().ok_or_else(|| {
                err(
                    "sample_seed",
                    format!("must be an integer >= 0, got {}", short(v)),
                )
            })?,
        };
        spec.seeds = match top.get("seeds") {
            None => vec![base.seed],
            Some(Value::Number(n)) => match n.as_u64() {
                Some(k) if k >= 1 => (0..k).collect(),
                _ => {
                    return Err(err(
                        "seeds",
                        format!("must be a count >= 1 or a list of seeds, got {n}"),
                    ));
                }
            },
            Some(Value::Array(items)) => {
                let seeds = items
                    .iter()
                    .map(|v| {
                        v.as_u64().ok_or_else(|| {
                            err(
                                "seeds",
                                format!("must hold integers >= 0, got {}", short(v)),
                            )
                        })
                    })
                    .collect::<Result<Vec<u64>>>()?;
                unique_nonempty(&seeds, "seeds", source_name)?;
                seeds
            }
            Some(other) => {
                return Err(err(
                    "seeds",
                    format!(
                        "must be a count or a list of seeds, got {}",
                        type_name(other)
                    ),
                ));
            }
        };
        spec.maps = match top.get("maps") {
            None => vec![base.map.clone()],
            Some(Value::Array(items)) => {
                let maps = items
                    .iter()
                    .map(|v| {
                        v.as_str().map(str::to_string).ok_or_else(|| {
                            err(
                                "maps",
                                format!("must hold map names or paths (strings), got {}", short(v)),
                            )
                        })
                    })
                    .collect::<Result<Vec<String>>>()?;
                unique_nonempty(&maps, "maps", source_name)?;
                maps
            }
            Some(other) => {
                return Err(err(
                    "maps",
                    format!(
                        "must be a list of map names or paths, got {}",
                        type_name(other)
                    ),
                ));
            }
        };
        spec.algos = match top.get("algos") {
            None => vec![base.algo],
            Some(Value::Array(items)) => {
                let algos = items
                    .iter()
                    .map(|v| match v.as_str() {
                        Some("rlnn") => Ok(Algo::Rlnn),
                        Some("tabular") => Ok(Algo::Tabular),
                        _ => Err(err(
                            "algos",
                            format!("must hold \"rlnn\" or \"tabular\", got {}", short(v)),
                        )),
                    })
                    .collect::<Result<Vec<Algo>>>()?;
                unique_nonempty(&algos, "algos", source_name)?;
                algos
            }
            Some(other) => {
                return Err(err(
                    "algos",
                    format!(
                        "must be a list of \"rlnn\" and \"tabular\", got {}",
                        type_name(other)
                    ),
                ));
            }
        };
        for map in &spec.maps {
            let mut config = base.clone();
            config.map = map.clone();
            config
                .load_map()
                .map_err(|e| err("maps", format!("`{map}`: {e}")))?;
        }
        let count = spec.trial_count();
        if count > MAX_TRIALS {
            return Err(err(
                "params",
                format!(
                    "the spec expands to {count} trials, more than {MAX_TRIALS}; shorten a list"
                ),
            ));
        }
        Ok(spec)
    }

    /// Number of trials the spec expands to.
    pub fn trial_count(&self) -> usize {
        let grid: usize = self
            .params
            .values()
            .map(|a| match a {
                Axis::Grid(v) => v.len(),
                _ => 1,
            })
            .fold(1usize, |a, b| a.saturating_mul(b));
        grid.saturating_mul(self.samples)
            .saturating_mul(self.seeds.len())
            .saturating_mul(self.maps.len())
            .saturating_mul(self.algos.len())
    }

    fn check_key(&self, at: &str, key: &str) -> Result<()> {
        if self.defaults.contains_key(key) {
            return Ok(());
        }
        let is_table = self
            .defaults
            .keys()
            .any(|k| k.strip_prefix(key).is_some_and(|r| r.starts_with('.')));
        if is_table {
            return Ok(());
        }
        let hint = closest(key, self.defaults.keys())
            .map(|k| format!(" (did you mean `{k}`?)"))
            .unwrap_or_default();
        Err(spec_error(
            &self.source_name,
            at,
            format!("unknown config key `{key}`{hint}; `rlnn config` lists every key"),
        ))
    }

    /// The base config with `key` set to `value`, or why it does not fit.
    fn config_with(
        &self,
        key: &str,
        value: &Value,
    ) -> std::result::Result<ExperimentConfig, String> {
        let mut json = self.base_json.clone();
        set(&mut json, key, value);
        serde_json::from_value(json).map_err(|e| e.to_string())
    }

    fn check_value(&self, at: &str, key: &str, value: &Value) -> Result<()> {
        self.config_with(key, value).map(drop).map_err(|e| {
            spec_error(
                &self.source_name,
                at,
                format!("{} does not fit `{key}`: {e}", short(value)),
            )
        })
    }

    /// As [`Self::check_value`], and the config with the value must validate.
    fn check_valid(&self, at: &str, key: &str, value: &Value) -> Result<()> {
        self.check_value(at, key, value)?;
        let config = self.config_with(key, value).expect("checked");
        match config.validate() {
            // Only this key's own errors: others (of the base) are reported on their own key
            // when the trials are expanded.
            Err(Error::InvalidConfig {
                key: k, message, ..
            }) if k == key || k.starts_with(&format!("{key}.")) => Err(spec_error(
                &self.source_name,
                at,
                format!("{}: {message}", short(value)),
            )),
            _ => Ok(()),
        }
    }

    fn parse_params(&mut self, table: &serde_json::Map<String, Value>, prefix: &str) -> Result<()> {
        for (k, v) in table {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            let at = format!("params.{key}");
            let err = |message: String| spec_error(&self.source_name, &at, message);
            if let Some(top) = ["seed", "map", "algo"].iter().find(|t| **t == key) {
                return Err(err(format!(
                    "sweep the {top} with the top-level `{top}s` key, not in params"
                )));
            }
            let axis = match v {
                Value::Array(values) => {
                    if values.is_empty() {
                        return Err(err("is an empty list; give at least one value".into()));
                    }
                    self.check_key(&at, &key)?;
                    for value in values {
                        self.check_value(&at, &key, value)?;
                    }
                    Axis::Grid(values.clone())
                }
                Value::Object(dist) if dist.len() == 1 && is_distribution(dist) => {
                    self.check_key(&at, &key)?;
                    self.parse_distribution(&at, &key, dist)?
                }
                Value::Object(inner) => {
                    if let Some(d) = inner.keys().find(|d| DISTRIBUTIONS.contains(&d.as_str())) {
                        return Err(err(format!(
                            "a distribution table holds only its one key `{d}`, got {}",
                            inner.keys().cloned().collect::<Vec<_>>().join(", ")
                        )));
                    }
                    if inner.is_empty() {
                        return Err(err("is an empty table".into()));
                    }
                    if self.defaults.contains_key(&key) {
                        return Err(err(format!(
                            "a table for a value must be a distribution ({}), got {}",
                            DISTRIBUTIONS.join(", "),
                            inner.keys().cloned().collect::<Vec<_>>().join(", ")
                        )));
                    }
                    self.check_key(&at, &key)?;
                    self.parse_params(inner, &key)?;
                    continue;
                }
                other => {
                    return Err(err(format!(
                        "must be a list of values or a distribution ({{ uniform = [low, high] }}, \
                         {{ log_uniform = [low, high] }}, {{ choice = [...] }}), got {}",
                        short(other)
                    )));
                }
            };
            if self.params.insert(key.clone(), axis).is_some() {
                return Err(err("is given twice".into()));
            }
        }
        Ok(())
    }

    fn parse_distribution(
        &self,
        at: &str,
        key: &str,
        dist: &serde_json::Map<String, Value>,
    ) -> Result<Axis> {
        let (kind, arg) = dist.iter().next().expect("one entry");
        let err = |message: String| spec_error(&self.source_name, at, message);
        if kind == "choice" {
            let Some(values) = arg.as_array() else {
                return Err(err(format!(
                    "choice takes a list of values, got {}",
                    short(arg)
                )));
            };
            if values.is_empty() {
                return Err(err(
                    "choice is an empty list; give at least one value".into()
                ));
            }
            for value in values {
                self.check_value(at, key, value)?;
            }
            return Ok(Axis::Choice(values.clone()));
        }
        let bounds = arg
            .as_array()
            .filter(|a| a.len() == 2)
            .and_then(|a| Some((number(&a[0])?, number(&a[1])?)));
        let Some((low, high)) = bounds else {
            return Err(err(format!(
                "{kind} takes [low, high], two finite numbers, got {}",
                short(arg)
            )));
        };
        let default = self.defaults.get(key).cloned().unwrap_or(Value::Null);
        if !default.is_number() {
            return Err(err(format!(
                "{kind} draws numbers, but `{key}` takes {} (use a list or choice)",
                type_name(&default)
            )));
        }
        let integer = default.is_u64() || default.is_i64();
        if low >= high {
            return Err(err(format!("{kind} needs low < high, got [{low}, {high}]")));
        }
        if kind == "log_uniform" && low <= 0.0 {
            return Err(err(format!("log_uniform needs low > 0, got {low}")));
        }
        let round = |x: f64| {
            if integer {
                Value::from(x.round() as i64)
            } else {
                Value::from(x)
            }
        };
        // Draws fall in [low, high): low must be a valid value (validated as a whole config,
        // so ranges are checked too); high only when rounding can reach it.
        self.check_valid(at, key, &round(low))?;
        if integer {
            self.check_valid(at, key, &round(high))?;
        } else {
            self.check_value(at, key, &round(high))?;
        }
        Ok(if kind == "uniform" {
            Axis::Uniform { low, high, integer }
        } else {
            Axis::LogUniform { low, high, integer }
        })
    }

    /// Every trial: for each of `samples` draws, each point of the grid, each map, algorithm and
    /// seed (seeds vary fastest). Draws come from a seeded RNG per (sample, key), so adding a
    /// parameter never changes another's draws. Every trial's config is validated here, so a
    /// value out of range fails before any trial starts.
    pub fn expand(&self) -> Result<Vec<Trial>> {
        let grid: Vec<(&String, &Vec<Value>)> = self
            .params
            .iter()
            .filter_map(|(k, a)| match a {
                Axis::Grid(v) => Some((k, v)),
                _ => None,
            })
            .collect();
        let mut trials = Vec::with_capacity(self.trial_count());
        let mut maps: HashMap<String, Result<Map>> = HashMap::new();
        for sample in 0..self.samples {
            let sample_seed = stream_seed(self.sample_seed, sample as u64);
            let drawn: Vec<(&String, Value)> = self
                .params
                .iter()
                .filter(|(_, a)| a.is_distribution())
                .map(|(k, a)| {
                    let mut rng =
                        Pcg64::seed_from_u64(stream_seed(sample_seed, fnv1a(k.as_bytes())));
                    (k, a.draw(&mut rng))
                })
                .collect();
            let points: usize = grid.iter().map(|(_, v)| v.len()).product();
            for point in 0..points {
                let mut json = self.base_json.clone();
                let mut rest = point;
                // The last key varies fastest, as in nested loops written in key order.
                let mut chosen = Vec::with_capacity(grid.len());
                for (key, values) in grid.iter().rev() {
                    chosen.push((*key, &values[rest % values.len()]));
                    rest /= values.len();
                }
                for (key, value) in chosen.iter().rev() {
                    set(&mut json, key, value);
                }
                for (key, value) in &drawn {
                    set(&mut json, key, value);
                }
                for map in &self.maps {
                    for algo in &self.algos {
                        for seed in &self.seeds {
                            let mut json = json.clone();
                            json["map"] = Value::from(map.clone());
                            json["algo"] = Value::from(algo.name());
                            json["seed"] = Value::from(*seed);
                            let index = trials.len();
                            trials.push(self.trial(index, json, &mut maps)?);
                        }
                    }
                }
            }
        }
        Ok(trials)
    }

    fn trial(
        &self,
        index: usize,
        json: Value,
        maps: &mut HashMap<String, Result<Map>>,
    ) -> Result<Trial> {
        let config: ExperimentConfig = serde_json::from_value(json).map_err(|e| {
            spec_error(
                &self.source_name,
                "params",
                format!("trial {index} does not fit the config: {e}"),
            )
        })?;
        let resolved = config_json(&config);
        let params: BTreeMap<String, Value> = self
            .params
            .keys()
            .map(|k| (k.clone(), get(&resolved, k).cloned().unwrap_or(Value::Null)))
            .collect();
        let describe = || {
            let mut s = format!("trial {index} (");
            for (k, v) in params.iter() {
                let _ = write!(s, "{k} = {}, ", short(v));
            }
            let _ = write!(
                s,
                "map {}, {} seed {})",
                config.map,
                config.algo.name(),
                config.seed
            );
            s
        };
        if let Err(e) = config.validate() {
            let (key, message) = match e {
                Error::InvalidConfig { key, message, .. } => {
                    let at = if self.params.contains_key(&key)
                        || self
                            .params
                            .keys()
                            .any(|p| key.starts_with(&format!("{p}.")))
                    {
                        format!("params.{key}")
                    } else {
                        format!("base.{key}")
                    };
                    (at, format!("{}: {message}", describe()))
                }
                other => ("params".to_string(), format!("{}: {other}", describe())),
            };
            return Err(spec_error(&self.source_name, key, message));
        }
        let map = maps
            .entry(config.map.clone())
            .or_insert_with(|| config.load_map());
        if let Err(e) = map {
            return Err(spec_error(
                &self.source_name,
                "maps",
                format!("`{}`: {e}", config.map),
            ));
        }
        let hash = fnv1a(config.to_toml_string().as_bytes());
        let name = format!("trial-{index:04}-{:08x}", (hash >> 32) as u32 ^ hash as u32);
        Ok(Trial {
            index,
            name,
            params,
            config,
        })
    }
}

const DISTRIBUTIONS: &[&str] = &["uniform", "log_uniform", "choice"];

fn is_distribution(table: &serde_json::Map<String, Value>) -> bool {
    table.keys().all(|k| DISTRIBUTIONS.contains(&k.as_str()))
}

fn unique_nonempty<T: PartialEq + std::fmt::Debug>(
    items: &[T],
    key: &str,
    source_name: &str,
) -> Result<()> {
    if items.is_empty() {
        return Err(spec_error(
            source_name,
            key,
            "is an empty list; give at least one value",
        ));
    }
    for (i, item) in items.iter().enumerate() {
        if items[..i].contains(item) {
            return Err(spec_error(
                source_name,
                key,
                format!("lists {item:?} twice"),
            ));
        }
    }
    Ok(())
}

impl Trial {
    /// Rebuild a trial from its parts (a Ray worker gets them from the driver's expansion);
    /// fails if `name` is not the name this config gets, so a worker never runs a config into
    /// another trial's folder.
    pub fn from_parts(
        index: usize,
        name: &str,
        params: BTreeMap<String, Value>,
        config: ExperimentConfig,
    ) -> Result<Trial> {
        let hash = fnv1a(config.to_toml_string().as_bytes());
        let expected = format!("trial-{index:04}-{:08x}", (hash >> 32) as u32 ^ hash as u32);
        if expected != name {
            return Err(Error::InvalidArgument(format!(
                "trial `{name}` does not match its config (expected the name `{expected}`)"
            )));
        }
        config.validate()?;
        Ok(Trial {
            index,
            name: name.to_string(),
            params,
            config,
        })
    }

    /// The trial's folder under the sweep folder `out`.
    pub fn dir(&self, out: &Path) -> PathBuf {
        out.join(&self.name)
    }

    fn record(&self) -> TrialRecord {
        TrialRecord {
            index: self.index,
            name: self.name.clone(),
            algo: self.config.algo,
            map: self.config.map.clone(),
            seed: self.config.seed,
            params: self.params.clone(),
        }
    }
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

/// Fail if `dir` holds a run of another config (the folder was reused by hand).
fn check_folder(dir: &Path, trial: &Trial) -> Result<()> {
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
            return Err(Error::bad_file(
                &config,
                format!(
                    "holds a run of another config than trial {}; remove the folder to rerun it",
                    trial.name
                ),
            ));
        }
    }
    Ok(())
}

/// Run one trial into its folder under `out`: skipped when finished, continued from its
/// checkpoint when an earlier sweep was interrupted in it, trained from scratch otherwise. A
/// trial that diverges is finished (status `diverged`); the observer asking to stop ends it with
/// [`Error::Interrupted`] after a checkpoint, as a run does.
pub fn run_trial(trial: &Trial, out: &Path, observer: &mut dyn Observer) -> Result<TrialRun> {
    let dir = trial.dir(out);
    if let Some(status) = finished_status(&dir)? {
        return Ok(TrialRun {
            status,
            ran: false,
            resumed: false,
        });
    }
    check_folder(&dir, trial)?;
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    let record = serde_json::to_string_pretty(&trial.record()).expect("record serialises");
    write_atomic(&dir.join(sweep_files::TRIAL), record.as_bytes())?;
    let resumed = dir.join(files::CHECKPOINT).exists();
    let result = if resumed {
        resume(&dir, observer)
    } else {
        // Nothing worth keeping yet (at most a config.toml or a first metrics.csv).
        let options = RunOptions {
            out: Some(dir.clone()),
            overwrite: true,
        };
        train(&ValidConfig::new(trial.config.clone())?, &options, observer)
    };
    let status = match result {
        Ok(_) => TrialStatus::Done,
        Err(Error::Diverged { epoch, message }) => {
            let status = TrialStatus::Diverged { epoch, message };
            mark_trial(&dir, &status)?;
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

/// Progress of a sweep's trials, called from the pool's threads.
pub trait SweepObserver: Sync {
    /// A trial is about to run.
    fn trial_started(&self, _trial: &Trial) {}
    /// After every epoch of a running trial; `Break` stops it (after a checkpoint).
    fn epoch_done(&self, _trial: &Trial, _report: &EpochReport<'_>) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
    /// A trial ended, or was skipped as finished.
    fn trial_done(&self, _trial: &Trial, _run: &TrialRun) {}
    /// Checked before each trial starts: true stops the sweep starting new ones.
    fn stop_requested(&self) -> bool {
        false
    }
}

/// An observer that watches nothing.
pub struct SilentSweep;

impl SweepObserver for SilentSweep {}

struct TrialObserver<'a> {
    inner: &'a dyn SweepObserver,
    trial: &'a Trial,
}

impl Observer for TrialObserver<'_> {
    fn epoch_done(&mut self, report: &EpochReport<'_>) -> ControlFlow<()> {
        self.inner.epoch_done(self.trial, report)
    }
}

/// How the local backend runs a sweep.
#[derive(Clone, Debug, Default)]
pub struct SweepOptions {
    /// Trials run at once, one per thread; 0: one per core.
    pub workers: usize,
    /// Run at most this many of the pending trials, then return (the rest wait for a restart).
    pub max_trials: Option<usize>,
}

/// What [`run_sweep`] did.
#[derive(Clone, Debug)]
pub struct SweepReport {
    /// Trials in the spec.
    pub trials: usize,
    /// Already finished when the sweep started, so skipped.
    pub skipped: usize,
    /// Run (to their end) by this call.
    pub ran: usize,
    /// Of those, continued from an interrupted sweep's checkpoint.
    pub resumed: usize,
    /// Every trial is finished.
    pub complete: bool,
    /// Stopped by the observer (Ctrl-C) before the end.
    pub interrupted: bool,
    /// The combined table, written whatever happened, with a row per finished trial.
    pub table: PathBuf,
}

/// Run the spec's trials on a rayon pool of `options.workers` threads into the sweep folder
/// `out`, one run folder per trial, then write `sweep.csv`. Finished trials are skipped, so a
/// restart after an interruption picks up where it stopped. A trial's error other than
/// divergence ends the sweep (trials already running finish first) and is returned.
pub fn run_sweep(
    spec: &SweepSpec,
    out: &Path,
    options: &SweepOptions,
    observer: &dyn SweepObserver,
) -> Result<SweepReport> {
    let trials = spec.expand()?;
    if out.exists() && !out.is_dir() {
        return Err(Error::InvalidArgument(format!(
            "{}: the output folder is a file; choose a folder",
            out.display()
        )));
    }
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let mut pending = Vec::new();
    let mut skipped = 0;
    for trial in &trials {
        match finished_status(&trial.dir(out))? {
            Some(status) => {
                skipped += 1;
                observer.trial_done(
                    trial,
                    &TrialRun {
                        status,
                        ran: false,
                        resumed: false,
                    },
                );
            }
            None => pending.push(trial),
        }
    }
    let limit = options.max_trials.unwrap_or(usize::MAX).min(pending.len());
    let pending = &pending[..limit];
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.workers)
        .thread_name(|i| format!("rlnn-sweep-{i}"))
        .build()
        .map_err(|e| Error::InvalidArgument(format!("cannot start the sweep's threads: {e}")))?;
    let stop = AtomicBool::new(false);
    let interrupted = AtomicBool::new(false);
    let ran = AtomicUsize::new(0);
    let resumed = AtomicUsize::new(0);
    let first_error: Mutex<Option<Error>> = Mutex::new(None);
    pool.install(|| {
        pending.par_iter().with_max_len(1).for_each(|trial| {
            if stop.load(Ordering::SeqCst) || observer.stop_requested() {
                return;
            }
            observer.trial_started(trial);
            let mut tagged = TrialObserver {
                inner: observer,
                trial,
            };
            match run_trial(trial, out, &mut tagged) {
                Ok(run) => {
                    ran.fetch_add(1, Ordering::SeqCst);
                    resumed.fetch_add(usize::from(run.resumed), Ordering::SeqCst);
                    observer.trial_done(trial, &run);
                }
                Err(Error::Interrupted { .. }) => {
                    interrupted.store(true, Ordering::SeqCst);
                    stop.store(true, Ordering::SeqCst);
                }
                Err(e) => {
                    stop.store(true, Ordering::SeqCst);
                    let mut slot = first_error.lock().expect("error slot");
                    if slot.is_none() {
                        *slot = Some(e);
                    }
                }
            }
        });
    });
    let table = write_sweep_table(&trials, out)?;
    if let Some(e) = first_error.into_inner().expect("error slot") {
        return Err(e);
    }
    let ran = ran.into_inner();
    Ok(SweepReport {
        trials: trials.len(),
        skipped,
        ran,
        resumed: resumed.into_inner(),
        complete: skipped + ran == trials.len(),
        interrupted: interrupted.into_inner()
            || (observer.stop_requested() && skipped + ran < trials.len()),
        table,
    })
}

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

fn read_metrics(path: &Path) -> Result<Vec<EpochMetrics>> {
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

/// `sweep.csv` for `trials` under `out`: `trial,name,status,algo,map,seed`, one column per
/// swept parameter (by dotted key), then [`TABLE_METRICS`] (the means over the last up to 50
/// epochs, as in `summary.json`, and the last epoch's values). One row per finished trial, read
/// from its `metrics.csv`, so the table is a deterministic function of the spec: the same bytes
/// from either backend, and after any number of interruptions.
pub fn sweep_table(trials: &[Trial], out: &Path) -> Result<String> {
    let keys: Vec<&String> = trials
        .first()
        .map(|t| t.params.keys().collect())
        .unwrap_or_default();
    let mut text = String::from("trial,name,status,algo,map,seed");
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

#[cfg(test)]
mod tests {
    use super::*;

    /// 2 hidden sizes x 2 seeds: 4 trials of 3 epochs x 100 steps.
    const TINY: &str = r#"
seeds = [0, 1]
[base]
epochs = 3
steps_per_epoch = 100
[params]
"rlnn.network.hidden" = [8, 16]
"#;

    fn spec(text: &str) -> Result<SweepSpec> {
        SweepSpec::from_toml_str(text, "test.toml", None)
    }

    /// The error of a bad spec: an `InvalidSweep` naming `key`, its message holding `needle`.
    fn bad(text: &str, key: &str, needle: &str) {
        let err = spec(text)
            .and_then(|s| s.expand().map(drop))
            .expect_err("must fail");
        let message = err.to_string();
        match &err {
            Error::InvalidSweep { key: k, .. } => assert_eq!(k, key, "{message}"),
            other => panic!("expected InvalidSweep for {key}, got {other}"),
        }
        assert!(message.contains(key), "{message}");
        assert!(
            message.contains(needle),
            "`{needle}` missing from: {message}"
        );
        assert!(message.starts_with("test.toml: "), "{message}");
    }

    fn tempdir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("rlnn-sweep-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn a_grid_expands_in_key_order_with_seeds_fastest() {
        let trials = spec(TINY).unwrap().expand().unwrap();
        let got: Vec<(Value, u64)> = trials
            .iter()
            .map(|t| (t.params["rlnn.network.hidden"].clone(), t.config.seed))
            .collect();
        assert_eq!(
            got,
            vec![
                (Value::from(8), 0),
                (Value::from(8), 1),
                (Value::from(16), 0),
                (Value::from(16), 1)
            ]
        );
        assert_eq!(trials[2].config.rlnn.network.hidden, 16);
        assert_eq!(trials[2].config.epochs, 3);
        for (i, t) in trials.iter().enumerate() {
            assert_eq!(t.index, i);
            assert!(t.name.starts_with(&format!("trial-{i:04}-")), "{}", t.name);
            assert_eq!(t.name.len(), "trial-0000-".len() + 8);
        }
        // Deterministic: the same spec, the same names.
        let again = spec(TINY).unwrap().expand().unwrap();
        assert_eq!(trials, again);
    }

    #[test]
    fn two_grid_axes_vary_the_last_key_fastest_and_nested_tables_flatten() {
        let s = spec(
            "[params.rlnn]\ngamma = [0.9, 0.99]\n[params.rlnn.optimizer]\nkind = [\"sgd\", \"adam\"]\n",
        )
        .unwrap();
        assert_eq!(
            s.params.keys().collect::<Vec<_>>(),
            ["rlnn.gamma", "rlnn.optimizer.kind"]
        );
        let t = s.expand().unwrap();
        let got: Vec<String> = t
            .iter()
            .map(|t| {
                format!(
                    "{} {}",
                    t.params["rlnn.gamma"], t.params["rlnn.optimizer.kind"]
                )
            })
            .collect();
        assert_eq!(
            got,
            [
                "0.9 \"sgd\"",
                "0.9 \"adam\"",
                "0.99 \"sgd\"",
                "0.99 \"adam\""
            ]
        );
    }

    #[test]
    fn distributions_draw_deterministically_within_bounds() {
        let text = r#"
samples = 20
sample_seed = 3
algos = ["rlnn", "tabular"]
[params]
"rlnn.optimizer.learning_rate" = { log_uniform = [1e-3, 1e-1] }
"exploration.decay" = { uniform = [0.9, 0.99] }
"rlnn.network.hidden" = { log_uniform = [4, 64] }
"env.sensors.response" = { choice = ["linear", "inverse-square"] }
"#;
        let trials = spec(text).unwrap().expand().unwrap();
        assert_eq!(trials.len(), 40);
        for pair in trials.chunks(2) {
            // Both learners of a sample get the same draws.
            assert_eq!(pair[0].params, pair[1].params);
            assert_eq!(pair[0].config.algo, Algo::Rlnn);
            assert_eq!(pair[1].config.algo, Algo::Tabular);
        }
        let lr: Vec<f32> = trials
            .iter()
            .map(|t| t.config.rlnn.optimizer.learning_rate)
            .collect();
        assert!(lr.iter().all(|x| (1e-3..1e-1).contains(x)), "{lr:?}");
        assert!(lr.iter().any(|x| *x < 1e-2) && lr.iter().any(|x| *x > 1e-2));
        let hidden: Vec<usize> = trials
            .iter()
            .map(|t| t.config.rlnn.network.hidden)
            .collect();
        assert!(hidden.iter().all(|h| (4..=64).contains(h)), "{hidden:?}");
        assert!(
            trials
                .iter()
                .all(|t| (0.9..0.99).contains(&t.config.exploration.decay))
        );
        let linear = trials
            .iter()
            .filter(|t| t.params["env.sensors.response"] == "linear")
            .count();
        assert!(linear > 0 && linear < 40);
        // A value in the table is the config's own (an f32 read back in shortest form).
        let t = &trials[0];
        assert_eq!(
            t.params["rlnn.optimizer.learning_rate"].as_f64().unwrap() as f32,
            t.config.rlnn.optimizer.learning_rate
        );
        assert_eq!(spec(text).unwrap().expand().unwrap(), trials);
        // Another sample seed, other draws; adding a parameter keeps the others' draws.
        let other = spec(&text.replace("sample_seed = 3", "sample_seed = 4"))
            .unwrap()
            .expand()
            .unwrap();
        assert_ne!(other[0].params, trials[0].params);
        let more = spec(&format!(
            "{text}\"rlnn.gamma\" = {{ uniform = [0.9, 0.99] }}\n"
        ))
        .unwrap()
        .expand()
        .unwrap();
        assert_eq!(
            more[5].params["rlnn.optimizer.learning_rate"],
            trials[5].params["rlnn.optimizer.learning_rate"]
        );
    }

    #[test]
    fn seeds_maps_algos_and_base_shape_the_trials() {
        let s = spec(
            "seeds = 3\nmaps = [\"paper\", \"empty\"]\nalgos = [\"tabular\"]\n[base]\nepochs = 7\n[base.rlnn]\ngamma = 0.9\n",
        )
        .unwrap();
        let t = s.expand().unwrap();
        assert_eq!(t.len(), 6);
        assert_eq!(t[0].config.map, "paper");
        assert_eq!(t[3].config.map, "empty");
        assert_eq!(
            t.iter().map(|t| t.config.seed).collect::<Vec<_>>(),
            [0, 1, 2, 0, 1, 2]
        );
        assert!(t.iter().all(|t| t.config.algo == Algo::Tabular
            && t.config.epochs == 7
            && t.config.rlnn.gamma == 0.9
            && t.config.rlnn.batch_size == 32));
        assert!(t.iter().all(|t| t.params.is_empty()));
    }

    #[test]
    fn a_config_file_is_read_beside_the_spec_and_base_goes_over_it() {
        let dir = tempdir("configfile");
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("base.toml"), "epochs = 9\nsteps_per_epoch = 50\n").unwrap();
        std::fs::write(
            dir.join("s.toml"),
            "config = \"base.toml\"\n[base]\nepochs = 4\n",
        )
        .unwrap();
        let t = SweepSpec::load(dir.join("s.toml"))
            .unwrap()
            .expand()
            .unwrap();
        assert_eq!((t[0].config.epochs, t[0].config.steps_per_epoch), (4, 50));
        std::fs::write(dir.join("s.toml"), "config = \"nope.toml\"\n").unwrap();
        let err = SweepSpec::load(dir.join("s.toml")).unwrap_err();
        assert!(
            matches!(&err, Error::InvalidSweep { key, .. } if key == "config"),
            "{err}"
        );
    }

    #[test]
    fn a_table_valued_parameter_merges_into_the_base_table() {
        let t = spec(
            "[params]\n\"rlnn.optimizer\" = [{ kind = \"adam\", learning_rate = 0.001 }, { kind = \"sgd\" }]\n",
        )
        .unwrap()
        .expand()
        .unwrap();
        assert_eq!(t[0].config.rlnn.optimizer.learning_rate, 0.001);
        assert_eq!(t[1].config.rlnn.optimizer.learning_rate, 0.02);
        assert_eq!(t[1].config.rlnn.optimizer.max_grad_norm, Some(0.5));
    }

    #[test]
    fn unknown_keys_are_named_with_a_hint() {
        bad(
            "[params]\n\"rlnn.network.hiden\" = [8]\n",
            "params.rlnn.network.hiden",
            "did you mean `rlnn.network.hidden`",
        );
        bad(
            "[params.rlnn.optimiser]\nlearning_rate = [0.1]\n",
            "params.rlnn.optimiser",
            "unknown config key",
        );
        bad("sample = 3\n", "sample", "did you mean `samples`");
        bad("[base]\nepoch = 3\n", "base.epoch", "did you mean `epochs`");
    }

    #[test]
    fn empty_lists_are_named() {
        bad(
            "[params]\n\"rlnn.gamma\" = []\n",
            "params.rlnn.gamma",
            "empty list",
        );
        bad("seeds = []\n", "seeds", "empty list");
        bad("maps = []\n", "maps", "empty list");
        bad("algos = []\n", "algos", "empty list");
        bad(
            "[params]\n\"rlnn.gamma\" = { choice = [] }\n",
            "params.rlnn.gamma",
            "empty list",
        );
    }

    #[test]
    fn wrong_types_are_named() {
        bad(
            "[params]\n\"rlnn.network.hidden\" = [8, \"big\"]\n",
            "params.rlnn.network.hidden",
            "\"big\" does not fit",
        );
        bad(
            "[params]\n\"rlnn.network.hidden\" = [8.5]\n",
            "params.rlnn.network.hidden",
            "does not fit",
        );
        bad(
            "[params]\n\"rlnn.gamma\" = 0.9\n",
            "params.rlnn.gamma",
            "must be a list",
        );
        bad("samples = \"two\"\n", "samples", "integer >= 1");
        bad("samples = 0\n", "samples", "integer >= 1");
        bad("seeds = [1, -1]\n", "seeds", "integers >= 0");
        bad("seeds = [1, 1]\n", "seeds", "twice");
        bad("algos = [\"dqn\"]\n", "algos", "\"rlnn\" or \"tabular\"");
        bad("maps = [3]\n", "maps", "strings");
        bad("[base]\nepochs = \"many\"\n", "base.epochs", "does not fit");
        bad("params = [1]\n", "params", "must be a table");
    }

    #[test]
    fn bad_distributions_are_named() {
        let d = |dist: &str| format!("[params]\n\"rlnn.optimizer.learning_rate\" = {dist}\n");
        let key = "params.rlnn.optimizer.learning_rate";
        bad(&d("{ uniform = [0.1, 0.01] }"), key, "low < high");
        bad(&d("{ log_uniform = [0.0, 0.1] }"), key, "low > 0");
        bad(&d("{ uniform = [0.1] }"), key, "[low, high]");
        bad(&d("{ uniform = [\"a\", 1] }"), key, "[low, high]");
        bad(&d("{ normal = [0, 1] }"), key, "must be a distribution");
        bad(
            &d("{ uniform = [0.1, 0.2], choice = [1] }"),
            key,
            "only its one key",
        );
        bad(
            "[params]\n\"env.on_collision\" = { uniform = [0, 1] }\n",
            "params.env.on_collision",
            "takes a string",
        );
        bad(
            "samples = 2\n[params]\n\"rlnn.gamma\" = [0.9]\n",
            "samples",
            "no parameter has a distribution",
        );
    }

    #[test]
    fn values_out_of_range_and_misplaced_keys_are_named() {
        bad(
            "[params]\n\"rlnn.optimizer.learning_rate\" = [0.1, -1.0]\n",
            "params.rlnn.optimizer.learning_rate",
            "must be finite and > 0",
        );
        bad(
            "[params]\n\"rlnn.optimizer.learning_rate\" = { uniform = [-1.0, 0.1] }\n",
            "params.rlnn.optimizer.learning_rate",
            "must be finite and > 0",
        );
        bad("[base]\nepochs = 0\n", "base.epochs", "at least 1");
        bad("[params]\nseed = [1, 2]\n", "params.seed", "`seeds`");
        bad("maps = [\"nowhere\"]\n", "maps", "unknown map `nowhere`");
    }

    struct Counting {
        started: AtomicUsize,
    }

    impl SweepObserver for Counting {
        fn trial_started(&self, _: &Trial) {
            self.started.fetch_add(1, Ordering::SeqCst);
        }
    }

    #[test]
    fn an_interrupted_sweep_resumes_without_rerunning_finished_trials() {
        let s = spec(TINY).unwrap();
        let whole = tempdir("whole");
        let report = run_sweep(&s, &whole, &SweepOptions::default(), &SilentSweep).unwrap();
        assert_eq!((report.trials, report.ran, report.skipped), (4, 4, 0));
        assert!(report.complete);

        let part = tempdir("part");
        let first = SweepOptions {
            workers: 2,
            max_trials: Some(2),
        };
        let report = run_sweep(&s, &part, &first, &SilentSweep).unwrap();
        assert_eq!((report.ran, report.complete), (2, false));
        let partial = std::fs::read_to_string(part.join(sweep_files::TABLE)).unwrap();
        assert_eq!(partial.lines().count(), 3, "{partial}");
        let trials = s.expand().unwrap();
        let stamp = |t: &Trial| {
            std::fs::metadata(t.dir(&part).join(files::SUMMARY))
                .and_then(|m| m.modified())
                .ok()
        };
        let before: Vec<_> = trials.iter().map(stamp).collect();
        assert_eq!(before.iter().filter(|s| s.is_some()).count(), 2);
        let counting = Counting {
            started: AtomicUsize::new(0),
        };
        let report = run_sweep(&s, &part, &SweepOptions::default(), &counting).unwrap();
        assert_eq!((report.ran, report.skipped), (2, 2));
        assert_eq!(counting.started.load(Ordering::SeqCst), 2);
        for (t, b) in trials.iter().zip(&before) {
            if b.is_some() {
                assert_eq!(stamp(t), *b, "{} was rerun", t.name);
            }
        }
        let read = |d: &Path, f: &str| std::fs::read(d.join(f)).unwrap();
        assert_eq!(
            read(&part, sweep_files::TABLE),
            read(&whole, sweep_files::TABLE)
        );
        for t in &trials {
            assert_eq!(
                read(&t.dir(&part), files::METRICS),
                read(&t.dir(&whole), files::METRICS)
            );
        }
        let table = String::from_utf8(read(&whole, sweep_files::TABLE)).unwrap();
        let header = table.lines().next().unwrap();
        assert_eq!(
            header,
            format!(
                "trial,name,status,algo,map,seed,rlnn.network.hidden,{}",
                TABLE_METRICS.join(",")
            )
        );
        assert!(
            table
                .lines()
                .nth(3)
                .unwrap()
                .starts_with(&format!("2,{},done,rlnn,paper,0,16,3,", trials[2].name))
        );
        // A third run has nothing to do.
        let report = run_sweep(&s, &part, &SweepOptions::default(), &SilentSweep).unwrap();
        assert_eq!((report.ran, report.skipped, report.complete), (0, 4, true));
    }

    struct StopAtEpoch2;

    impl SweepObserver for StopAtEpoch2 {
        fn epoch_done(&self, _: &Trial, report: &EpochReport<'_>) -> ControlFlow<()> {
            if report.metrics.epoch == 2 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        }
    }

    #[test]
    fn a_trial_stopped_mid_run_continues_from_its_checkpoint_bit_identically() {
        let s = spec(&format!("{TINY}\n")).unwrap();
        let trials = s.expand().unwrap();
        let whole = tempdir("trial-whole");
        run_trial(&trials[1], &whole, &mut crate::experiment::Silent).unwrap();
        let dir = tempdir("trial-stopped");
        let options = SweepOptions {
            workers: 1,
            max_trials: Some(1),
        };
        let report = run_sweep(&s, &dir, &options, &StopAtEpoch2).unwrap();
        assert!(report.interrupted && !report.complete && report.ran == 0);
        assert_eq!(finished_status(&trials[0].dir(&dir)).unwrap(), None);
        // Trial 0 resumes; the stop only ever hit trial 0.
        let report = run_sweep(&s, &dir, &SweepOptions::default(), &SilentSweep).unwrap();
        assert_eq!((report.ran, report.resumed, report.complete), (4, 1, true));
        let again = tempdir("trial-again");
        run_trial(&trials[0], &again, &mut crate::experiment::Silent).unwrap();
        for (t, reference) in [(&trials[0], &again), (&trials[1], &whole)] {
            assert_eq!(
                std::fs::read(t.dir(&dir).join(files::METRICS)).unwrap(),
                std::fs::read(t.dir(reference).join(files::METRICS)).unwrap()
            );
        }
    }

    #[test]
    fn a_diverging_trial_is_finished_as_diverged_and_the_sweep_goes_on() {
        let s = spec(
            "[base]\nepochs = 6\nsteps_per_epoch = 200\n[base.rlnn]\nlearning_starts = 400\n\
             [base.rlnn.optimizer]\nmax_grad_norm = 0.0\n\
             [params]\n\"rlnn.optimizer.learning_rate\" = [0.02, 1e6]\n",
        )
        .unwrap();
        let dir = tempdir("diverge");
        let report = run_sweep(&s, &dir, &SweepOptions::default(), &SilentSweep).unwrap();
        assert!(report.complete, "{report:?}");
        let trials = s.expand().unwrap();
        assert_eq!(
            finished_status(&trials[0].dir(&dir)).unwrap(),
            Some(TrialStatus::Done)
        );
        let status = finished_status(&trials[1].dir(&dir)).unwrap().unwrap();
        assert_eq!(status.name(), "diverged", "{status:?}");
        let table = std::fs::read_to_string(dir.join(sweep_files::TABLE)).unwrap();
        assert!(
            table.lines().nth(2).unwrap().contains(",diverged,"),
            "{table}"
        );
        let report = run_sweep(&s, &dir, &SweepOptions::default(), &SilentSweep).unwrap();
        assert_eq!((report.ran, report.skipped), (0, 2));
    }

    #[test]
    fn a_trial_rebuilt_from_its_parts_must_match_its_name() {
        let t = spec(TINY).unwrap().expand().unwrap().remove(1);
        let toml = t.config.to_toml_string();
        let config = ExperimentConfig::from_toml_str(&toml, "t")
            .unwrap()
            .into_inner();
        let rebuilt =
            Trial::from_parts(t.index, &t.name, t.params.clone(), config.clone()).unwrap();
        assert_eq!(rebuilt, t);
        assert!(Trial::from_parts(2, &t.name, t.params.clone(), config).is_err());
    }

    #[test]
    fn metrics_rows_parse_back_exactly() {
        let m = EpochMetrics {
            epoch: 3,
            collisions: 2,
            reward: 0.1 + 0.2,
            mean_td_loss: 1e-7,
            temperature: 0.97,
            forward_share: 1.0 / 3.0,
            longest_free_steps: 40,
            coverage: 0.123_456_79,
            steps: 100,
        };
        assert_eq!(EpochMetrics::from_csv_row(&m.csv_row()), Some(m.clone()));
        assert_eq!(EpochMetrics::from_csv_row("1,2,3"), None);
        assert_eq!(
            EpochMetrics::from_csv_row(&format!("{},9", m.csv_row())),
            None
        );
    }

    #[test]
    fn csv_cells_with_commas_are_quoted() {
        assert_eq!(value_cell(&Value::from("a,b")), "\"a,b\"");
        assert_eq!(value_cell(&serde_json::json!([1.5, 2])), "\"[1.5,2]\"");
        assert_eq!(value_cell(&Value::from("say \"hi\"")), "\"say \"\"hi\"\"\"");
    }
}
