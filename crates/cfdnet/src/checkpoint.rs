//! fogbench's CFDNet weight files (`.cfd`): one file holding what was trained (teacher or
//! student), its network configuration, the training step, and optionally the optimizer state
//! for an exact resume.
//!
//! Layout: `crates/nn`'s container under the magic `FOGBENCH-CFDNET\n` (JSON metadata, weights
//! by module path, optimizer record); from format 2 on with the SHA-256 trailer, checked on
//! every read, so a corrupted file is refused instead of predicting garbage. Format 1 (no
//! checksum) is still read.

use crate::config::RaftStereoConfig;
use crate::error::CfdError;
use crate::model::RaftStereo;
use crate::teacher::{ContextSource, Teacher};
use burn::module::Module;
use burn::optim::{ModuleOptimizer, OptimizerRecord};
use burn::prelude::*;
use netcore::record::Sections;
use serde::{Deserialize, Serialize};
use std::path::Path;

const MAGIC: &[u8; 16] = b"FOGBENCH-CFDNET\n";
/// The format written: 2 adds the checksum trailer.
pub const FORMAT: u32 = 2;

/// Which network a file holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// Needs the clean and the foggy pair.
    Teacher,
    /// One pair, either domain (also plain RAFT-Stereo).
    Student,
}

/// The JSON metadata at the head of a `.cfd`: enough to rebuild the network before its weights
/// are applied.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Meta {
    /// 1 or 2; fogbench writes [`FORMAT`]. From 2 on the file ends in the checksum trailer.
    pub format: u32,
    /// Decides which [`Network`] variant [`Network::init`] builds.
    pub kind: Kind,
    /// The training stage that produced it (`teacher`, `student-dist-cont`, `raft-stereo`, …).
    pub stage: String,
    /// The configuration the network is rebuilt from (a teacher's inner RAFT-Stereo).
    pub network: RaftStereoConfig,
    /// Which left view a teacher's context encoder sees; unused for a student.
    pub teacher_context: ContextSource,
    /// Whether a teacher has its own converter for the foggy features; unused for a student.
    pub separate_converters: bool,
    /// Optimizer steps taken.
    pub step: usize,
    /// The training run's `seed` (0 for converted `.pth` weights).
    pub seed: u64,
    /// SHA-256 of the training config text, to refuse resuming under another config.
    pub config_sha256: String,
}

impl Meta {
    /// The metadata of a student of configuration `network` that no run of fogbench trained
    /// (converted official weights): stage `stage`, step 0, seed 0, no config hash.
    pub fn untrained_student(network: RaftStereoConfig, stage: &str) -> Self {
        Meta {
            format: FORMAT,
            kind: Kind::Student,
            stage: stage.into(),
            network,
            teacher_context: ContextSource::Clean,
            separate_converters: false,
            step: 0,
            seed: 0,
            config_sha256: String::new(),
        }
    }
}

/// A network of either kind.
// Networks are built once and moved rarely; boxing would hide them from burn's Module derive.
#[allow(clippy::large_enum_variant)]
#[derive(Module, Debug)]
pub enum Network {
    /// Predicts only with the clean pair beside the foggy one.
    Teacher(Teacher),
    /// A student, a plain RAFT-Stereo or converted official weights: one pair, either domain.
    Student(RaftStereo),
}

impl Network {
    /// An initialised network for `meta` (weights random until a record is applied), its
    /// parameter ids derived from their paths so that optimizer state survives a reload.
    pub fn init(meta: &Meta, device: &Device) -> Self {
        canonical_ids(match meta.kind {
            Kind::Teacher => Network::Teacher(Teacher::new(
                &meta.network,
                meta.teacher_context,
                meta.separate_converters,
                device,
            )),
            Kind::Student => Network::Student(RaftStereo::new(&meta.network, device)),
        })
    }
}

pub use netcore::record::{canonical_ids, encode_weights};

/// A file read back: its metadata, the network and the optimizer record if it has one.
pub struct Loaded {
    /// As stored in the file.
    pub meta: Meta,
    /// Built from `meta`, the file's weights applied.
    pub network: Network,
    pub(crate) optimizer: Option<OptimizerRecord>,
}

fn werr(path: &Path, reason: impl Into<String>) -> CfdError {
    CfdError::Weights {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

/// Writes `network` (in inference form) with `meta` and, for resumable checkpoints, the
/// optimizer state; atomically (temporary name, then rename).
pub fn save(
    path: &Path,
    meta: &Meta,
    network: Network,
    optimizer: Option<&ModuleOptimizer>,
) -> Result<(), CfdError> {
    let json = serde_json::to_vec_pretty(meta).map_err(|source| netcore::RecordError::Json {
        path: path.to_path_buf(),
        source,
    })?;
    netcore::record::save(path, MAGIC, &json, &network, optimizer, meta.format >= 2)?;
    Ok(())
}

/// Reads only the metadata.
pub fn read_meta(path: &Path) -> Result<Meta, CfdError> {
    let bytes = stereo_io::bounded::read_file(path).map_err(|source| {
        CfdError::Io(stereo_io::IoError::Open {
            path: path.to_path_buf(),
            source,
        })
    })?;
    Ok(split(path, &bytes)?.0)
}

fn split<'a>(path: &Path, bytes: &'a [u8]) -> Result<(Meta, Sections<'a>), CfdError> {
    let s = netcore::record::sections(
        path,
        bytes,
        MAGIC,
        "not a fogbench CFDNet weight file (a PyTorch .pth needs `fogbench convert-weights` or the raft-stereo: model)",
    )?;
    let meta: Meta =
        serde_json::from_slice(s.meta).map_err(|e| werr(path, format!("metadata: {e}")))?;
    match meta.format {
        1 | 2 => s.verify(path, meta.format >= 2)?,
        f => {
            return Err(werr(
                path,
                format!("format {f} is newer than this fogbench"),
            ));
        }
    }
    meta.network
        .validate()
        .map_err(|source| netcore::RecordError::Config {
            path: path.to_path_buf(),
            source,
        })?;
    Ok((meta, s))
}

/// Reads a file and builds its network on `device`.
pub fn load(path: &Path, device: &Device) -> Result<Loaded, CfdError> {
    let bytes = stereo_io::bounded::read_file(path).map_err(|source| {
        CfdError::Io(stereo_io::IoError::Open {
            path: path.to_path_buf(),
            source,
        })
    })?;
    let (meta, s) = split(path, &bytes)?;
    let weights = netcore::record::decode_weights(path, s.weights)?;
    let network = netcore::record::apply_weights(Network::init(&meta, device), &weights, path)?;
    let optimizer = s.optimizer_record(path)?;
    Ok(Loaded {
        meta,
        network,
        optimizer,
    })
}
