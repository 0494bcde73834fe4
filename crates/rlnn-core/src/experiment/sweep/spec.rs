//! The spec: its top level parsed (serde rejects unknown keys), the base config, seeds, maps
//! and learners checked; the swept parameters are read by `params.rs`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use serde::de::Visitor;
use serde_json::Value;

use super::axis::Axis;
use super::keys::{closest, config_json, flatten, set, short, spec_error, type_name};
use crate::experiment::{Algo, ExperimentConfig};
use crate::{Error, Result};

/// More trials than this is almost surely a typo in a spec (a grid with one axis too many).
pub const MAX_TRIALS: usize = 100_000;

/// The most seeds a sweep's `seeds` count or a comparison may ask for: each seed is a whole
/// training run, and reports over seeds use tens (Agarwal et al. 2021 ask for 10 or more), so
/// 10,000 is far past real use while its list stays a few kilobytes.
pub const MAX_SEEDS: u64 = 10_000;

/// The spec key, and the option of the front ends, that lane groups once took.
pub const LANES_KEY: &str = "lanes";

/// The notice a spec or call that still asks for lanes gets: it runs, every run alone.
pub const LANES_REMOVED: &str = "lanes were removed: every run trains alone, with the same results (docs/BENCHMARKS.md, \"Lanes: tried and removed\")";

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
    /// What the spec asks for that no longer has an effect (a `lanes` key), one line each, for
    /// the front end to show its user once; the spec runs as if it were not there.
    pub notices: Vec<String>,
    pub(super) base_json: Value,
    pub(super) defaults: BTreeMap<String, Value>,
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
        let (top, notices) = RawSpec::parse(value, source_name)?;
        let base = base_config(top.config.as_ref(), source_name, base_dir)?;
        let mut spec = SweepSpec::over(base, source_name);
        spec.notices = notices;
        spec.read_base(top.base.as_ref())?;
        spec.read_params(top.params.as_ref())?;
        spec.read_samples(top.samples.as_ref())?;
        spec.read_sample_seed(top.sample_seed.as_ref())?;
        spec.read_seeds(top.seeds.as_ref())?;
        spec.read_maps(top.maps.as_ref())?;
        spec.read_algos(top.algos.as_ref())?;
        spec.check_trial_count()?;
        Ok(spec)
    }

    /// A spec of one trial of `base`, before its keys are read.
    fn over(base: ExperimentConfig, source_name: &str) -> SweepSpec {
        let mut defaults = BTreeMap::new();
        flatten(
            &config_json(&ExperimentConfig::default()),
            "",
            &mut defaults,
        );
        // A table the defaults leave out of the config is still a key to sweep.
        flatten(
            &serde_json::to_value(crate::observation::ObservationConfig::default())
                .expect("the observation table always serialises"),
            "env.observation",
            &mut defaults,
        );
        SweepSpec {
            source_name: source_name.to_string(),
            base_json: config_json(&base),
            base,
            params: BTreeMap::new(),
            samples: 1,
            sample_seed: 0,
            seeds: Vec::new(),
            maps: Vec::new(),
            algos: Vec::new(),
            notices: Vec::new(),
            defaults,
        }
    }

    fn err(&self, key: &str, message: String) -> Error {
        spec_error(&self.source_name, key, message)
    }

    /// `base`: config keys over the base config, each checked.
    fn read_base(&mut self, value: Option<&Value>) -> Result<()> {
        let table = match value {
            None => return Ok(()),
            Some(Value::Object(table)) => table,
            Some(other) => {
                return Err(self.err(
                    "base",
                    format!(
                        "must be a table of config keys (as in `rlnn config`), got {}",
                        type_name(other)
                    ),
                ));
            }
        };
        let mut leaves = BTreeMap::new();
        flatten(&Value::Object(table.clone()), "", &mut leaves);
        for (key, value) in &leaves {
            self.check_key(&format!("base.{key}"), key)?;
            self.check_value(&format!("base.{key}"), key, value)?;
        }
        let mut json = self.base_json.clone();
        set(&mut json, "", &Value::Object(table.clone()));
        self.base = crate::input::from_json(json)
            .map_err(|e| self.err("base", format!("does not fit the config: {e}")))?;
        self.base_json = config_json(&self.base);
        Ok(())
    }

    /// `params`: the swept keys ([`SweepSpec::parse_params`]).
    fn read_params(&mut self, value: Option<&Value>) -> Result<()> {
        match value {
            None => Ok(()),
            Some(Value::Object(table)) => self.parse_params(table, ""),
            Some(other) => Err(self.err(
                "params",
                format!(
                    "must be a table of dotted config keys, got {}",
                    type_name(other)
                ),
            )),
        }
    }

    /// `samples`: a count >= 1, above 1 only with a distribution to draw from.
    fn read_samples(&mut self, value: Option<&Value>) -> Result<()> {
        self.samples = match value {
            None => 1,
            Some(v) => match v.as_u64() {
                Some(n) if n >= 1 => n as usize,
                _ => {
                    return Err(self.err(
                        "samples",
                        format!("must be an integer >= 1, got {}", short(v)),
                    ));
                }
            },
        };
        if self.samples > 1 && !self.params.values().any(Axis::is_distribution) {
            return Err(self.err(
                "samples",
                format!(
                    "is {} but no parameter has a distribution (uniform, log_uniform, choice) to draw from; \
                     the trials would repeat",
                    self.samples
                ),
            ));
        }
        Ok(())
    }

    /// `sample_seed`: an integer >= 0.
    fn read_sample_seed(&mut self, value: Option<&Value>) -> Result<()> {
        self.sample_seed = match value {
            None => 0,
            Some(v) => v.as_u64().ok_or_else(|| {
                self.err(
                    "sample_seed",
                    format!("must be an integer >= 0, got {}", short(v)),
                )
            })?,
        };
        Ok(())
    }

    /// `seeds`: a count `k` (seeds `0..k`) or a list of seeds; the base config's seed without.
    fn read_seeds(&mut self, value: Option<&Value>) -> Result<()> {
        self.seeds = match value {
            Some(Value::Number(n)) => {
                match n.as_u64() {
                    // Checked before the list is built: a count of 2^64 - 1 is a capacity overflow.
                    Some(k) if k > MAX_SEEDS => {
                        return Err(self.err(
                        "seeds",
                        format!("a count of {k} is more than {MAX_SEEDS}, the most seeds a sweep runs"),
                    ));
                    }
                    Some(k) if k >= 1 => (0..k).collect(),
                    _ => {
                        return Err(self.err(
                            "seeds",
                            format!("must be a count >= 1 or a list of seeds, got {n}"),
                        ));
                    }
                }
            }
            seeds => self.lists().parse(
                seeds,
                "seeds",
                self.base.seed,
                ("a count or a list of seeds", "integers >= 0"),
                Value::as_u64,
            )?,
        };
        Ok(())
    }

    /// `maps`: a list of maps, each of which must load; the base config's map without.
    fn read_maps(&mut self, value: Option<&Value>) -> Result<()> {
        self.maps = self.lists().parse(
            value,
            "maps",
            self.base.map.clone(),
            (
                "a list of map names or paths",
                "map names or paths (strings)",
            ),
            |v| v.as_str().map(str::to_string),
        )?;
        for map in &self.maps {
            let mut config = self.base.clone();
            config.map = map.clone();
            config
                .load_map()
                .map_err(|e| self.err("maps", format!("`{map}`: {e}")))?;
        }
        Ok(())
    }

    /// `algos`: a list of learners; the base config's without.
    fn read_algos(&mut self, value: Option<&Value>) -> Result<()> {
        self.algos = self.lists().parse(
            value,
            "algos",
            self.base.algo,
            (
                "a list of \"rlnn\" and \"tabular\"",
                "\"rlnn\" or \"tabular\"",
            ),
            |v| match v.as_str() {
                Some("rlnn") => Some(Algo::Rlnn),
                Some("tabular") => Some(Algo::Tabular),
                _ => None,
            },
        )?;
        Ok(())
    }

    fn lists(&self) -> Lists<'_> {
        Lists {
            source_name: &self.source_name,
        }
    }

    /// At most [`MAX_TRIALS`] trials, counted before anything is expanded.
    fn check_trial_count(&self) -> Result<()> {
        match self.checked_trial_count() {
            Some(count) if count <= MAX_TRIALS => Ok(()),
            count => Err(self.err(
                "params",
                format!(
                    "the spec expands to {} trials, more than {MAX_TRIALS}; shorten a list",
                    count.map_or_else(|| "more than 2^64".to_string(), |c| c.to_string())
                ),
            )),
        }
    }

    /// The grid's points times the samples, seeds, maps and learners, or `None` if the product
    /// overflows.
    fn checked_trial_count(&self) -> Option<usize> {
        let mut factors = self
            .params
            .values()
            .map(|a| match a {
                Axis::Grid(v) => v.len(),
                _ => 1,
            })
            .chain([
                self.samples,
                self.seeds.len(),
                self.maps.len(),
                self.algos.len(),
            ]);
        factors.try_fold(1usize, |count, f| count.checked_mul(f))
    }

    /// Number of trials the spec expands to ([`usize::MAX`] if that overflows).
    pub fn trial_count(&self) -> usize {
        self.checked_trial_count().unwrap_or(usize::MAX)
    }
}

