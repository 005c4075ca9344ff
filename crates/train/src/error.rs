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
    /// Training data that cannot be used, with the error that says why (an unknown layout, a
    /// FlyingShapes scene that cannot be generated).
    #[error("data: {0}")]
    DataSource(#[source] Box<dyn std::error::Error + Send + Sync>),
    /// A training config file whose text or keys do not parse (the cause says where).
    #[error("{}: {source}", path.display())]
    InConfig {
        path: PathBuf,
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// The run keys of a training config (`network`, `steps`, …) that do not deserialise.
    #[error("config: {0}")]
    RunKeys(#[source] toml::de::Error),
    /// A `[model]` table whose fields do not apply to its preset.
    #[error("config: model: {0}")]
    ModelKeys(#[source] toml::de::Error),
    /// A network configuration that cannot be written as a table (to merge overrides into).
    #[error("config: {0}")]
    ConfigTable(#[source] toml::ser::Error),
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
    /// An error of config file `path` (its text, its keys, the network they describe).
    pub fn in_config(
        path: &std::path::Path,
        e: impl std::error::Error + Send + Sync + 'static,
    ) -> Self {
        TrainError::InConfig {
            path: path.to_path_buf(),
            source: Box::new(e),
        }
    }

    /// Wraps a network crate's error.
    pub fn network(e: impl std::error::Error + Send + Sync + 'static) -> Self {
        TrainError::Network(Box::new(e))
    }
}
