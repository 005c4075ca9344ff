//! The crate's one error type: what went wrong and where.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum DehazeError {
    /// A network configuration that cannot be built.
    #[error("config: {0}")]
    Config(String),
    /// A network configuration the network cannot build (the field at fault and why).
    #[error("config: {0}")]
    InvalidConfig(#[source] netcore::ConfigError),
    /// An official `.pth` that is not FFA-Net's.
    #[error("{}: {source}", path.display())]
    Detect {
        path: PathBuf,
        #[source]
        source: DetectError,
    },
    /// A weight file that cannot be used.
    #[error("{}: {reason}", path.display())]
    Weights { path: PathBuf, reason: String },
    #[error(transparent)]
    Record(#[from] netcore::RecordError),
    #[error(transparent)]
    Train(#[from] train::TrainError),
    #[error(transparent)]
    Io(#[from] stereo_io::IoError),
    #[error(transparent)]
    Metrics(#[from] metrics::MetricsError),
    /// An image the network cannot take.
    #[error("image {width}x{height}: {reason}")]
    Image {
        width: usize,
        height: usize,
        reason: String,
    },
}

/// Why an official state dict's FFA-Net configuration cannot be read off its keys.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum DetectError {
    /// The keys every FFA-Net state dict has are missing.
    #[error("not an FFA-Net state dict (no pre.0.weight / g1.gp.N.conv1.weight)")]
    NotFfaNet,
}
