//! One family of weight files (its magic, its format version) holding a network trained by the
//! shared loop: the [`record`] container with the metadata every such network
//! records — its configuration, the optimizer steps taken, the seed and the training config's
//! hash — and always the checksum.

use crate::record::{self, RecordError, werr};
use burn::module::Module;
use burn::optim::{ModuleOptimizer, OptimizerRecord};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A network configuration its network cannot build, or that would make it allocate beyond
/// reason (a hostile or mistaken file's): each network crate's `validate` says which field.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ConfigError {
    /// A field whose value the network does not take: `field = value: allowed`.
    #[error("{field} = {value}: {allowed}")]
    Value {
        /// The field as the message names it (`n_gru_layers`, `sdnet max_disp`, `ffa dim`).
        field: String,
        /// The offending value, as `Display` writes it.
        value: String,
        /// What the field takes (`1, 2 or 3`, `a multiple of 8 from 8 to 1024`).
        allowed: String,
    },
    /// Fields that do not fit together, or a field wrong in another way: the field at fault
    /// and the whole message.
    #[error("{message}")]
    Invalid {
        /// The field at fault, named as in [`ConfigError::Value`].
        field: String,
        /// The whole error message, displayed as it is.
        message: String,
    },
}

impl ConfigError {
    /// `field = value: allowed`.
    pub fn value(
        field: impl Into<String>,
        value: impl std::fmt::Display,
        allowed: impl Into<String>,
    ) -> Self {
        ConfigError::Value {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }

    /// Any other fault of `field`, `message` saying what it is.
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        ConfigError::Invalid {
            field: field.into(),
            message: message.into(),
        }
    }

    /// The field at fault, as the message names it.
    pub fn field(&self) -> &str {
        match self {
            ConfigError::Value { field, .. } | ConfigError::Invalid { field, .. } => field,
        }
    }
}

/// A file family: what its files start with and say when they are not ours.
pub struct Family {
    /// The first 16 bytes of every file of the family (`FOGBENCH-DEHAZE\n`, `FOGBENCH-JOINT\n\n`).
    pub magic: &'static [u8; 16],
    /// The newest format this build writes and reads.
    pub format: u32,
    /// The error for a file of another family (what a file of this one is).
    pub not_ours: &'static str,
}

/// The metadata of a trained network of configuration type `N`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainedMeta<N> {
    /// The file format version it was written in; [`Family::load`] refuses one newer than
    /// [`Family::format`].
    pub format: u32,
    /// The configuration the network is built from on loading.
    pub network: N,
    /// Optimizer steps taken.
    pub step: usize,
    /// The training run's seed (`seed` in the training config).
    pub seed: u64,
    /// SHA-256 of the training config text, to refuse resuming under another config.
    pub config_sha256: String,
}

/// A file read back: its metadata, the network built from it, the optimizer state if saved.
pub struct Loaded<N, M> {
    /// The file's metadata, its configuration already validated.
    pub meta: TrainedMeta<N>,
    /// Built from `meta.network`, with the file's weights applied.
    pub network: M,
    /// `None` for a file saved without one: exported weights and the best-validation copy.
    pub optimizer: Option<OptimizerRecord>,
}

impl Family {
    /// Writes `network` with `meta` and, for resumable checkpoints, the optimizer state.
    pub fn save<N: Serialize, M: Module>(
        &self,
        path: &Path,
        meta: &TrainedMeta<N>,
        network: &M,
        optimizer: Option<&ModuleOptimizer>,
    ) -> Result<(), RecordError> {
        let json = serde_json::to_vec_pretty(meta).map_err(|source| RecordError::Json {
            path: path.to_path_buf(),
            source,
        })?;
        record::save(path, self.magic, &json, network, optimizer, true)
    }

    /// Reads a file: checks its family, checksum, format and configuration (`validate`), then
    /// builds the network (`build`) and applies the weights.
    pub fn load<N: DeserializeOwned, M: Module>(
        &self,
        path: &Path,
        validate: impl Fn(&N) -> Result<(), ConfigError>,
        build: impl FnOnce(&N) -> M,
    ) -> Result<Loaded<N, M>, RecordError> {
        let bytes = stereo_io::bounded::read_file(path).map_err(|source| {
            RecordError::Io(stereo_io::IoError::Open {
                path: path.to_path_buf(),
                source,
            })
        })?;
        let s = record::sections(path, &bytes, self.magic, self.not_ours)?;
        s.verify(path, true)?;
        let meta: TrainedMeta<N> =
            serde_json::from_slice(s.meta).map_err(|e| werr(path, format!("metadata: {e}")))?;
        if meta.format > self.format {
            return Err(werr(
                path,
                format!("format {} is newer than this fogbench", meta.format),
            ));
        }
        validate(&meta.network).map_err(|source| RecordError::Config {
            path: path.to_path_buf(),
            source,
        })?;
        let weights = record::decode_weights(path, s.weights)?;
        let network = record::apply_weights(build(&meta.network), &weights, path)?;
        let optimizer = s.optimizer_record(path)?;
        Ok(Loaded {
            meta,
            network,
            optimizer,
        })
    }
}
