//! The Q-network as an ONNX model, for robots that run onnxruntime rather than rlnn.
//!
//! The graph is `q = Gemm(Sigmoid(Gemm(obs, w1, b1, transB=1)), w2, b2, transB=1)` at opset 13:
//! input `obs` float32 `[batch, inputs]`, output `q` float32 `[batch, outputs]`, the weights as
//! initializers in the model files' layout (`w1 [hidden, inputs]`, `w2 [outputs, hidden]`). The
//! messages below are the few of `onnx.proto3` this graph needs, with that file's field numbers,
//! encoded by prost.

use prost::Message;

use super::learner::Learner;
use crate::nn::Mlp;
use crate::{Error, Result};

/// The ONNX operator set the graph is written for (Gemm and Sigmoid are unchanged since 13).
pub const ONNX_OPSET: i64 = 13;
/// The IR version of opset 13.
const IR_VERSION: i64 = 7;
/// `TensorProto.DataType.FLOAT`.
const FLOAT: i32 = 1;
/// `AttributeProto.AttributeType.INT`.
const ATTRIBUTE_INT: i32 = 2;

#[derive(Clone, PartialEq, Message)]
struct ModelProto {
    #[prost(int64, tag = "1")]
    ir_version: i64,
    #[prost(string, tag = "2")]
    producer_name: String,
    #[prost(string, tag = "3")]
    producer_version: String,
    #[prost(string, tag = "6")]
    doc_string: String,
    #[prost(message, optional, tag = "7")]
    graph: Option<GraphProto>,
    #[prost(message, repeated, tag = "8")]
    opset_import: Vec<OperatorSetIdProto>,
}

#[derive(Clone, PartialEq, Message)]
struct OperatorSetIdProto {
    #[prost(string, tag = "1")]
    domain: String,
    #[prost(int64, tag = "2")]
    version: i64,
}

#[derive(Clone, PartialEq, Message)]
struct GraphProto {
    #[prost(message, repeated, tag = "1")]
    node: Vec<NodeProto>,
    #[prost(string, tag = "2")]
    name: String,
    #[prost(message, repeated, tag = "5")]
    initializer: Vec<TensorProto>,
    #[prost(message, repeated, tag = "11")]
    input: Vec<ValueInfoProto>,
    #[prost(message, repeated, tag = "12")]
    output: Vec<ValueInfoProto>,
}

#[derive(Clone, PartialEq, Message)]
struct NodeProto {
    #[prost(string, repeated, tag = "1")]
    input: Vec<String>,
    #[prost(string, repeated, tag = "2")]
    output: Vec<String>,
    #[prost(string, tag = "3")]
    name: String,
    #[prost(string, tag = "4")]
    op_type: String,
    #[prost(message, repeated, tag = "5")]
    attribute: Vec<AttributeProto>,
}

#[derive(Clone, PartialEq, Message)]
struct AttributeProto {
    #[prost(string, tag = "1")]
    name: String,
    #[prost(int64, tag = "3")]
    i: i64,
    #[prost(int32, tag = "20")]
    r#type: i32,
}

#[derive(Clone, PartialEq, Message)]
struct TensorProto {
    #[prost(int64, repeated, tag = "1")]
    dims: Vec<i64>,
    #[prost(int32, tag = "2")]
    data_type: i32,
    #[prost(float, repeated, tag = "4")]
    float_data: Vec<f32>,
    #[prost(string, tag = "8")]
    name: String,
}

#[derive(Clone, PartialEq, Message)]
struct ValueInfoProto {
    #[prost(string, tag = "1")]
    name: String,
    #[prost(message, optional, tag = "2")]
    r#type: Option<TypeProto>,
}

#[derive(Clone, PartialEq, Message)]
struct TypeProto {
    #[prost(message, optional, tag = "1")]
    tensor_type: Option<TensorTypeProto>,
}

#[derive(Clone, PartialEq, Message)]
struct TensorTypeProto {
    #[prost(int32, tag = "1")]
    elem_type: i32,
    #[prost(message, optional, tag = "2")]
    shape: Option<TensorShapeProto>,
}