/// The top level of a spec: serde rejects any other key, and [`spec_keys`] reads the names.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    config: Option<Value>,
    base: Option<Value>,
    params: Option<Value>,
    samples: Option<Value>,
    sample_seed: Option<Value>,
    seeds: Option<Value>,
    maps: Option<Value>,
    algos: Option<Value>,
}

impl RawSpec {
    /// The spec's top-level table, and the notices of keys that no longer have an effect
    /// ([`LANES_KEY`], taken out here so that it is not one of [`spec_keys`]).
    fn parse(value: Value, source_name: &str) -> Result<(RawSpec, Vec<String>)> {
        let err = |key: &str, message: String| spec_error(source_name, key, message);
        let mut table = match value {
            Value::Object(table) => table,
            other => {
                return Err(err(
                    "<spec>",
                    format!("must be a table of keys, got {}", type_name(&other)),
                ));
            }
        };
        let mut notices = Vec::new();
        if table.remove(LANES_KEY).is_some() {
            notices.push(LANES_REMOVED.to_string());
        }
        let keys = spec_keys();
        if let Some(key) = table.keys().find(|k| !keys.contains(&k.as_str())) {
            let known: Vec<String> = keys.iter().map(|s| s.to_string()).collect();
            let hint = closest(key, known.iter())
                .map(|k| format!(" (did you mean `{k}`?)"))
                .unwrap_or_default();
            return Err(err(
                key,
                format!("unknown sweep key{hint}; a spec has {}", keys.join(", ")),
            ));
        }
        let top = serde_json::from_value(Value::Object(table))
            .map_err(|e| err("<spec>", e.to_string()))?;
        Ok((top, notices))
    }
}

