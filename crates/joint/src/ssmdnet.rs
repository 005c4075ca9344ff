//! SSMDNet (Song et al., 2020) as the first author's DSSMD code re-implements it: the stereo and
//! dehazing encoders of SDNet stop at 1/8, where one shared FFA-style feature-attention block
//! (conv-ReLU-+x-conv-CA-PA-+x, `netcore::attention`) fuses them (the two outputs summed); a
//! shared U-Net goes 1/16 → 1/64 → 1/16; separate disparity and transmission decoders take it to
//! full resolution on their encoders' skips, beside SDNet's airlight head. Whether this matches
//! the paper's "feature attention" is unverified (peers.md §4).

use crate::airlight::AirlightHead;
use crate::config::SdNetConfig;
use crate::decoder::{Decoder, Output, Stage, Start};
use crate::encoder::{Deep, DehazeEncoder, StereoEncoder};
use crate::model::JointOutput;
use burn::prelude::*;
use netcore::attention::FfaBlock;

/// From the fused 1/8 features down to 1/64 and back up to 1/16, with skips.
#[derive(Module, Debug)]
pub(crate) struct UNet {
    pub down: Deep,
    pub up32: Stage,
    pub up16: Stage,
}

impl UNet {
    fn new(c: &SdNetConfig, device: &Device) -> Self {
        let w = c.widths;
        UNet {
            down: Deep::new(c, device),
            up32: Stage::new(w[5], w[4], w[4], 0, device),
            up16: Stage::new(w[4], w[3], w[3], 0, device),
        }
    }

    /// `[B, w2, H/8, W/8]` → `[B, w3, H/16, W/16]`.
    fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let d = self.down.forward(x);
        let x = self.up32.forward(d.s64, vec![d.s32]);
        self.up16.forward(x, vec![d.s16])
    }
}

/// SSMDNet: SDNet's encoders to 1/8, their fusion and the shared U-Net, then SDNet's decoders
/// (from 1/16) and airlight head.
#[derive(Module, Debug)]
pub struct SsmdNet {
    pub(crate) stereo: StereoEncoder,
    pub(crate) dehaze: DehazeEncoder,
    pub(crate) fusion: FfaBlock,
    pub(crate) unet: UNet,
    pub(crate) disparity: Decoder,
    pub(crate) transmission: Decoder,
    pub(crate) airlight: AirlightHead,
}

impl SsmdNet {
    pub(crate) fn new(c: &SdNetConfig, device: &Device) -> Self {
        SsmdNet {
            stereo: StereoEncoder::new(c, device),
            dehaze: DehazeEncoder::new(c, device),
            fusion: FfaBlock::new(c.widths[2], device),
            unet: UNet::new(c, device),
            disparity: Decoder::new(c, Output::Disparity, Start::Sixteenth, device),
            transmission: Decoder::new(c, Output::Transmission, Start::Sixteenth, device),
            airlight: AirlightHead::new(c, device),
        }
    }

    /// Foggy `[B, 3, H, W]` views in 0…1, H and W multiples of 64.
    pub fn forward(&self, left: Tensor<4>, right: Tensor<4>) -> JointOutput {
        let s = self.stereo.forward(left.clone(), right);
        let d = self.dehaze.forward(left.clone());
        let fused = self.fusion.forward(s.s8.clone()) + self.fusion.forward(d.s8.clone());
        let x = self.unet.forward(fused);
        JointOutput {
            disparities: self.disparity.forward(x.clone(), &s, None),
            transmission: self
                .transmission
                .forward(x, &d, None)
                .pop()
                .expect("the transmission decoder has one output"),
            airlight: self.airlight.forward(left),
        }
    }
}
