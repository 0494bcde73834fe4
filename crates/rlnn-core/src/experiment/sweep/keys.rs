//! Dotted config keys over the config as JSON: flatten, get, set (tables merged), and the
//! helpers that name a bad key or value in a message ("did you mean", the value shortened).

use std::collections::BTreeMap;

use serde_json::Value;

use crate::Error;
use crate::experiment::ExperimentConfig;

pub(super) fn spec_error(
    source_name: &str,
    key: impl Into<String>,
    message: impl Into<String>,
) -> Error {
    Error::InvalidSweep {
        source_name: source_name.to_string(),
        key: key.into(),
        message: message.into(),
    }
}

/// The config as JSON, through JSON text so every `f32` reads back as its shortest form (0.95,
/// not 0.949999988079071).
pub(super) fn config_json(config: &ExperimentConfig) -> Value {
    let text = serde_json::to_string(config).expect("the config always serialises");
    serde_json::from_str(&text).expect("and parses back")
}

/// Every leaf key of a config JSON (tables recursed, arrays are values), with its value.
pub(super) fn flatten(value: &Value, prefix: &str, out: &mut BTreeMap<String, Value>) {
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

pub(super) fn get<'a>(value: &'a Value, key: &str) -> Option<&'a Value> {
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
pub(super) fn set(value: &mut Value, key: &str, new: &Value) {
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

pub(super) fn short(value: &Value) -> String {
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

pub(super) fn closest<'a>(
    key: &str,
    known: impl Iterator<Item = &'a String>,
) -> Option<&'a String> {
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

pub(super) fn type_name(value: &Value) -> &'static str {
    match value {
        Value::Null => "nothing",
        Value::Bool(_) => "a bool",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "a list",
        Value::Object(_) => "a table",
    }
}

pub(super) fn number(value: &Value) -> Option<f64> {
    value.as_f64().filter(|x| x.is_finite())
}
