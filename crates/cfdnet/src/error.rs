//! The crate's one error type: what went wrong and where.

use std::path::PathBuf;

/// What can fail when loading, training or running CFDNet; file errors name the file.
#[derive(Debug, thiserror::Error)]
pub enum CfdError {
    /// A weight file (PyTorch `.pth` or a fogbench checkpoint) that cannot be used.
    #[error("{}: {reason}", path.display())]
    Weights {
        /// The weight file.
        path: PathBuf,
        /// What is wrong with it (missing or misshapen keys, unreadable metadata, newer format,
        /// a student where a teacher is needed).
        reason: String,
    },
    /// A network or training configuration that cannot be built.
    #[error("config: {0}")]
    Config(String),
    /// A network configuration the network cannot build (the field at fault and why).
    #[error("config: {0}")]
    InvalidConfig(#[source] netcore::ConfigError),
    /// A `stage` that names no trainable stage.
    #[error(
        "stage = {stage:?} (known: raft-stereo, {})",
        crate::student::STAGES.join(", ")
    )]
    UnknownStage {
        /// The value as written in the config.
        stage: String,
    },
    /// A network configuration that cannot be turned into JSON to merge `[model]` keys into.
    #[error("config: {0}")]
    ConfigJson(#[source] serde_json::Error),
    /// `[model]` keys whose values do not fit the network's fields.
    #[error("config: model: {0}")]
    ModelKeys(#[source] serde_json::Error),
    /// An official RAFT-Stereo `.pth` whose network cannot be told from its keys and shapes.
    #[error("{}: {source}", path.display())]
    Detect {
        /// The `.pth` file.
        path: PathBuf,
        /// The missing key, the unexpected shape, or why the detected configuration fails.
        #[source]
        source: DetectError,
    },
    /// A training config file that does not parse or names an unknown key.
    #[error("{}: {reason}", path.display())]
    ConfigFile {
        /// The training config file.
        path: PathBuf,
        /// The parse error, or the key at fault and why.
        reason: String,
    },
    /// Data a network cannot use (a validation pair it cannot predict).
    #[error("data: {0}")]
    Data(String),
    /// A network that could not be written as ONNX (`weights` names the file it came from).
    #[error("{}: {source}", weights.display())]
    Export {
        /// The weights being exported.
        weights: PathBuf,
        /// What could not be written.
        #[source]
        source: onnx::OnnxError,
    },
    /// A file that cannot be opened or read (the error names it).
    #[error(transparent)]
    Io(#[from] stereo_io::IoError),
    /// A `.cfd` that cannot be written or read, or a `.pth` that cannot be read (container,
    /// checksum, pickle, tensors, stored configuration).
    #[error(transparent)]
    Record(#[from] netcore::RecordError),
    /// The shared training loop's errors (config, data, output folder, device, files).
    #[error(transparent)]
    Train(#[from] ::train::TrainError),
    /// A device name that gives no device (not built in, unknown, a bad index).
    #[error(transparent)]
    Device(#[from] netcore::device::DeviceError),
}

/// Why an official RAFT-Stereo state dict's configuration cannot be read off its keys and
/// shapes.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum DetectError {
    /// A key every RAFT-Stereo state dict has is missing.
    #[error("no {key}: not a RAFT-Stereo state dict")]
    MissingKey {
        /// The key (for `context_zqr_convs`, its prefix), without the `module.` prefix that
        /// `DataParallel` checkpoints add.
        key: &'static str,
    },
    /// A mask head whose width no downsampling factor gives.
    #[error("mask head has {outputs} outputs: no known downsampling")]
    MaskHead {
        /// Output channels of `update_block.mask.2`: not 9·f² for any factor f of 2, 4 or 8.
        outputs: usize,
    },
    /// A motion encoder that sees another number of correlation planes than the defaults give.
    #[error("correlation planes {planes} differ from the default 36 (4 levels, radius 4)")]
    CorrPlanes {
        /// Input channels of `update_block.encoder.convc1`.
        planes: usize,
    },
    /// A detected configuration the network cannot build.
    #[error("{0}")]
    Config(#[from] netcore::ConfigError),
}
