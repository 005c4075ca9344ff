//! Joint-network weight files (`.cfd` of the `FOGBENCH-JOINT` family): `crates/netcore`'s family
//! container with the network configuration, the training step and seed, the config hash, and
//! always the SHA-256 trailer.

use crate::config::JointConfig;
use crate::error::JointError;
use crate::model::JointNet;
use burn::optim::ModuleOptimizer;
use burn::prelude::*;
use netcore::family::{Family, TrainedMeta};
use std::path::Path;

pub(crate) const FORMAT: u32 = 1;

const FAMILY: Family = Family {
    magic: b"FOGBENCH-JOINT\n\n",
    format: FORMAT,
    not_ours: "not a fogbench joint-network weight file (trained by `fogbench train` with network = \"sdnet\", \"ssmdnet\" or \"foggystereo\")",
};

/// What a joint-network file records besides the weights: format, configuration, step, seed,
/// config hash.
pub type Meta = TrainedMeta<JointConfig>;
/// A read joint-network file: its [`Meta`], the network built from it, and any optimizer state.
pub type Loaded = netcore::family::Loaded<JointConfig, JointNet>;

/// Writes `network` with `meta` and, for resumable checkpoints, the optimizer state.
pub fn save(
    path: &Path,
    meta: &Meta,
    network: &JointNet,
    optimizer: Option<&ModuleOptimizer>,
) -> Result<(), JointError> {
    Ok(FAMILY.save(path, meta, network, optimizer)?)
}

/// Reads a file and builds its network on `device`.
pub fn load(path: &Path, device: &Device) -> Result<Loaded, JointError> {
    Ok(FAMILY.load(path, JointConfig::validate, |n| JointNet::new(n, device))?)
}
