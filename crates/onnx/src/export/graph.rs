//! An ONNX graph written node by node: every call adds one operator and returns the name of
//! its output, so a network's forward pass reads the same as its ONNX form. Weights become
//! initializers named by their module path, stored once however often the graph reads them
//! (the unrolled iterations of a recurrent network read the same weights every time).

use prost::Message;
use std::collections::HashSet;
use tract_onnx::pb::tensor_shape_proto::{Dimension, dimension};
use tract_onnx::pb::type_proto::{Tensor as TensorType, Value};
use tract_onnx::pb::{
    AttributeProto, GraphProto, ModelProto, NodeProto, OperatorSetIdProto, StringStringEntryProto,
    TensorProto, TensorShapeProto, TypeProto, ValueInfoProto,
};

/// The operator set every exported graph declares: ONNX 17 (Softmax, Squeeze, ReduceSum and
/// Slice take their axes as in opset 13 and later; onnxruntime and tract both run it).
pub const OPSET: i64 = 17;

/// The element types the graphs use (ONNX's `TensorProto.DataType`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Elem {
    /// float32
    F32 = 1,
    /// int64 (indices and shapes)
    I64 = 7,
    /// bool (comparison results)
    Bool = 9,
}

/// One side of a graph input: a fixed size or a named symbol (`--dynamic`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Dim {
    /// A fixed size.
    Fixed(usize),
    /// A size the caller chooses, named.
    Named(String),
}

/// An attribute of a node.
pub enum Attr<'a> {
    /// An integer.
    Int(&'a str, i64),
    /// A list of integers.
    Ints(&'a str, Vec<i64>),
    /// A float.
    Float(&'a str, f32),
    /// A string.
    Str(&'a str, &'a str),
}

impl Attr<'_> {
    fn proto(self) -> AttributeProto {
        let named = |name: &str, r#type: i32| AttributeProto {
            name: name.to_string(),
            r#type,
            ..Default::default()
        };
        match self {
            Attr::Int(n, v) => AttributeProto {
                i: v,
                ..named(n, 2)
            },
            Attr::Ints(n, v) => AttributeProto {
                ints: v,
                ..named(n, 7)
            },
            Attr::Float(n, v) => AttributeProto {
                f: v,
                ..named(n, 1)
            },
            Attr::Str(n, v) => AttributeProto {
                s: v.as_bytes().to_vec(),
                ..named(n, 3)
            },
        }
    }
}

/// A graph being written.
#[derive(Default)]
pub struct Graph {
    nodes: Vec<NodeProto>,
    initializers: Vec<TensorProto>,
    /// Initializer names already stored (weights by module path, constants by value).
    stored: HashSet<String>,
    inputs: Vec<ValueInfoProto>,
    outputs: Vec<ValueInfoProto>,
    next: usize,
}

fn value_info(name: &str, elem: Elem, dims: Option<&[Dim]>) -> ValueInfoProto {
    let shape = dims.map(|dims| TensorShapeProto {
        dim: dims
            .iter()
            .map(|d| Dimension {
                value: Some(match d {
                    Dim::Fixed(n) => dimension::Value::DimValue(*n as i64),
                    Dim::Named(s) => dimension::Value::DimParam(s.clone()),
                }),
                ..Default::default()
            })
            .collect(),
    });
    ValueInfoProto {
        name: name.to_string(),
        r#type: Some(TypeProto {
            value: Some(Value::TensorType(TensorType {
                elem_type: elem as i32,
                shape,
            })),
            ..Default::default()
        }),
        ..Default::default()
    }
}

impl Graph {
    /// An empty graph.
    pub fn new() -> Self {
        Graph::default()
    }

    /// Declares a float input of `dims`; returns its name.
    pub fn input(&mut self, name: &str, dims: &[Dim]) -> String {
        self.inputs.push(value_info(name, Elem::F32, Some(dims)));
        name.to_string()
    }

    /// Makes `value` the graph output `name` (float, of `dims`).
    pub fn output(&mut self, value: &str, name: &str, dims: &[Dim]) {
        self.op_named("Identity", &[value], vec![], name);
        self.outputs.push(value_info(name, Elem::F32, Some(dims)));
    }

    fn fresh(&mut self, hint: &str) -> String {
        self.next += 1;
        format!("{hint}_{}", self.next)
    }

    /// Adds `op` on `inputs` (an empty name is an omitted optional input); returns its one
    /// output.
    pub fn op(&mut self, op: &str, inputs: &[&str], attrs: Vec<Attr>) -> String {
        let out = self.fresh(op);
        self.op_named(op, inputs, attrs, &out);
        out
    }

