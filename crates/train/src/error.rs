//! The crate's one error type: what went wrong and where.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// A training configuration that cannot be run.
    #[error("config: {0}")]
    Config(String),
    /// A training config file that does not parse or names an unknown key.
    #[error("{}: {reason}", path.display())]
    ConfigFile { path: PathBuf, reason: String },
    /// An output folder whose contents do not allow the run asked for (an earlier run without
    /// `--resume`, no checkpoint with it).
    #[error("{}: {reason}", path.display())]
    Output { path: PathBuf, reason: String },
    /// A checkpoint that cannot be resumed (another config, another network).
    #[error("{}: {reason}", path.display())]
    Checkpoint { path: PathBuf, reason: String },
    /// Training data that cannot be used (empty dataset, missing ground truth, crop too big).
    #[error("data: {0}")]
    Data(String),
    #[error("{}: {source}", path.display())]
    File {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error(transparent)]
    Io(#[from] stereo_io::IoError),
    #[error(transparent)]
    Fog(#[from] fogsynth::FogError),
    #[error("device {0:?} is not available: {1}")]
    Device(String, String),
    /// What the network being trained reported (its weights, its losses).
    #[error(transparent)]
    Network(Box<dyn std::error::Error + Send + Sync>),
}

impl TrainError {
    /// Wraps a network crate's error.
    pub fn network(e: impl std::error::Error + Send + Sync + 'static) -> Self {
        TrainError::Network(Box::new(e))
    }
}
