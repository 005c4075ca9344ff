//! The crate's one error type: what went wrong and where.

use std::path::PathBuf;

/// Every failure of a training run; file and folder variants carry the path they concern.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// A training configuration that cannot be run.
    #[error("config: {0}")]
    Config(String),
    /// A training config file that does not parse or names an unknown key.
    #[error("{}: {reason}", path.display())]
    ConfigFile {
        /// The config file.
        path: PathBuf,
        /// What is wrong, naming the key or `--set` where there is one.
        reason: String,
    },
    /// An output folder whose contents do not allow the run asked for (an earlier run without
    /// `--resume`, no checkpoint with it).
    #[error("{}: {reason}", path.display())]
    Output {
        /// The output folder (`--out`).
        path: PathBuf,
        /// What it holds or lacks, and what to pass instead.
        reason: String,
    },
    /// A checkpoint that cannot be resumed (another config, another network).
    #[error("{}: {reason}", path.display())]
    Checkpoint {
        /// The checkpoint, or the `init` weights.
        path: PathBuf,
        /// Why it does not fit this run.
        reason: String,
    },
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
        /// The config file.
        path: PathBuf,
        /// The parse or key error.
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
    /// A file or folder of the run (config, log, output folder) that cannot be read or written.
    #[error("{}: {source}", path.display())]
    File {
        /// The file or folder.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// From `stereo-io`: reading the data, writing the curves, a pool too big for memory.
    #[error(transparent)]
    Io(#[from] stereo_io::IoError),
    /// A `[fog]` table that makes no plan, or a sample that cannot be fogged.
    #[error(transparent)]
    Fog(#[from] fogsynth::FogError),
    /// The device named first cannot be used, for the reason second (not built in, a bad index,
    /// a backend that failed during a step).
    #[error("device {0:?} is not available: {1}")]
    Device(String, String),
    /// A device name that gives no device (`netcore::device`).
    #[error(transparent)]
    DeviceName(#[from] netcore::device::DeviceError),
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
