//! The swept parameters of a spec: each dotted key checked against the config's real keys and
//! types, each list or distribution checked value by value.

use serde_json::Value;

use super::SweepSpec;
use super::axis::{Axis, DISTRIBUTIONS, is_distribution};
use super::keys::{closest, number, set, short, spec_error, type_name};
use crate::experiment::ExperimentConfig;
use crate::{Error, Result};

impl SweepSpec {
    pub(super) fn check_key(&self, at: &str, key: &str) -> Result<()> {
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

    pub(super) fn check_value(&self, at: &str, key: &str, value: &Value) -> Result<()> {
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

    pub(super) fn parse_params(
        &mut self,
        table: &serde_json::Map<String, Value>,
        prefix: &str,
    ) -> Result<()> {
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
}
