//! FoggyStereo (Yao & Yu, CVPR 2022), from its supplement, slides and poster (no code is
//! published; peers.md §4): a warped-feature cost volume ([`cost_volume`], on the features of
//! [`features`]) and a fog volume of the left image defogged at every candidate depth
//! ([`fog_volume`], from the airlight and extinction of [`scattering`]), each aggregated in 3-D
//! ([`volume3d`]), fused by their variance along disparity and regressed ([`fusion`]); its three
//! losses ([`loss`]). Everything its sources leave open is a field of
//! [`FoggyStereoConfig`] and listed in docs/joint.md.

pub mod cost_volume;
pub(crate) mod export;
pub mod features;
pub mod fog_volume;
pub mod fusion;
pub mod loss;
pub mod scattering;
pub mod volume3d;

use crate::blocks::upsample2;
use crate::config::{FoggyStereoConfig, Render};
use crate::model::JointOutput;
use burn::prelude::*;
use features::FeatureTrunk;
use fusion::Fusion;
use scattering::ScatteringHead;
use volume3d::Aggregation;

/// The volumes' resolution: 1/4.
pub const SCALE: usize = 4;

/// What FoggyStereo estimates for a batch.
#[derive(Clone, Debug)]
pub struct FoggyOutput {
    /// `[B, 1, H, W]` left disparity in pixels.
    pub disparity: Tensor<4>,
    /// `[B, 1]` extinction as `β·f·b` (pixels).
    pub beta: Tensor<2>,
    /// `[B, 1]` grey airlight in (0, 1).
    pub airlight: Tensor<2>,
}

/// FoggyStereo: the feature trunk and the scattering head, the aggregations of the cost and fog
/// volumes, and their fusion.
#[derive(Module, Debug)]
pub struct FoggyStereo {
    pub(crate) features: FeatureTrunk,
    pub(crate) scattering: ScatteringHead,
    pub(crate) cost: Aggregation,
    pub(crate) fog: Aggregation,
    pub(crate) fusion: Fusion,
    #[module(skip)]
    pub(crate) candidates: usize,
    #[module(skip)]
    pub(crate) log_render: bool,
    #[module(skip)]
    pub(crate) max_optical_depth: f32,
}

impl FoggyStereo {
    pub(crate) fn new(c: &FoggyStereoConfig, device: &Device) -> Self {
        FoggyStereo {
            features: FeatureTrunk::new(c, device),
            scattering: ScatteringHead::new(c, device),
            cost: Aggregation::new(2 * c.unary, c.volume, c.norm, device),
            fog: Aggregation::new(4, c.volume, c.norm, device),
            fusion: Fusion::new(c.volume, c.norm, device),
            candidates: c.max_disp / SCALE,
            log_render: c.render == Render::Log,
            max_optical_depth: c.max_optical_depth,
        }
    }

    /// Foggy `[B, 3, H, W]` views in 0…1, H and W multiples of 32.
    pub fn forward(&self, left: Tensor<4>, right: Tensor<4>) -> FoggyOutput {
        let [b, _, _, _] = left.dims();
        let both = self
            .features
            .forward(Tensor::cat(vec![left.clone(), right], 0));
        let (fl, fr) = (both.clone().narrow(0, 0, b), both.narrow(0, b, b));
        let cost = cost_volume::concat_volume(fl, fr, self.candidates);
        let (beta, airlight) = self.scattering.forward(left.clone());
        let kind = if self.log_render {
            Render::Log
        } else {
            Render::Linear
        };
        let fog = fog_volume::fog_volume(
            left,
            beta.clone(),
            airlight.clone(),
            self.candidates,
            SCALE,
            kind,
            self.max_optical_depth,
        );
        let quarter = self
            .fusion
            .forward(self.cost.forward(cost), self.fog.forward(fog), SCALE);
        FoggyOutput {
            disparity: upsample2(upsample2(quarter)),
            beta,
            airlight,
        }
    }

    /// The estimates as every joint network gives them: the transmission follows from the
    /// disparity and the extinction.
    pub fn joint(&self, o: FoggyOutput) -> JointOutput {
        JointOutput {
            transmission: fog_volume::transmission(
                o.disparity.clone(),
                o.beta,
                self.max_optical_depth,
            ),
            disparities: vec![o.disparity],
            airlight: o.airlight,
        }
    }
}
