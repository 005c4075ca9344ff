//! Every joint network behind one module.

use crate::config::JointConfig;
use crate::sdnet::{SdNet, SdNetOutput};
use burn::prelude::*;

#[derive(Module, Debug)]
pub enum JointNet {
    Sdnet(SdNet),
}

impl JointNet {
    /// A seeded initialisation with canonical parameter ids (so optimizer state reloads).
    pub fn new(cfg: &JointConfig, device: &Device) -> Self {
        netcore::record::canonical_ids(match cfg {
            JointConfig::Sdnet(c) => JointNet::Sdnet(SdNet::new(c, device)),
        })
    }

    /// Foggy `[B, 3, H, W]` views in 0…1, sides multiples of [`JointConfig::multiple`].
    pub fn forward(&self, left: Tensor<4>, right: Tensor<4>) -> SdNetOutput {
        match self {
            JointNet::Sdnet(n) => n.forward(left, right),
        }
    }
}
