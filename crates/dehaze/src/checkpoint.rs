//! Dehazer weight files (`.cfd` of the `FOGBENCH-DEHAZE` family): `crates/netcore`'s family
//! container with the network configuration, the training step and seed, the config hash, and
//! always the SHA-256 trailer.

use crate::config::DehazeConfig;
use crate::error::DehazeError;
use crate::model::DehazeNet;
use burn::optim::ModuleOptimizer;
use burn::prelude::*;
use netcore::family::{Family, TrainedMeta};
use std::path::Path;

pub(crate) const FORMAT: u32 = 1;

const FAMILY: Family = Family {
    magic: b"FOGBENCH-DEHAZE\n",
    format: FORMAT,
    not_ours: "not a fogbench dehazer weight file (trained by `fogbench train` with network = \"aod-net\" or \"ffa-net\")",
};

/// What a dehazer file records besides the weights: configuration, step, seed, config hash.
pub type Meta = TrainedMeta<DehazeConfig>;
/// A read dehazer file: its [`Meta`], the network built from it, and any optimizer state.
pub type Loaded = netcore::family::Loaded<DehazeConfig, DehazeNet>;

/// Writes `network` with `meta` and, for resumable checkpoints, the optimizer state.
pub fn save(
    path: &Path,
    meta: &Meta,
    network: &DehazeNet,
    optimizer: Option<&ModuleOptimizer>,
) -> Result<(), DehazeError> {
    Ok(FAMILY.save(path, meta, network, optimizer)?)
}

/// Reads a file and builds its network on `device`.
pub fn load(path: &Path, device: &Device) -> Result<Loaded, DehazeError> {
    Ok(FAMILY.load(path, DehazeConfig::validate, |n| DehazeNet::new(n, device))?)
}