/// The config every trial starts from: the `config` file's (relative to `base_dir`), or the
/// defaults.
fn base_config(
    config: Option<&Value>,
    source_name: &str,
    base_dir: Option<&Path>,
) -> Result<ExperimentConfig> {
    let err = |message: String| spec_error(source_name, "config", message);
    match config {
        // The network's inputs are left to follow each trial's observation unless set.
        None => Ok(ExperimentConfig {
            rlnn: crate::agent::RlnnConfig::following_observation(),
            ..ExperimentConfig::default()
        }),
        Some(Value::String(p)) => {
            let path = match base_dir {
                Some(dir) if Path::new(p).is_relative() => dir.join(p),
                _ => PathBuf::from(p),
            };
            // Checked whole, then taken as written (an absent rlnn.network.inputs unresolved).
            ExperimentConfig::load(&path)
                .and_then(|_| ExperimentConfig::read(&path))
                .map_err(|e| match e {
                    Error::Io { .. } => err(e.to_string()),
                    e => e,
                })
        }
        Some(other) => Err(err(format!(
            "must be a path to a config TOML file, got {}",
            type_name(other)
        ))),
    }
}

/// The top-level keys of a spec, as [`RawSpec`] declares them.
pub fn spec_keys() -> &'static [&'static str] {
    struct Probe(&'static [&'static str]);
    impl<'de> serde::Deserializer<'de> for &mut Probe {
        type Error = serde::de::value::Error;
        fn deserialize_any<V: Visitor<'de>>(
            self,
            _: V,
        ) -> std::result::Result<V::Value, Self::Error> {
            Err(serde::de::Error::custom("only structs are probed"))
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _: &'static str,
            fields: &'static [&'static str],
            _: V,
        ) -> std::result::Result<V::Value, Self::Error> {
            self.0 = fields;
            Err(serde::de::Error::custom("probed"))
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
            option unit unit_struct newtype_struct seq tuple tuple_struct map enum identifier
            ignored_any
        }
    }
    let mut probe = Probe(&[]);
    let _ = RawSpec::deserialize(&mut probe);
    probe.0
}

/// The top-level list keys (`seeds`, `maps`, `algos`): each a list of distinct items.
struct Lists<'a> {
    source_name: &'a str,
}

impl Lists<'_> {
    /// `value` as a list of items read by `item`, or `[default]` when the spec leaves the key out;
    /// `what` says what the key must be and what its items must be, for messages.
    fn parse<T: PartialEq + std::fmt::Debug>(
        &self,
        value: Option<&Value>,
        key: &str,
        default: T,
        (list, items): (&str, &str),
        item: impl Fn(&Value) -> Option<T>,
    ) -> Result<Vec<T>> {
        let err = |message: String| spec_error(self.source_name, key, message);
        let values = match value {
            None => return Ok(vec![default]),
            Some(Value::Array(values)) => values,
            Some(other) => return Err(err(format!("must be {list}, got {}", type_name(other)))),
        };
        let parsed = values
            .iter()
            .map(|v| item(v).ok_or_else(|| err(format!("must hold {items}, got {}", short(v)))))
            .collect::<Result<Vec<T>>>()?;
        if parsed.is_empty() {
            return Err(err("is an empty list; give at least one value".into()));
        }
        for (i, p) in parsed.iter().enumerate() {
            if parsed[..i].contains(p) {
                return Err(err(format!("lists {p:?} twice")));
            }
        }
        Ok(parsed)
    }
}
