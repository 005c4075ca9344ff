//! The crate's one error type: what went wrong and where.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum CfdError {
    /// A weight file (PyTorch `.pth` or a fogbench checkpoint) that cannot be used.
    #[error("{}: {reason}", path.display())]
    Weights { path: PathBuf, reason: String },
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
    UnknownStage { stage: String },
    /// A network configuration that cannot be turned into JSON to merge `[model]` keys into.
    #[error("config: {0}")]
    ConfigJson(#[source] serde_json::Error),
    /// `[model]` keys whose values do not fit the network's fields.
    #[error("config: model: {0}")]
    ModelKeys(#[source] serde_json::Error),
    /// An official RAFT-Stereo `.pth` whose network cannot be told from its keys and shapes.
    #[error("{}: {source}", path.display())]
    Detect {
        path: PathBuf,
        #[source]
        source: DetectError,
    },
    /// A training config file that does not parse or names an unknown key.
    #[error("{}: {reason}", path.display())]
    ConfigFile { path: PathBuf, reason: String },
    /// Data a network cannot use (a validation pair it cannot predict).
    #[error("data: {0}")]
    Data(String),
    #[error(transparent)]
    Io(#[from] stereo_io::IoError),
    #[error(transparent)]
    Record(#[from] netcore::RecordError),
    /// The shared training loop's errors (config, data, output folder, device, files).
    #[error(transparent)]
    Train(#[from] ::train::TrainError),
}

/// Why an official RAFT-Stereo state dict's configuration cannot be read off its keys and
/// shapes.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum DetectError {
    /// A key every RAFT-Stereo state dict has is missing.
    #[error("no {key}: not a RAFT-Stereo state dict")]
    MissingKey { key: &'static str },
    /// A mask head whose width no downsampling factor gives.
    #[error("mask head has {outputs} outputs: no known downsampling")]
    MaskHead { outputs: usize },
    /// A motion encoder that sees another number of correlation planes than the defaults give.
    #[error("correlation planes {planes} differ from the default 36 (4 levels, radius 4)")]
    CorrPlanes { planes: usize },
    /// A detected configuration the network cannot build.
    #[error("{0}")]
    Config(#[from] netcore::ConfigError),
}
