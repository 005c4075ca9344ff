//! The two encoders SDNet and SSMDNet share, to 1/8: the stereo encoder runs one trunk on both
//! views, correlates them over `max_disp / 8` candidates and concatenates a redirection of the
//! left features; the dehazing encoder has the same layers on the left view alone, without the
//! correlation. `Deep` carries 1/8 features on to 1/64 (SDNet's encoders, SSMDNet's U-Net).

use crate::blocks::{ConvAct, ResBlock};
use crate::config::SdNetConfig;
use crate::correlation::correlation;
use burn::prelude::*;

/// Features at 1/2, 1/4 and 1/8.
#[derive(Clone, Debug)]
pub(crate) struct Shallow {
    pub s2: Tensor<4>,
    pub s4: Tensor<4>,
    pub s8: Tensor<4>,
}

/// Features at 1/16, 1/32 and 1/64.
#[derive(Clone, Debug)]
pub(crate) struct DeepFeatures {
    pub s16: Tensor<4>,
    pub s32: Tensor<4>,
    pub s64: Tensor<4>,
}

/// 7×7 stride-2 conv, then residual blocks to 1/4 and 1/8.
#[derive(Module, Debug)]
pub(crate) struct Trunk {
    pub conv1: ConvAct,
    pub res2: ResBlock,
    pub res3: ResBlock,
}

impl Trunk {
    fn new(c: &SdNetConfig, device: &Device) -> Self {
        let w = c.widths;
        Trunk {
            conv1: ConvAct::new([3, w[0]], 7, 2, device),
            res2: ResBlock::new(w[0], w[1], 2, c.norm, device),
            res3: ResBlock::new(w[1], w[2], 2, c.norm, device),
        }
    }

    /// `[B, 3, H, W]` → (1/2, 1/4, 1/8) features.
    fn forward(&self, x: Tensor<4>) -> (Tensor<4>, Tensor<4>, Tensor<4>) {
        let s2 = self.conv1.forward(x);
        let s4 = self.res2.forward(s2.clone());
        let s8 = self.res3.forward(s4.clone());
        (s2, s4, s8)
    }
}

/// Two residual blocks per stride-2 stage, from 1/8 to 1/64.
#[derive(Module, Debug)]
pub(crate) struct Deep {
    pub res4: ResBlock,
    pub res4_1: ResBlock,
    pub res5: ResBlock,
    pub res5_1: ResBlock,
    pub res6: ResBlock,
    pub res6_1: ResBlock,
}

impl Deep {
    pub fn new(c: &SdNetConfig, device: &Device) -> Self {
        let (w, n) = (c.widths, c.norm);
        Deep {
            res4: ResBlock::new(w[2], w[3], 2, n, device),
            res4_1: ResBlock::new(w[3], w[3], 1, n, device),
            res5: ResBlock::new(w[3], w[4], 2, n, device),
            res5_1: ResBlock::new(w[4], w[4], 1, n, device),
            res6: ResBlock::new(w[4], w[5], 2, n, device),
            res6_1: ResBlock::new(w[5], w[5], 1, n, device),
        }
    }

    /// `[B, w2, H/8, W/8]` → features at 1/16, 1/32, 1/64.
    pub fn forward(&self, s8: Tensor<4>) -> DeepFeatures {
        let s16 = self.res4_1.forward(self.res4.forward(s8));
        let s32 = self.res5_1.forward(self.res5.forward(s16.clone()));
        let s64 = self.res6_1.forward(self.res6.forward(s32.clone()));
        DeepFeatures { s16, s32, s64 }
    }
}

/// The matching branch to 1/8.
#[derive(Module, Debug)]
pub(crate) struct StereoEncoder {
    pub trunk: Trunk,
    pub redirect: ConvAct,
    pub res3_1: ResBlock,
    #[module(skip)]
    pub candidates: usize,
}

impl StereoEncoder {
    pub fn new(c: &SdNetConfig, device: &Device) -> Self {
        let candidates = c.max_disp / 8;
        StereoEncoder {
            trunk: Trunk::new(c, device),
            redirect: ConvAct::new([c.widths[2], c.redirect], 1, 1, device),
            res3_1: ResBlock::new(c.redirect + candidates, c.widths[2], 1, c.norm, device),
            candidates,
        }
    }

    /// Two `[B, 3, H, W]` views → the left view's features.
    pub fn forward(&self, left: Tensor<4>, right: Tensor<4>) -> Shallow {
        let b = left.dims()[0];
        // One trunk pass over both views.
        let (s2, s4, s8) = self.trunk.forward(Tensor::cat(vec![left, right], 0));
        let (l8, r8) = (s8.clone().narrow(0, 0, b), s8.narrow(0, b, b));
        let corr = correlation(l8.clone(), r8, self.candidates);
        let x8 = Tensor::cat(vec![self.redirect.forward(l8), corr], 1);
        Shallow {
            s2: s2.narrow(0, 0, b),
            s4: s4.narrow(0, 0, b),
            s8: self.res3_1.forward(x8),
        }
    }
}

/// The dehazing branch to 1/8.
#[derive(Module, Debug)]
pub(crate) struct DehazeEncoder {
    pub trunk: Trunk,
    pub res3_1: ResBlock,
}

impl DehazeEncoder {
    pub fn new(c: &SdNetConfig, device: &Device) -> Self {
        DehazeEncoder {
            trunk: Trunk::new(c, device),
            res3_1: ResBlock::new(c.widths[2], c.widths[2], 1, c.norm, device),
        }
    }

    /// `[B, 3, H, W]` foggy left view → its features.
    pub fn forward(&self, left: Tensor<4>) -> Shallow {
        let (s2, s4, s8) = self.trunk.forward(left);
        Shallow {
            s2,
            s4,
            s8: self.res3_1.forward(s8),
        }
    }
}
