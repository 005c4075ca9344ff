//! The normalisation layers the encoders switch between (batch, instance, group or none).

use burn::nn::{
    BatchNorm, BatchNormConfig, GroupNorm, GroupNormConfig, Identity, InstanceNorm,
    InstanceNormConfig,
};
use burn::prelude::*;
use serde::{Deserialize, Serialize};

/// Normalisation layer of an encoder.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NormKind {
    /// BatchNorm2d (running statistics; frozen during training when `freeze_bn`).
    Batch,
    /// InstanceNorm2d without affine parameters (PyTorch's default).
    Instance,
    /// GroupNorm with `channels / 8` groups.
    Group,
    /// No normalisation: the layer passes its input through.
    None,
}

/// A norm name that is none of [`NormKind`]'s.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("norm {0:?}: batch, instance, group or none")]
pub struct UnknownNorm(pub String);

impl std::str::FromStr for NormKind {
    type Err = UnknownNorm;
    fn from_str(s: &str) -> Result<Self, UnknownNorm> {
        match s {
            "batch" => Ok(NormKind::Batch),
            "instance" => Ok(NormKind::Instance),
            "group" => Ok(NormKind::Group),
            "none" => Ok(NormKind::None),
            _ => Err(UnknownNorm(s.to_string())),
        }
    }
}

/// One normalisation layer, chosen by [`NormKind`].
#[derive(Module, Debug)]
pub enum Norm {
    /// [`NormKind::Batch`].
    Batch(BatchNorm),
    /// [`NormKind::Instance`]: no parameters, no running statistics.
    Instance(InstanceNorm),
    /// [`NormKind::Group`].
    Group(GroupNorm),
    /// [`NormKind::None`].
    None(Identity),
}

impl Norm {
    /// `kind` over `channels` channels; a group norm takes `channels / 8` groups, which must
    /// divide it.
    pub fn new(kind: NormKind, channels: usize, device: &Device) -> Self {
        match kind {
            NormKind::Batch => Norm::Batch(BatchNormConfig::new(channels).init(device)),
            // PyTorch's InstanceNorm2d default: no affine parameters, no running statistics.
            NormKind::Instance => Norm::Instance(
                InstanceNormConfig::new(channels)
                    .with_affine(false)
                    .init(device),
            ),
            NormKind::Group => {
                Norm::Group(GroupNormConfig::new(channels / 8, channels).init(device))
            }
            NormKind::None => Norm::None(Identity),
        }
    }

    /// `[B, C, H, W] → [B, C, H, W]`
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let kind = match self {
            Norm::Batch(_) => "norm batch",
            Norm::Instance(_) => "norm instance",
            Norm::Group(_) => "norm group",
            Norm::None(_) => return x,
        };
        crate::profile::timed(
            || kind.to_string(),
            x.dims(),
            [0; 4],
            || match self {
                Norm::Batch(n) => n.forward(x),
                Norm::Instance(n) => n.forward(x),
                Norm::Group(n) => n.forward(x),
                Norm::None(_) => x,
            },
        )
    }
}
