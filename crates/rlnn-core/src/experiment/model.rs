//! Trained models as safetensors files that numpy and torch load directly.
//!
//! Layout (all tensors little-endian `F32`, row-major):
//! - RLNN Q-network (kind `qnetwork`): `w1 [hidden, inputs]`, `b1 [hidden]`,
//!   `w2 [outputs, hidden]`, `b2 [outputs]`; `Q(x) = w2 @ sigmoid(w1 @ x + b1) + b2`.
//! - Tabular Q-table (kind `qtable`): `q_table [states, actions]` and `bin_edges
//!   [bins - 1]`; a reading `r` falls in bin `#(edges <= r)`, and the state index is the
//!   readings' bins as base-`bins` digits, sensor 0 most significant.
//!
//! The header metadata has one entry, `rlnn`: a JSON object with `kind`, `format_version`,
//! `hidden_activation` and `actions` (the action names in output order).

use std::collections::HashMap;
use std::path::Path;

use safetensors::tensor::{Dtype, SafeTensors, TensorView};

use super::learner::Learner;
use crate::agent::{RlnnAgent, RlnnConfig, TabularAgent, TabularConfig};
use crate::env::{Action, EnvConfig};
use crate::nn::{Mlp, MlpShape};
use crate::{Error, Real, Result};

/// Version of the tensor layout above.
pub const MODEL_FORMAT_VERSION: &str = "1";

