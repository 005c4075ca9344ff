//! FoggyStereo's feature trunk, whose design its paper does not give: residual blocks to 1/2 and
//! 1/4 (PSMNet's depth, the network FoggyStereo compares itself with), one more at 1/4 and a 1×1
//! projection to the unary features the cost volume is built from. Both views go through it as
//! one batch.

use crate::blocks::ResBlock;
use crate::config::FoggyStereoConfig;
use burn::prelude::*;
use netcore::conv::Conv;

#[derive(Module, Debug)]
pub(crate) struct FeatureTrunk {
    pub half: ResBlock,
    pub quarter: ResBlock,
    pub refine: ResBlock,
    pub unary: Conv,
}

impl FeatureTrunk {
    pub fn new(c: &FoggyStereoConfig, device: &Device) -> Self {
        let [w2, w4] = c.features;
        FeatureTrunk {
            half: ResBlock::new(3, w2, 2, c.norm, device),
            quarter: ResBlock::new(w2, w4, 2, c.norm, device),
            refine: ResBlock::new(w4, w4, 1, c.norm, device),
            unary: Conv::new([w4, c.unary], 1, 1, None, device),
        }
    }

    /// `[B, 3, H, W]` views in 0…1 → `[B, unary, H/4, W/4]`
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let x = self
            .refine
            .forward(self.quarter.forward(self.half.forward(x)));
        self.unary.forward(x)
    }
}
