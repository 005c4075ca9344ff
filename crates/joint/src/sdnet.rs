//! SDNet (Song et al., BMVC 2018) as the first author's DSSMD code re-implements it: a stereo
//! encoder and a dehazing encoder to 1/64, whose outputs are concatenated and decoded twice, to
//! disparity at four scales and to transmission, beside an airlight head.

use crate::airlight::AirlightHead;
use crate::config::SdNetConfig;
use crate::decoder::{Decoder, Output, Start};
use crate::encoder::{Deep, DehazeEncoder, StereoEncoder};
use crate::model::JointOutput;
use burn::prelude::*;

/// SDNet: stereo and dehazing encoders to 1/64, a disparity and a transmission decoder on both
/// (each on its own encoder's skips), and the airlight head.
#[derive(Module, Debug)]
pub struct SdNet {
    pub(crate) stereo: StereoEncoder,
    pub(crate) stereo_deep: Deep,
    pub(crate) dehaze: DehazeEncoder,
    pub(crate) dehaze_deep: Deep,
    pub(crate) disparity: Decoder,
    pub(crate) transmission: Decoder,
    pub(crate) airlight: AirlightHead,
}

impl SdNet {
    pub(crate) fn new(c: &SdNetConfig, device: &Device) -> Self {
        SdNet {
            stereo: StereoEncoder::new(c, device),
            stereo_deep: Deep::new(c, device),
            dehaze: DehazeEncoder::new(c, device),
            dehaze_deep: Deep::new(c, device),
            disparity: Decoder::new(c, Output::Disparity, Start::Bottom, device),
            transmission: Decoder::new(c, Output::Transmission, Start::Bottom, device),
            airlight: AirlightHead::new(c, device),
        }
    }

    /// Foggy `[B, 3, H, W]` views in 0…1, H and W multiples of 64.
    pub fn forward(&self, left: Tensor<4>, right: Tensor<4>) -> JointOutput {
        let s = self.stereo.forward(left.clone(), right);
        let sd = self.stereo_deep.forward(s.s8.clone());
        let d = self.dehaze.forward(left.clone());
        let dd = self.dehaze_deep.forward(d.s8.clone());
        let bottom = Tensor::cat(vec![sd.s64.clone(), dd.s64.clone()], 1);
        JointOutput {
            disparities: self.disparity.forward(bottom.clone(), &s, Some(&sd)),
            transmission: self
                .transmission
                .forward(bottom, &d, Some(&dd))
                .pop()
                .expect("the transmission decoder has one output"),
            airlight: self.airlight.forward(left),
        }
    }
}
