//! Small ONNX graphs written by the tests themselves (no committed binary blobs).
#![allow(dead_code)]

use prost::Message;
use tract_onnx::pb::tensor_shape_proto::{Dimension, dimension};
use tract_onnx::pb::type_proto::{Tensor as TensorType, Value};
use tract_onnx::pb::{
    AttributeProto, GraphProto, ModelProto, NodeProto, OperatorSetIdProto, TensorProto,
    TensorShapeProto, TypeProto, ValueInfoProto,
};

/// A float value with symbolic sides (`N`, `H`, `W` as exporters with dynamic axes write).
pub fn dynamic(name: &str, channels: i64) -> ValueInfoProto {
    let dims = ["N", "", "H", "W"]
        .iter()
        .map(|p| Dimension {
            value: Some(if p.is_empty() {
                dimension::Value::DimValue(channels)
            } else {
                dimension::Value::DimParam((*p).to_string())
            }),
            ..Default::default()
        })
        .collect();
    ValueInfoProto {
        name: name.into(),
        r#type: Some(TypeProto {
            value: Some(Value::TensorType(TensorType {
                elem_type: 1,
                shape: Some(TensorShapeProto { dim: dims }),
            })),
            ..Default::default()
        }),
        ..Default::default()
    }
}

/// A float value of unknown shape (a graph output).
pub fn output(name: &str) -> ValueInfoProto {
    ValueInfoProto {
        name: name.into(),
        r#type: Some(TypeProto {
            value: Some(Value::TensorType(TensorType {
                elem_type: 1,
                shape: None,
            })),
            ..Default::default()
        }),
        ..Default::default()
    }
}

pub fn node(op: &str, inputs: &[&str], outputs: &[&str], attrs: Vec<AttributeProto>) -> NodeProto {
    NodeProto {
        op_type: op.into(),
        name: format!("{op}_{}", outputs.join("_")),
        input: inputs.iter().map(|s| (*s).to_string()).collect(),
        output: outputs.iter().map(|s| (*s).to_string()).collect(),
        attribute: attrs,
        ..Default::default()
    }
}

pub fn ints_attr(name: &str, v: &[i64]) -> AttributeProto {
    AttributeProto {
        name: name.into(),
        r#type: 7,
        ints: v.to_vec(),
        ..Default::default()
    }
}

pub fn int_attr(name: &str, v: i64) -> AttributeProto {
    AttributeProto {
        name: name.into(),
        r#type: 2,
        i: v,
        ..Default::default()
    }
}

/// An int64 initializer, raw little-endian.
pub fn ints(name: &str, v: &[i64]) -> TensorProto {
    TensorProto {
        name: name.into(),
        data_type: 7,
        dims: vec![v.len() as i64],
        raw_data: v.iter().flat_map(|x| x.to_le_bytes()).collect(),
        ..Default::default()
    }
}

/// A float initializer of `dims`, raw little-endian.
pub fn floats(name: &str, dims: &[i64], v: &[f32]) -> TensorProto {
    TensorProto {
        name: name.into(),
        data_type: 1,
        dims: dims.to_vec(),
        raw_data: v.iter().flat_map(|x| x.to_le_bytes()).collect(),
        ..Default::default()
    }
}

/// The model's bytes: opset 13.
pub fn model(
    nodes: Vec<NodeProto>,
    initializer: Vec<TensorProto>,
    inputs: Vec<ValueInfoProto>,
    outputs: Vec<ValueInfoProto>,
) -> Vec<u8> {
    ModelProto {
        ir_version: 8,
        opset_import: vec![OperatorSetIdProto {
            domain: String::new(),
            version: 13,
        }],
        producer_name: "fogbench tests".into(),
        graph: Some(GraphProto {
            name: "g".into(),
            node: nodes,
            initializer,
            input: inputs,
            output: outputs,
            ..Default::default()
        }),
        ..Default::default()
    }
    .encode_to_vec()
}

/// `disp` = left's red channel as the network sees it (+ 0 × right's, so both inputs are
/// used), and `half` = its 2×2 average: a first output at half resolution.
pub fn red_channel_model() -> Vec<u8> {
    model(
        vec![
            node("Slice", &["left", "s0", "s1", "ax"], &["red"], vec![]),
            node("Slice", &["right", "s0", "s1", "ax"], &["rred"], vec![]),
            node("Mul", &["rred", "zero"], &["rzero"], vec![]),
            node("Add", &["red", "rzero"], &["disp"], vec![]),
            node(
                "AveragePool",
                &["disp"],
                &["half"],
                vec![
                    ints_attr("kernel_shape", &[2, 2]),
                    ints_attr("strides", &[2, 2]),
                ],
            ),
        ],
        vec![
            ints("s0", &[0]),
            ints("s1", &[1]),
            ints("ax", &[1]),
            floats("zero", &[], &[0.0]),
        ],
        vec![dynamic("left", 3), dynamic("right", 3)],
        vec![output("half"), output("disp")],
    )
}

/// `diff` = mean over channels of (left − right), [N, 1, H, W].
pub fn difference_model() -> Vec<u8> {
    model(
        vec![
            node("Sub", &["left", "right"], &["d"], vec![]),
            node(
                "ReduceMean",
                &["d"],
                &["diff"],
                vec![ints_attr("axes", &[1]), int_attr("keepdims", 1)],
            ),
        ],
        vec![],
        vec![dynamic("left", 3), dynamic("right", 3)],
        vec![output("diff")],
    )
}

/// A float value of fixed dimensions (an export without dynamic axes).
pub fn fixed(name: &str, dims: &[i64]) -> ValueInfoProto {
    let mut v = dynamic(name, 3);
    if let Some(Value::TensorType(t)) = v.r#type.as_mut().and_then(|t| t.value.as_mut()) {
        t.shape = Some(TensorShapeProto {
            dim: dims
                .iter()
                .map(|&d| Dimension {
                    value: Some(dimension::Value::DimValue(d)),
                    ..Default::default()
                })
                .collect(),
        });
    }
    v
}
