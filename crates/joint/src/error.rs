//! The crate's one error type: what went wrong and where.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum JointError {
    /// A network configuration that cannot be built.
    #[error("config: {0}")]
    Config(String),
    /// A weight file that cannot be used.
    #[error("{}: {reason}", path.display())]
    Weights { path: PathBuf, reason: String },
    #[error(transparent)]
    Record(#[from] netcore::RecordError),
    #[error(transparent)]
    Train(#[from] train::TrainError),
    /// An image pair the network cannot take.
    #[error("image {width}x{height}: {reason}")]
    Image {
        width: usize,
        height: usize,
        reason: String,
    },
}
