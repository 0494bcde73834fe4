//! Every config error names a key that `rlnn config` prints, the fields' doc comments document
//! exactly the config's keys and are what `rlnn config` prints above each, and the overrides of the CLI and `rlnn.train` are resolved the one way.

use std::collections::BTreeSet;

use rlnn_core::Error;
use rlnn_core::agent::{RlnnAgent, TabularAgent};
use rlnn_core::env::Action;
use rlnn_core::experiment::{
    Algo, ExperimentConfig, OPTIONAL_KEYS, Overrides, ValidConfig, key_doc, key_docs,
};
use rlnn_core::nn::Optimizer;
use serde_json::{Value, json};

/// Every key and table that `rlnn config` prints, dotted (commented-out optional keys too).
fn printed_keys() -> BTreeSet<String> {
    let mut keys = BTreeSet::new();
    let mut table = String::new();
    for line in ExperimentConfig::default_toml_commented().lines() {
        if let Some(name) = line.strip_prefix('[') {
            table = name.trim_end_matches(']').to_string();
            keys.insert(table.clone());
            continue;
        }
        let line = line.strip_prefix("# ").unwrap_or(line);
        let Some((key, _)) = line.split_once(" = ") else {
            continue;
        };
        if key.is_empty() || !key.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            continue; // a doc line that happens to hold " = "
        }
        keys.insert(if table.is_empty() {
            key.to_string()
        } else {
            format!("{table}.{key}")
        });
    }
    keys
}

/// Every leaf of `value` with its dotted path.
fn leaves(value: &Value, path: &str, out: &mut Vec<(String, Value)>) {
    match value {
        Value::Object(map) => {
            for (k, v) in map {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                leaves(v, &p, out);
            }
        }
        _ => out.push((path.to_string(), value.clone())),
    }
}

/// Values likely to be out of range for a leaf like `value`.
fn bad_values(value: &Value) -> Vec<Value> {
    match value {
        Value::Number(n) if n.is_u64() => [0u64, 1, 2, 7, 9, 70_000, 1 << 40]
            .into_iter()
            .map(Value::from)
            .collect(),
        Value::Number(_) => [0.0, -1.0, 0.5, 1.0, 1.5, 1e-30, 1e9, 1e39, -1e39]
            .into_iter()
            .map(Value::from)
            .collect(),
        Value::Bool(b) => vec![Value::Bool(!b)],
        Value::Array(items) => {
            let mut out = vec![
                json!([]),
                json!([0.5]),
                json!([0.7, 0.3]),
                json!([1.5, 2.5]),
            ];
            if let Some(first) = items.first() {
                for bad in bad_values(first) {
                    let mut v = items.clone();
                    v[0] = bad;
                    out.push(Value::Array(v));
                }
            }
            out
        }
        Value::Null => vec![json!([0.5]), json!([0.7, 0.3]), json!([1.5])],
        _ => Vec::new(),
    }
}

fn set(root: &mut Value, path: &str, value: Value) {
    let mut at = root;
    let parts: Vec<&str> = path.split('.').collect();
    for p in &parts[..parts.len() - 1] {
        at = at.get_mut(*p).expect("a path of the config");
    }
    at[parts[parts.len() - 1]] = value;
}

fn config_key(e: &Error) -> Option<String> {
    match e {
        Error::InvalidConfig { key, .. } => Some(key.clone()),
        _ => None,
    }
}

#[test]
fn every_validation_error_names_a_key_that_rlnn_config_prints() {
    let printed = printed_keys();
    let mut provoked = BTreeSet::new();
    let mut failures = 0;
    for base in [
        json!({}),
        json!({"algo": "tabular"}),
        json!({"random_map_each_epoch": true}),
    ] {
        let mut root = serde_json::to_value(ExperimentConfig::default()).unwrap();
        for (k, v) in base.as_object().unwrap() {
            root[k] = v.clone();
        }
        let mut all = Vec::new();
        leaves(&root, "", &mut all);
        for (path, value) in all {
            for bad in bad_values(&value) {
                let mut edited = root.clone();
                set(&mut edited, &path, bad.clone());
                let Ok(config) = serde_json::from_value::<ExperimentConfig>(edited) else {
                    continue; // a schema error (a wrong type), not a validation one
                };
                let mut errors = Vec::new();
                if let Err(e) = ValidConfig::new(config.clone()) {
                    errors.push(e);
                }
                // The learners' and the optimiser's own checks name the same tables (their
                // other errors, such as a replay buffer too large to allocate, are no checks of
                // a key).
                let sensors = config.env.sensors.angles_deg.len().max(1);
                errors.extend(
                    [
                        RlnnAgent::new(config.rlnn.clone(), 0).err(),
                        Optimizer::new(config.rlnn.optimizer.clone()).err(),
                        TabularAgent::new(config.tabular.clone(), sensors, Action::COUNT, 0).err(),
                    ]
                    .into_iter()
                    .flatten()
                    .filter(|e| config_key(e).is_some()),
                );
                for e in errors {
                    let key = config_key(&e).unwrap_or_else(|| {
                        panic!("{path} = {bad}: not a config error naming a key: {e}")
                    });
                    assert!(
                        printed.contains(&key),
                        "{path} = {bad}: the error names `{key}`, which rlnn config does not print: {e}"
                    );
                    assert!(e.to_string().contains(&key), "{e}");
                    provoked.insert(key);
                    failures += 1;
                }
            }
        }
    }
    // Not a vacuous pass: most of the config's checks were driven.
    assert!(
        provoked.len() >= 35 && failures >= 100,
        "only {} keys ({failures} errors) provoked: {provoked:?}",
        provoked.len()
    );
}

