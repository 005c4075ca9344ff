//! Writing fogbench's networks as ONNX: a [`graph::Graph`] builder (one call per operator,
//! weights as initializers stored once) and netcore's layers in it ([`layers`]). Each
//! network's crate writes its own forward pass with these (`cfdnet::export` for RAFT-Stereo
//! and the CFDNet students), so the ONNX form sits next to the code it mirrors.

pub mod graph;
pub mod layers;

pub use graph::{Attr, Dim, Elem, Graph, OPSET};
