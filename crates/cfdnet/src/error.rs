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
