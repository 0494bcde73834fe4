//! A spec expanded into its trials: the grid crossed with the draws, maps, learners and seeds,
//! each trial's config validated and named by its index and a hash of the config.

use std::collections::{BTreeMap, HashMap};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rand::SeedableRng;
use rand_pcg::Pcg64;
use serde_json::Value;

use super::SweepSpec;
use super::axis::Axis;
use super::keys::{config_json, get, set, short, spec_error};
use super::trial::TrialRecord;
use crate::experiment::{ExperimentConfig, stream_seed};
use crate::hash::fnv1a;
use crate::world::Map;
use crate::{Error, Result};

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

impl SweepSpec {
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
        let mut config: ExperimentConfig = crate::input::from_json(json).map_err(|e| {
            spec_error(
                &self.source_name,
                "params",
                format!("trial {index} does not fit the config: {e}"),
            )
        })?;
        // Each trial's network follows its own observation (a swept sensor count or history).
        config.resolve_inputs();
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
        let name = trial_name(index, &config);
        Ok(Trial {
            index,
            name,
            params,
            config,
        })
    }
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
        let expected = trial_name(index, &config);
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

    pub(super) fn record(&self) -> TrialRecord {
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

/// `trial-<index>-<8 hex digits>`: the hash of the config folded to 32 bits.
fn trial_name(index: usize, config: &ExperimentConfig) -> String {
    let hash = fnv1a(config.to_toml_string().as_bytes());
    format!("trial-{index:04}-{:08x}", (hash >> 32) as u32 ^ hash as u32)
}
