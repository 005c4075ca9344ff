//! SDNet's decoders, DispNet style: from the two encoders' concatenated 1/64 features up to full
//! resolution, each stage a deconvolution, the encoder's skip features and a 3×3 conv. The
//! disparity decoder predicts at 1/8, 1/4, 1/2 and 1/1 (ReLU), each prediction upsampled ×2,
//! doubled and fed to the next stage; its mirror, on the dehazing encoder's skips, ends in a
//! sigmoid transmission map.

use crate::blocks::{ConvAct, Deconv, head, upsample2};
use crate::config::SdNetConfig;
use crate::encoder::Features;
use burn::prelude::*;
use burn::tensor::activation::{relu, sigmoid};
use netcore::conv::Conv;

/// Deconvolution, concatenation with the skip (and the upsampled disparity), 3×3 conv.
#[derive(Module, Debug)]
pub struct Stage {
    pub up: Deconv,
    pub iconv: ConvAct,
}

impl Stage {
    fn new(cin: usize, cout: usize, skip: usize, extra: usize, device: &Device) -> Self {
        Stage {
            up: Deconv::new([cin, cout], device),
            iconv: ConvAct::new([cout + skip + extra, cout], 3, 1, device),
        }
    }

    fn forward(&self, x: Tensor<4>, mut skips: Vec<Tensor<4>>) -> Tensor<4> {
        skips.insert(0, self.up.forward(x));
        self.iconv.forward(Tensor::cat(skips, 1))
    }
}

/// Which output a decoder produces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Output {
    Disparity,
    Transmission,
}

/// Six stages from 1/64 to 1/1; heads at the last four (disparity) or the last (transmission).
#[derive(Module, Debug)]
pub struct Decoder {
    pub stages: Vec<Stage>,
    pub heads: Vec<Conv>,
}

impl Decoder {
    pub fn new(c: &SdNetConfig, output: Output, device: &Device) -> Self {
        let w = c.widths;
        let disp = usize::from(output == Output::Disparity);
        let half = w[0] / 2;
        let stages = vec![
            Stage::new(2 * w[5], w[4], w[4], 0, device), // 1/32
            Stage::new(w[4], w[3], w[3], 0, device),     // 1/16
            Stage::new(w[3], w[2], w[2], 0, device),     // 1/8
            Stage::new(w[2], w[1], w[1], disp, device),  // 1/4
            Stage::new(w[1], w[0], w[0], disp, device),  // 1/2
            Stage::new(w[0], half, 0, disp, device),     // 1/1
        ];
        let heads = match output {
            Output::Disparity => vec![
                head(w[2], device),
                head(w[1], device),
                head(w[0], device),
                head(half, device),
            ],
            Output::Transmission => vec![head(half, device)],
        };
        Decoder { stages, heads }
    }

    /// `bottom [B, 2·w5, H/64, W/64]` and one encoder's skips → the disparities at 1/8, 1/4,
    /// 1/2, 1/1 (`[B, 1, H/s, W/s]`, in pixels of their scale), or the transmission
    /// `[B, 1, H, W]` in (0, 1).
    pub fn forward(&self, bottom: Tensor<4>, f: &Features) -> Vec<Tensor<4>> {
        let skips = [
            Some(f.s32.clone()),
            Some(f.s16.clone()),
            Some(f.s8.clone()),
            Some(f.s4.clone()),
            Some(f.s2.clone()),
            None,
        ];
        let transmission = self.heads.len() == 1;
        let mut x = bottom;
        let mut preds: Vec<Tensor<4>> = vec![];
        for (i, (stage, skip)) in self.stages.iter().zip(skips).enumerate() {
            let mut inputs: Vec<Tensor<4>> = skip.into_iter().collect();
            if let Some(p) = preds.last().filter(|_| !transmission) {
                inputs.push(upsample2(p.clone()) * 2.0);
            }
            x = stage.forward(x, inputs);
            if !transmission && i >= 2 {
                preds.push(relu(self.heads[i - 2].forward(x.clone())));
            }
        }
        if transmission {
            vec![sigmoid(self.heads[0].forward(x))]
        } else {
            preds
        }
    }
}