#[test]
fn field_docs_document_exactly_the_printed_keys() {
    let printed = printed_keys();
    let documented: BTreeSet<String> = key_docs().into_iter().map(|(k, _)| k).collect();
    let undocumented: Vec<_> = printed.difference(&documented).collect();
    assert!(
        undocumented.is_empty(),
        "keys whose field has no doc comment: {undocumented:?}"
    );
    let unknown: Vec<_> = documented.difference(&printed).collect();
    assert!(
        unknown.is_empty(),
        "documented fields that are no key: {unknown:?}"
    );
    let optional: BTreeSet<String> = OPTIONAL_KEYS.iter().map(|(k, _)| k.to_string()).collect();
    assert!(optional.is_subset(&printed), "{optional:?}");
    // Not vacuous: every table and leaf of the config, the optional keys among them.
    assert!(printed.len() >= 80, "{}", printed.len());
}

#[test]
fn rlnn_config_prints_each_keys_field_doc_right_above_it() {
    let text = ExperimentConfig::default_toml_commented();
    let lines: Vec<&str> = text.lines().collect();
    let mut table = String::new();
    let mut checked = 0;
    for (i, line) in lines.iter().enumerate() {
        let name = if let Some(t) = line.strip_prefix('[') {
            table = t.trim_end_matches(']').to_string();
            table.clone()
        } else {
            let Some((key, _)) = line.strip_prefix("# ").unwrap_or(line).split_once(" = ") else {
                continue;
            };
            if key.is_empty() || !key.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
                continue;
            }
            if table.is_empty() {
                key.to_string()
            } else {
                format!("{table}.{key}")
            }
        };
        let doc = key_doc(&name).unwrap_or_else(|| panic!("{name} has no doc"));
        assert_eq!(lines[i - 1], format!("# {doc}"), "above {name}");
        checked += 1;
    }
    assert!(checked >= 80, "{checked}");
    // The doc is the field's doc comment's first paragraph, lines joined: a long one and a
    // table's, as written in rlnn.rs and config.rs.
    assert_eq!(
        key_doc("rlnn.collision_share"),
        Some(
            "Least share of collisions in every batch, in [0, 1): when the replay buffer holds \
             fewer, the shortfall is drawn from the collision memory; 0: the buffer alone."
        )
    );
    assert_eq!(key_doc("rlnn"), Some("The RLNN learner [3.1, 3.3]."));
}

#[test]
fn overrides_replace_their_keys_and_validate_once() {
    let file = ExperimentConfig {
        epochs: 0, // invalid in the file, fixed by the override
        ..ExperimentConfig::default()
    };
    let over = Overrides {
        epochs: Some(3),
        algo: Some(Algo::Tabular),
        seed: Some(7),
        ..Overrides::default()
    };
    let c = over.apply(file.clone(), Some("f.toml")).unwrap();
    assert_eq!((c.epochs, c.algo, c.seed), (3, Algo::Tabular, 7));
    assert_eq!(c.map, "paper", "keys not overridden keep the file's value");

    // A bad override is named as given, without the file; a bad key of the file names it.
    let err = Overrides {
        steps_per_epoch: Some(0),
        epochs: Some(1),
        ..Overrides::default()
    }
    .apply(file.clone(), Some("f.toml"))
    .unwrap_err()
    .to_string();
    assert_eq!(err, "invalid config: steps_per_epoch: must be at least 1");
    let err = Overrides::default()
        .apply(file, Some("f.toml"))
        .unwrap_err()
        .to_string();
    assert_eq!(err, "f.toml: invalid config: epochs: must be at least 1");
}

#[test]
fn algo_names_parse_and_others_name_the_key() {
    for algo in Algo::ALL {
        assert_eq!(algo.name().parse::<Algo>().unwrap(), algo);
    }
    let err = "dqn".parse::<Algo>().unwrap_err();
    assert_eq!(config_key(&err).as_deref(), Some("algo"), "{err}");
}
