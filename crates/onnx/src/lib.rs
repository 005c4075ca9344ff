//! Stereo networks exported to ONNX, run in-process on the CPU: the `onnx:MODEL.onnx` model.
//!
//! A user's own network (PyTorch's `torch.onnx.export`, any exporter) enters a benchmark
//! through this crate: [`check`] reads the file and refuses what could execute code, escape the
//! file's folder or exhaust memory (a truncated file, an unknown operator, a tensor declared
//! larger than its data or than memory, external data outside the model's folder) before the
//! runtime sees it; [`matcher`] runs it with the input conventions exports use (two NCHW float
//! inputs in 0–255 or 0–1, optionally ImageNet-normalised, padded to a multiple of 32; the
//! output a disparity or a negative horizontal flow). The runtime is `tract` (pure Rust:
//! nothing is downloaded at build time, and it runs wherever fogbench builds).
//!
//! The other way, [`export`] writes ONNX graphs (a builder, netcore's layers in it) for the
//! network crates, which write their own forward passes with it (`cfdnet::export`).
//!
//! It is not a general ONNX runtime (one stereo pair in, one disparity map out), nor a tracer:
//! nothing here knows a network's architecture.

pub mod check;
pub mod error;
pub mod export;
pub mod matcher;

pub use error::OnnxError;
pub use matcher::{InputRange, ONNX_OUTPUT, OnnxMatcher, OnnxOptions, OutputKind};