    fn op_named(&mut self, op: &str, inputs: &[&str], attrs: Vec<Attr>, out: &str) {
        self.nodes.push(NodeProto {
            op_type: op.to_string(),
            name: format!("n{}_{op}", self.nodes.len()),
            input: inputs.iter().map(|s| (*s).to_string()).collect(),
            output: vec![out.to_string()],
            attribute: attrs.into_iter().map(Attr::proto).collect(),
            ..Default::default()
        });
    }

    /// A float initializer `name` of `dims` (stored once: a second call with the same name
    /// returns the first).
    pub fn weight(&mut self, name: &str, dims: &[usize], data: &[f32]) -> String {
        debug_assert_eq!(dims.iter().product::<usize>(), data.len(), "{name}");
        if self.stored.insert(name.to_string()) {
            self.initializers.push(TensorProto {
                name: name.to_string(),
                data_type: Elem::F32 as i32,
                dims: dims.iter().map(|&d| d as i64).collect(),
                raw_data: data.iter().flat_map(|x| x.to_le_bytes()).collect(),
                ..Default::default()
            });
        }
        name.to_string()
    }

    /// A float constant of `dims` (a scalar for `[]`), stored once per value.
    pub fn floats(&mut self, dims: &[usize], data: &[f32]) -> String {
        let bits: Vec<String> = data
            .iter()
            .map(|v| format!("{:08x}", v.to_bits()))
            .collect();
        let key = format!("const_f32_{dims:?}_{}", bits.join(""));
        let name = if key.len() <= 96 {
            key
        } else {
            format!("const_f32_{}", self.initializers.len())
        };
        self.weight(&name, dims, data)
    }

    /// A float scalar constant.
    pub fn scalar(&mut self, v: f32) -> String {
        self.floats(&[], &[v])
    }

    /// A 1-D int64 constant (shapes, axes, indices), stored once per value.
    pub fn ints(&mut self, v: &[i64]) -> String {
        let name = format!(
            "const_i64_{}",
            v.iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join("_")
        );
        if self.stored.insert(name.clone()) {
            self.initializers.push(TensorProto {
                name: name.clone(),
                data_type: Elem::I64 as i32,
                dims: vec![v.len() as i64],
                raw_data: v.iter().flat_map(|x| x.to_le_bytes()).collect(),
                ..Default::default()
            });
        }
        name
    }

    /// An int64 scalar constant.
    pub fn int(&mut self, v: i64) -> String {
        let name = format!("const_i64_scalar_{v}");
        if self.stored.insert(name.clone()) {
            self.initializers.push(TensorProto {
                name: name.clone(),
                data_type: Elem::I64 as i32,
                dims: vec![],
                raw_data: v.to_le_bytes().to_vec(),
                ..Default::default()
            });
        }
        name
    }