fn to_bytes(values: &[Real]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// The header metadata: one key, `rlnn`, holding a JSON object with sorted keys. (One key
/// because safetensors writes its metadata map in hash order: several keys would make the file
/// bytes differ from run to run.)
fn metadata(kind: &str) -> HashMap<String, String> {
    let actions: Vec<&str> = Action::ALL.iter().map(|a| a.name()).collect();
    let info = serde_json::json!({
        "kind": kind,
        "format_version": MODEL_FORMAT_VERSION,
        "hidden_activation": "sigmoid",
        "actions": actions,
    });
    HashMap::from([(METADATA_KEY.to_string(), info.to_string())])
}

/// The metadata key of rlnn model files.
pub const METADATA_KEY: &str = "rlnn";

/// A named tensor: name, shape, little-endian bytes.
type NamedTensor = (&'static str, Vec<usize>, Vec<u8>);
/// Tensors by name: shape and values.
type TensorMap = HashMap<String, (Vec<usize>, Vec<Real>)>;

/// The learner's model as safetensors bytes.
pub fn model_bytes(learner: &Learner) -> Vec<u8> {
    let (tensors, kind): (Vec<NamedTensor>, &str) = match learner {
        Learner::Rlnn(agent) => {
            let net = agent.network();
            let s = net.shape();
            let p = net.to_row_major();
            (
                vec![
                    ("w1", vec![s.hidden, s.inputs], to_bytes(&p.w1)),
                    ("b1", vec![s.hidden], to_bytes(&p.b1)),
                    ("w2", vec![s.outputs, s.hidden], to_bytes(&p.w2)),
                    ("b2", vec![s.outputs], to_bytes(&p.b2)),
                ],
                "qnetwork",
            )
        }
        Learner::Tabular(agent) => {
            let (states, actions) = agent.table_shape();
            (
                vec![
                    ("q_table", vec![states, actions], to_bytes(agent.q_table())),
                    (
                        "bin_edges",
                        vec![agent.bin_edges().len()],
                        to_bytes(agent.bin_edges()),
                    ),
                ],
                "qtable",
            )
        }
    };
    let views: Vec<(&str, TensorView<'_>)> = tensors
        .iter()
        .map(|(name, shape, data)| {
            (
                *name,
                TensorView::new(Dtype::F32, shape.clone(), data).expect("sizes match"),
            )
        })
        .collect();
    safetensors::serialize(views, Some(metadata(kind))).expect("small tensors always serialise")
}

/// A loaded model file: which kind, and its tensors.
fn read_tensors(bytes: &[u8], path: &Path) -> Result<(String, TensorMap)> {
    let bad = |m: String| Error::bad_file(path, m);
    let (_, meta) = SafeTensors::read_metadata(bytes)
        .map_err(|e| bad(format!("not a safetensors model file ({e})")))?;
    let kind = meta
        .metadata()
        .as_ref()
        .and_then(|m| m.get(METADATA_KEY))
        .and_then(|info| serde_json::from_str::<serde_json::Value>(info).ok())
        .and_then(|info| info.get("kind").and_then(|k| k.as_str()).map(str::to_string))
        .ok_or_else(|| {
            bad("a safetensors file, but not an rlnn model (no `rlnn` entry with a `kind` in its metadata)".into())
        })?;
    let st = SafeTensors::deserialize(bytes)
        .map_err(|e| bad(format!("corrupted safetensors file ({e})")))?;
    let mut tensors = HashMap::new();
    for (name, view) in st.iter() {
        if view.dtype() != Dtype::F32 {
            return Err(bad(format!(
                "tensor `{name}` is {:?}, expected F32",
                view.dtype()
            )));
        }
        let values = view
            .data()
            .chunks_exact(4)
            .map(|c| Real::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        tensors.insert(name.to_string(), (view.shape().to_vec(), values));
    }
    Ok((kind, tensors))
}

/// Load a model file into a learner built from `rlnn` / `tabular` settings (the run's config),
/// checking every tensor's shape against them.
pub fn load_model(
    path: &Path,
    rlnn: &RlnnConfig,
    tabular: &TabularConfig,
    inputs: usize,
) -> Result<Learner> {
    let bytes = crate::input::read_binary(path)?;
    let (kind, tensors) = read_tensors(&bytes, path)?;
    learner_of(path, &kind, &tensors, rlnn, tabular, inputs)
}

/// Load a model file without its run's config: the readings it takes are inferred from its
/// tensors' shapes, the settings a file does not hold take their defaults.
pub fn load_model_file(path: &Path) -> Result<Learner> {
    let bytes = crate::input::read_binary(path)?;
    let (kind, tensors) = read_tensors(&bytes, path)?;
    // A file whose shapes say nothing is refused by `learner_of`, naming the tensor at fault
    // against the default sensor count.
    let inputs = inputs_of(&tensors).unwrap_or_else(|| EnvConfig::default().observation_len());
    let mut rlnn = RlnnConfig::default();
    rlnn.network.outputs = outputs_of(&tensors).unwrap_or(rlnn.network.outputs);
    learner_of(
        path,
        &kind,
        &tensors,
        &rlnn,
        &TabularConfig::default(),
        inputs,
    )
}

/// The actions a model's tensors score: `w2`'s rows, or `q_table`'s columns; `None` if the
/// shapes do not say.
fn outputs_of(tensors: &TensorMap) -> Option<usize> {
    let (shape, _) = tensors.get("w2").or_else(|| tensors.get("q_table"))?;
    match (tensors.contains_key("w2"), shape.as_slice()) {
        (true, [rows, _]) => Some(*rows),
        (false, [_, cols]) => Some(*cols),
        _ => None,
    }
}

/// The readings a model's tensors take: `w1`'s columns, or the `n` with `bins^n` rows of
/// `q_table`; `None` if the shapes do not say.
fn inputs_of(tensors: &TensorMap) -> Option<usize> {
    if let Some((w1, _)) = tensors.get("w1") {
        return (w1.len() == 2).then(|| w1[1]);
    }
    let states = *tensors.get("q_table")?.0.first()?;
    let bins = tensors.get("bin_edges")?.0.first()? + 1;
    let (mut inputs, mut n) = (0, 1usize);
    while n < states && bins > 1 {
        n = n.checked_mul(bins)?;
        inputs += 1;
    }
    (n == states && inputs > 0).then_some(inputs)
}

/// The learner of a model file's `kind` and `tensors`, built from the given settings.
fn learner_of(
    path: &Path,
    kind: &str,
    tensors: &TensorMap,
    rlnn: &RlnnConfig,
    tabular: &TabularConfig,
    inputs: usize,
) -> Result<Learner> {
    // A validated config's network has one output per action, whichever the learner.
    let actions = rlnn.network.outputs;
    let get = |name: &str| {
        tensors
            .get(name)
            .ok_or_else(|| Error::bad_file(path, format!("tensor `{name}` is missing")))
    };
    match kind {
        "qnetwork" => {
            let (w1s, w1) = get("w1")?;
            let (_, b1) = get("b1")?;
            let (w2s, w2) = get("w2")?;
            let (_, b2) = get("b2")?;
            if w1s.len() != 2 || w2s.len() != 2 {
                return Err(Error::bad_file(path, "w1 and w2 must be matrices"));
            }
            let shape = MlpShape {
                inputs: w1s[1],
                hidden: w1s[0],
                outputs: w2s[0],
            };
            if shape.inputs != inputs || shape.outputs != actions {
                return Err(Error::bad_file(
                    path,
                    format!(
                        "the network is {}-{}-{}, but the env has {inputs} sensors and {actions} actions",
                        shape.inputs, shape.hidden, shape.outputs,
                    ),
                ));
            }
            let net = Mlp::from_row_major(shape, w1, b1, w2, b2)
                .map_err(|e| Error::bad_file(path, e.to_string()))?;
            let config = RlnnConfig {
                network: shape,
                ..rlnn.clone()
            };
            let mut agent = RlnnAgent::new(config, 0)?;
            agent.set_network(net)?;
            Ok(Learner::Rlnn(agent))
        }
        "qtable" => {
            let (qs, table) = get("q_table")?;
            let (_, edges) = get("bin_edges")?;
            let config = TabularConfig {
                bins: edges.len() + 1,
                bin_edges: Some(edges.clone()),
                ..tabular.clone()
            };
            let mut agent = TabularAgent::new(config, inputs, actions, 0)
                .map_err(|e| Error::bad_file(path, e.to_string()))?;
            if qs.as_slice() != [agent.table_shape().0, agent.table_shape().1] {
                return Err(Error::bad_file(
                    path,
                    format!(
                        "q_table has shape {qs:?}, expected {:?} for {inputs} sensors",
                        agent.table_shape()
                    ),
                ));
            }
            agent.set_q_table(table.clone())?;
            Ok(Learner::Tabular(agent))
        }
        other => Err(Error::bad_file(
            path,
            format!("unknown model kind `{other}` (expected qnetwork or qtable)"),
        )),
    }
}
