//! The decoders of SDNet and SSMDNet, DispNet style: each stage a deconvolution, the encoder's
//! skip features and a 3×3 conv, up to full resolution. The disparity decoder predicts at 1/8,
//! 1/4, 1/2 and 1/1 (ReLU), each prediction upsampled ×2, doubled and fed to the next stage; its
//! mirror, on the dehazing encoder's skips, ends in a sigmoid transmission map. SDNet's start at
//! 1/64 (six stages), SSMDNet's at the 1/16 output of its U-Net (the last four).

use crate::blocks::{ConvAct, Deconv, head, upsample2};
use crate::config::SdNetConfig;
use crate::encoder::{DeepFeatures, Shallow};
use burn::prelude::*;
use burn::tensor::activation::{relu, sigmoid};
use netcore::conv::Conv;

/// Deconvolution, concatenation with the skip (and the upsampled disparity), 3×3 conv.
#[derive(Module, Debug)]
pub(crate) struct Stage {
    pub up: Deconv,
    pub iconv: ConvAct,
}

impl Stage {
    pub fn new(cin: usize, cout: usize, skip: usize, extra: usize, device: &Device) -> Self {
        Stage {
            up: Deconv::new([cin, cout], device),
            iconv: ConvAct::new([cout + skip + extra, cout], 3, 1, device),
        }
    }

    /// `x` at scale s and the skips at s/2 → features at s/2.
    pub fn forward(&self, x: Tensor<4>, mut skips: Vec<Tensor<4>>) -> Tensor<4> {
        skips.insert(0, self.up.forward(x));
        self.iconv.forward(Tensor::cat(skips, 1))
    }
}

/// Which output a decoder produces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Output {
    Disparity,
    Transmission,
}

/// Where a decoder starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Start {
    /// SDNet: both encoders' 1/64 features, concatenated.
    Bottom,
    /// SSMDNet: its U-Net's 1/16 features.
    Sixteenth,
}

/// Stages to 1/1; heads at the last four (disparity) or the last (transmission).
#[derive(Module, Debug)]
pub(crate) struct Decoder {
    pub stages: Vec<Stage>,
    pub heads: Vec<Conv>,
}

impl Decoder {
    pub fn new(c: &SdNetConfig, output: Output, start: Start, device: &Device) -> Self {
        let w = c.widths;
        let disp = usize::from(output == Output::Disparity);
        let half = w[0] / 2;
        let mut stages = vec![];
        if start == Start::Bottom {
            stages.push(Stage::new(2 * w[5], w[4], w[4], 0, device)); // 1/32
            stages.push(Stage::new(w[4], w[3], w[3], 0, device)); // 1/16
        }
        stages.push(Stage::new(w[3], w[2], w[2], 0, device)); // 1/8
        stages.push(Stage::new(w[2], w[1], w[1], disp, device)); // 1/4
        stages.push(Stage::new(w[1], w[0], w[0], disp, device)); // 1/2
        stages.push(Stage::new(w[0], half, 0, disp, device)); // 1/1
        let heads = match output {
            Output::Disparity => vec![
                head(w[2], 1.0, device),
                head(w[1], 1.0, device),
                head(w[0], 1.0, device),
                head(half, 1.0, device),
            ],
            Output::Transmission => vec![head(half, 0.0, device)],
        };
        Decoder { stages, heads }
    }

    /// `x` (SDNet: `[B, 2·w5, H/64, W/64]` with `deep`; SSMDNet: `[B, w3, H/16, W/16]`) and an
    /// encoder's skips → the disparities at 1/8, 1/4, 1/2, 1/1 (`[B, 1, H/s, W/s]`, in pixels
    /// of their scale), or the transmission `[B, 1, H, W]` in (0, 1).
    pub fn forward(
        &self,
        x: Tensor<4>,
        shallow: &Shallow,
        deep: Option<&DeepFeatures>,
    ) -> Vec<Tensor<4>> {
        let mut skips: Vec<Option<Tensor<4>>> = vec![];
        if let Some(d) = deep {
            skips.push(Some(d.s32.clone()));
            skips.push(Some(d.s16.clone()));
        }
        skips.extend([
            Some(shallow.s8.clone()),
            Some(shallow.s4.clone()),
            Some(shallow.s2.clone()),
            None,
        ]);
        let transmission = self.heads.len() == 1;
        // The stage that reaches 1/8 comes four from the end.
        let first_pred = self.stages.len() - 4;
        let mut x = x;
        let mut preds: Vec<Tensor<4>> = vec![];
        for (i, (stage, skip)) in self.stages.iter().zip(skips).enumerate() {
            let mut inputs: Vec<Tensor<4>> = skip.into_iter().collect();
            if let Some(p) = preds.last().filter(|_| !transmission) {
                inputs.push(upsample2(p.clone()) * 2.0);
            }
            x = stage.forward(x, inputs);
            if !transmission && i >= first_pred {
                preds.push(relu(self.heads[i - first_pred].forward(x.clone())));
            }
        }
        if transmission {
            vec![sigmoid(self.heads[0].forward(x))]
        } else {
            preds
        }
    }
}
