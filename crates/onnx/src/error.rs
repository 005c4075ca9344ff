//! What can go wrong with an ONNX model, each naming the file.

use std::path::PathBuf;

/// Why an ONNX model could not be opened or run.
#[derive(Debug, thiserror::Error)]
pub enum OnnxError {
    /// The file could not be read.
    #[error("{path}: cannot read: {source}")]
    Read {
        /// The model file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The bytes are not an ONNX model (truncated, not protobuf, no graph).
    #[error("{path}: not an ONNX model: {reason}")]
    Decode {
        /// The model file.
        path: PathBuf,
        /// What the decoder said.
        reason: String,
    },
    /// The model is refused before it runs: it could escape its folder or exhaust memory, or
    /// it uses what the runtime does not have.
    #[error("{path}: refused: {reason}")]
    Refused {
        /// The model file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The model's inputs or outputs are not those of a stereo network as the spec describes.
    #[error("{path}: {reason}")]
    Interface {
        /// The model file.
        path: PathBuf,
        /// What was expected and what the file declares.
        reason: String,
    },
    /// The runtime failed to prepare or run the model.
    #[error("{path}: {stage}: {reason}")]
    Runtime {
        /// The model file.
        path: PathBuf,
        /// What it was doing (loading, preparing W×H, running).
        stage: String,
        /// The runtime's error, with its causes.
        reason: String,
    },
    /// A network could not be written as ONNX.
    #[error("export: {reason}")]
    Export {
        /// What could not be written, and why.
        reason: String,
    },
}
