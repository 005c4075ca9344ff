//! Dehazer weight files (`.cfd` of the `FOGBENCH-DEHAZE` family): `crates/netcore`'s container
//! with the network configuration, the training step and seed, the config hash, and always the
//! SHA-256 trailer.

use crate::config::DehazeConfig;
use crate::error::DehazeError;
use crate::model::DehazeNet;
use burn::optim::{ModuleOptimizer, OptimizerRecord};
use burn::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;

const MAGIC: &[u8; 16] = b"FOGBENCH-DEHAZE\n";
pub const FORMAT: u32 = 1;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Meta {
    pub format: u32,
    pub network: DehazeConfig,
    /// Optimizer steps taken.
    pub step: usize,
    pub seed: u64,
    /// SHA-256 of the training config text, to refuse resuming under another config.
    pub config_sha256: String,
}

pub struct Loaded {
    pub meta: Meta,
    pub network: DehazeNet,
    pub optimizer: Option<OptimizerRecord>,
}

fn werr(path: &Path, reason: impl Into<String>) -> DehazeError {
    DehazeError::Weights {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

/// Writes `network` with `meta` and, for resumable checkpoints, the optimizer state.
pub fn save(
    path: &Path,
    meta: &Meta,
    network: &DehazeNet,
    optimizer: Option<&ModuleOptimizer>,
) -> Result<(), DehazeError> {
    let json = serde_json::to_vec_pretty(meta).map_err(|e| werr(path, e.to_string()))?;
    netcore::record::save(path, MAGIC, &json, network, optimizer, true)?;
    Ok(())
}

/// Reads a file and builds its network on `device`.
pub fn load(path: &Path, device: &Device) -> Result<Loaded, DehazeError> {
    let bytes = std::fs::read(path).map_err(|e| werr(path, e.to_string()))?;
    let s = netcore::record::sections(
        path,
        &bytes,
        MAGIC,
        "not a fogbench dehazer weight file (trained by `fogbench train` with network = \"aod-net\" or \"ffa-net\")",
    )?;
    s.verify(path, true)?;
    let meta: Meta =
        serde_json::from_slice(s.meta).map_err(|e| werr(path, format!("metadata: {e}")))?;
    if meta.format > FORMAT {
        return Err(werr(
            path,
            format!("format {} is newer than this fogbench", meta.format),
        ));
    }
    meta.network.validate().map_err(|e| werr(path, e))?;
    let weights = netcore::record::decode_weights(path, s.weights)?;
    let network =
        netcore::record::apply_weights(DehazeNet::new(&meta.network, device), &weights, path)?;
    let optimizer = s.optimizer_record(path)?;
    Ok(Loaded {
        meta,
        network,
        optimizer,
    })
}