#[derive(Clone, PartialEq, Message)]
struct TensorShapeProto {
    #[prost(message, repeated, tag = "1")]
    dim: Vec<Dimension>,
}

#[derive(Clone, PartialEq, Message)]
struct Dimension {
    #[prost(int64, optional, tag = "1")]
    dim_value: Option<i64>,
    #[prost(string, optional, tag = "2")]
    dim_param: Option<String>,
}

/// A float32 `[batch, width]` graph input or output named `name`.
fn batch_of(name: &str, width: usize) -> ValueInfoProto {
    ValueInfoProto {
        name: name.into(),
        r#type: Some(TypeProto {
            tensor_type: Some(TensorTypeProto {
                elem_type: FLOAT,
                shape: Some(TensorShapeProto {
                    dim: vec![
                        Dimension {
                            dim_value: None,
                            dim_param: Some("batch".into()),
                        },
                        Dimension {
                            dim_value: Some(width as i64),
                            dim_param: None,
                        },
                    ],
                }),
            }),
        }),
    }
}

fn tensor(name: &str, dims: &[usize], values: Vec<f32>) -> TensorProto {
    TensorProto {
        dims: dims.iter().map(|&d| d as i64).collect(),
        data_type: FLOAT,
        float_data: values,
        name: name.into(),
    }
}

/// `Gemm(a, b, c)` with `b` transposed: `a @ b^T + c`.
fn gemm(name: &str, inputs: [&str; 3], output: &str) -> NodeProto {
    NodeProto {
        input: inputs.iter().map(|s| s.to_string()).collect(),
        output: vec![output.into()],
        name: name.into(),
        op_type: "Gemm".into(),
        attribute: vec![AttributeProto {
            name: "transB".into(),
            i: 1,
            r#type: ATTRIBUTE_INT,
        }],
    }
}

/// The ONNX model of the network `net` (see the module's doc).
pub fn network_onnx_bytes(net: &Mlp) -> Vec<u8> {
    let s = net.shape();
    let p = net.to_row_major();
    let graph = GraphProto {
        node: vec![
            gemm("layer1", ["obs", "w1", "b1"], "z1"),
            NodeProto {
                input: vec!["z1".into()],
                output: vec!["h".into()],
                name: "sigmoid".into(),
                op_type: "Sigmoid".into(),
                attribute: Vec::new(),
            },
            gemm("layer2", ["h", "w2", "b2"], "q"),
        ],
        name: "rlnn_qnetwork".into(),
        initializer: vec![
            tensor("w1", &[s.hidden, s.inputs], p.w1),
            tensor("b1", &[s.hidden], p.b1),
            tensor("w2", &[s.outputs, s.hidden], p.w2),
            tensor("b2", &[s.outputs], p.b2),
        ],
        input: vec![batch_of("obs", s.inputs)],
        output: vec![batch_of("q", s.outputs)],
    };
    ModelProto {
        ir_version: IR_VERSION,
        producer_name: "rlnn".into(),
        producer_version: env!("CARGO_PKG_VERSION").into(),
        doc_string: "Q-values of the rlnn obstacle-avoidance network: q = w2 @ sigmoid(w1 @ obs + b1) + b2, one row per observation (readings in [0, 1]).".into(),
        graph: Some(graph),
        opset_import: vec![OperatorSetIdProto {
            domain: String::new(),
            version: ONNX_OPSET,
        }],
    }
    .encode_to_vec()
}

/// Why a Q-table has no ONNX form, and what serves instead.
pub(crate) const NO_TABLE_ONNX: &str = "a Q-table has no network to export as ONNX; its model.safetensors (q_table and bin_edges) is its portable form";

/// The ONNX model of a trained learner's network; a Q-table is refused, pointing to its
/// safetensors file.
pub fn onnx_bytes(learner: &Learner) -> Result<Vec<u8>> {
    match learner {
        Learner::Rlnn(agent) => Ok(network_onnx_bytes(agent.network())),
        Learner::Tabular(_) => Err(Error::InvalidArgument(NO_TABLE_ONNX.into())),
    }
}