    /// `a + b` (broadcasting).
    pub fn add(&mut self, a: &str, b: &str) -> String {
        self.op("Add", &[a, b], vec![])
    }
    /// `a − b`.
    pub fn sub(&mut self, a: &str, b: &str) -> String {
        self.op("Sub", &[a, b], vec![])
    }
    /// `a · b`.
    pub fn mul(&mut self, a: &str, b: &str) -> String {
        self.op("Mul", &[a, b], vec![])
    }
    /// `a · s` for a float scalar `s`.
    pub fn mul_scalar(&mut self, a: &str, s: f32) -> String {
        let s = self.scalar(s);
        self.mul(a, &s)
    }
    /// `max(x, 0)`.
    pub fn relu(&mut self, x: &str) -> String {
        self.op("Relu", &[x], vec![])
    }
    /// `1 / (1 + e^−x)`.
    pub fn sigmoid(&mut self, x: &str) -> String {
        self.op("Sigmoid", &[x], vec![])
    }
    /// `tanh x`.
    pub fn tanh(&mut self, x: &str) -> String {
        self.op("Tanh", &[x], vec![])
    }
    /// `−x`.
    pub fn neg(&mut self, x: &str) -> String {
        self.op("Neg", &[x], vec![])
    }
    /// Concatenation along `axis`.
    pub fn concat(&mut self, xs: &[&str], axis: i64) -> String {
        self.op("Concat", xs, vec![Attr::Int("axis", axis)])
    }
    /// `x[start..end]` along `axis`.
    pub fn slice(&mut self, x: &str, axis: i64, start: i64, end: i64) -> String {
        let (s, e, a) = (self.ints(&[start]), self.ints(&[end]), self.ints(&[axis]));
        self.op("Slice", &[x, &s, &e, &a], vec![])
    }
    /// Axes permuted.
    pub fn transpose(&mut self, x: &str, perm: &[i64]) -> String {
        self.op("Transpose", &[x], vec![Attr::Ints("perm", perm.to_vec())])
    }
    /// Batched matrix product.
    pub fn matmul(&mut self, a: &str, b: &str) -> String {
        self.op("MatMul", &[a, b], vec![])
    }
    /// `x` reshaped to the int64 shape tensor `shape` (0 copies the input's side there, −1 is
    /// inferred).
    pub fn reshape(&mut self, x: &str, shape: &str) -> String {
        self.op("Reshape", &[x, shape], vec![])
    }
    /// `x`'s sides `start..end` as a 1-D int64 tensor.
    pub fn sides(&mut self, x: &str, start: i64, end: i64) -> String {
        self.op(
            "Shape",
            &[x],
            vec![Attr::Int("start", start), Attr::Int("end", end)],
        )
    }
    /// `x` with a unit axis inserted at each of `axes`.
    pub fn unsqueeze(&mut self, x: &str, axes: &[i64]) -> String {
        let a = self.ints(axes);
        self.op("Unsqueeze", &[x, &a], vec![])
    }
    /// `x` without its unit axes `axes`.
    pub fn squeeze(&mut self, x: &str, axes: &[i64]) -> String {
        let a = self.ints(axes);
        self.op("Squeeze", &[x, &a], vec![])
    }
    /// Sum over `axes`, the axes kept (as size 1) or dropped.
    pub fn reduce_sum(&mut self, x: &str, axes: &[i64], keep: bool) -> String {
        let a = self.ints(axes);
        self.op(
            "ReduceSum",
            &[x, &a],
            vec![Attr::Int("keepdims", i64::from(keep))],
        )
    }
    /// Mean over `axes` (opset 17: an attribute), the axes kept (as size 1) or dropped.
    pub fn reduce_mean(&mut self, x: &str, axes: &[i64], keep: bool) -> String {
        self.op(
            "ReduceMean",
            &[x],
            vec![
                Attr::Ints("axes", axes.to_vec()),
                Attr::Int("keepdims", i64::from(keep)),
            ],
        )
    }
    /// `x` (rank `rank`) padded with zeros along `axis`: `before` and `after` entries.
    pub fn pad_axis(
        &mut self,
        x: &str,
        rank: usize,
        axis: usize,
        before: i64,
        after: i64,
    ) -> String {
        let mut pads = vec![0i64; 2 * rank];
        pads[axis] = before;
        pads[rank + axis] = after;
        let p = self.ints(&pads);
        self.op("Pad", &[x, &p], vec![])
    }
    /// Softmax along `axis`, written out as `exp(x − max) / Σ`: a Softmax over an inner axis
    /// is slow in some runtimes (tract: 0.9 s of a 6 s KITTI-size run of the CFDNet student).
    pub fn softmax(&mut self, x: &str, axis: i64) -> String {
        let top = self.op(
            "ReduceMax",
            &[x],
            vec![Attr::Ints("axes", vec![axis]), Attr::Int("keepdims", 1)],
        );
        let e = self.sub(x, &top);
        let e = self.op("Exp", &[&e], vec![]);
        let total = self.reduce_sum(&e, &[axis], true);
        self.op("Div", &[&e, &total], vec![])
    }
    /// `x` converted to `to`.
    pub fn cast(&mut self, x: &str, to: Elem) -> String {
        self.op("Cast", &[x], vec![Attr::Int("to", to as i64)])
    }

    /// The model's bytes: the graph, its operator set and `metadata` (key, value) pairs.
    pub fn finish(self, name: &str, metadata: &[(&str, String)]) -> Vec<u8> {
        ModelProto {
            ir_version: 8,
            opset_import: vec![OperatorSetIdProto {
                domain: String::new(),
                version: OPSET,
            }],
            producer_name: "fogbench".into(),
            producer_version: env!("CARGO_PKG_VERSION").into(),
            metadata_props: metadata
                .iter()
                .map(|(k, v)| StringStringEntryProto {
                    key: (*k).to_string(),
                    value: v.clone(),
                })
                .collect(),
            graph: Some(GraphProto {
                name: name.to_string(),
                node: self.nodes,
                initializer: self.initializers,
                input: self.inputs,
                output: self.outputs,
                ..Default::default()
            }),
            ..Default::default()
        }
        .encode_to_vec()
    }
}
