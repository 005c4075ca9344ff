//! RAFT-Stereo assembled from its parts, with the optional attentive converter on the matching
//! features: encoders → converter → correlation pyramid → iterated GRU updates → convex
//! upsampling. Internally the network predicts the x-flow from left to right, −disparity, as
//! RAFT-Stereo does; everything it returns is positive disparity.

use crate::config::RaftStereoConfig;
use crate::conv::Conv;
use crate::converter::Converter;
use crate::corr::CorrPyramid;
use crate::extractor::{ContextEncoder, FeatureEncoder};
use crate::norm::{Init, conv};
use crate::update::{GateBias, Levels, UpdateBlock};
use crate::upsample::convex_upsample;
use burn::prelude::*;
use burn::tensor::activation::{relu, tanh};

/// RAFT-Stereo with the optional converter: a student (or plain RAFT-Stereo), and the network
/// inside the teacher. Field names are the module paths in the weight files.
#[derive(Module, Debug)]
pub struct RaftStereo {
    /// `None` with a shared backbone, where `cnet` yields the matching features too.
    pub fnet: Option<FeatureEncoder>,
    /// GRU initial states and context, per level (and the shared trunk when there is one).
    pub cnet: ContextEncoder,
    pub(crate) context_zqr_convs: Vec<Conv>,
    pub(crate) update_block: UpdateBlock,
    pub(crate) converter: Option<Converter>,
    #[module(skip)]
    pub(crate) config: RaftStereoConfig,
}

/// Matching features of a batch of views: as encoded (F) and after the converter (F̃; the same
/// tensor when there is no converter).
#[derive(Clone, Debug)]
pub struct Features {
    /// F, `[N, feature_dim, H/f, W/f]`: the contrastive loss's negative.
    pub raw: Tensor<4>,
    /// F̃, same shape: what is matched and distilled.
    pub converted: Tensor<4>,
}

/// What the GRUs start from: hidden states `tanh(head0)` and gate biases from `relu(head1)`,
/// finest level first.
#[derive(Clone, Debug)]
pub struct Context {
    /// `[B, hidden_l, H_l, W_l]` per level.
    pub net: Vec<Tensor<4>>,
    /// Fixed for all iterations, one per level.
    pub bias: Vec<GateBias>,
}

/// The output of the iterations.
#[derive(Clone, Debug)]
pub struct Refined {
    /// Full-resolution disparity `[B, 1, H, W]` after each upsampled iteration (every one in
    /// training mode, the last one in test mode).
    pub disparities: Vec<Tensor<4>>,
    /// Disparity at 1/2^K after the last iteration, `[B, 1, H/f, W/f]`, in coarse pixels × 1
    /// (not scaled by the factor), as RAFT-Stereo's `coords1 − coords0`.
    pub low: Tensor<4>,
}

/// Maps images from 0…255 to −1…1, as RAFT-Stereo's forward does.
pub fn normalize(img: Tensor<4>) -> Tensor<4> {
    img.mul_scalar(2.0 / 255.0).sub_scalar(1.0)
}

impl RaftStereo {
    /// Fresh weights: Kaiming-normal in the encoders, PyTorch's default elsewhere.
    pub fn new(cfg: &RaftStereoConfig, device: &Device) -> Self {
        let h = &cfg.hidden_dims;
        RaftStereo {
            fnet: (!cfg.shared_backbone).then(|| FeatureEncoder::new(cfg, device)),
            cnet: ContextEncoder::new(cfg, device),
            context_zqr_convs: (0..cfg.n_gru_layers)
                .map(|l| conv([h[l], 3 * h[l]], 3, 1, Init::Default, device))
                .collect(),
            update_block: UpdateBlock::new(cfg, device),
            converter: Converter::new(
                cfg.converter,
                cfg.feature_dim,
                cfg.converter_reduction,
                device,
            ),
            config: cfg.clone(),
        }
    }

    /// Applies the converter (identity without one).
    pub fn convert(&self, raw: Tensor<4>) -> Tensor<4> {
        match &self.converter {
            Some(c) => c.forward(raw),
            None => raw,
        }
    }

    /// Matching features of normalised views `[N, 3, H, W]` → `[N, F, H/f, W/f]`.
    pub fn features(&self, views: Tensor<4>) -> Features {
        let raw = match &self.fnet {
            Some(f) => f.forward(views),
            None => self.cnet.forward_shared(views).1,
        };
        Features {
            converted: self.convert(raw.clone()),
            raw,
        }
    }

    /// Context of the normalised left view `[B, 3, H, W]`.
    pub fn context(&self, left: Tensor<4>) -> Context {
        self.context_from(self.cnet.forward(left))
    }

    fn context_from(&self, levels: Vec<crate::extractor::ContextLevel>) -> Context {
        let mut net = Vec::new();
        let mut bias = Vec::new();
        for (lvl, zqr) in levels.into_iter().zip(&self.context_zqr_convs) {
            net.push(tanh(lvl.hidden));
            let g = zqr.forward(relu(lvl.context));
            let c = g.dims()[1] / 3;
            let mut parts = g.split(c, 1).into_iter();
            let (z, r, q) = (
                parts.next().expect("three gates"),
                parts.next().expect("three gates"),
                parts.next().expect("three gates"),
            );
            bias.push(GateBias { z, r, q });
        }
        Context { net, bias }
    }

    /// Context and matching features of a normalised pair in one pass (`[B, 3, H, W]` each):
    /// with a shared backbone the trunk runs once on both views.
    pub fn encode(&self, left: Tensor<4>, right: Tensor<4>) -> (Context, Features) {
        let both = Tensor::cat(vec![left.clone(), right], 0);
        match &self.fnet {
            Some(f) => {
                let raw = f.forward(both);
                let ctx = self.context(left);
                (
                    ctx,
                    Features {
                        converted: self.convert(raw.clone()),
                        raw,
                    },
                )
            }
            None => {
                let (levels, raw) = self.cnet.forward_shared(both);
                (
                    self.context_from(levels),
                    Features {
                        converted: self.convert(raw.clone()),
                        raw,
                    },
                )
            }
        }
    }

    /// Runs `iters` updates from zero disparity with matching features `f1`, `f2`
    /// (`[B, F, h, w]`). `test_mode` upsamples only the last iteration.
    pub fn refine(
        &self,
        f1: Tensor<4>,
        f2: Tensor<4>,
        ctx: Context,
        iters: usize,
        test_mode: bool,
    ) -> Refined {
        let cfg = &self.config;
        let [b, _, h, w] = f1.dims();
        let device = f1.device();
        let pyramid = CorrPyramid::new(f1, f2, cfg.corr_levels, cfg.corr_radius);
        let coords0: Tensor<3> = Tensor::<1, burn::tensor::Int>::arange(0..w as i64, &device)
            .float()
            .reshape([1, 1, w])
            .expand([b, h, w]);
        let mut coords1 = coords0.clone();
        let mut net = ctx.net;
        let n = cfg.n_gru_layers;
        let mut disparities = Vec::new();
        let zeros = Tensor::<4>::zeros([b, 1, h, w], &device);
        for itr in 0..iters {
            coords1 = coords1.detach();
            let corr = pyramid.lookup(coords1.clone());
            let flow_x = (coords1.clone() - coords0.clone()).unsqueeze_dim::<4>(1);
            let flow = Tensor::cat(vec![flow_x, zeros.clone()], 1);
            if cfg.slow_fast_gru {
                if n == 3 {
                    let only_coarse = Levels {
                        fine: false,
                        mid: false,
                        coarse: true,
                    };
                    self.update_block
                        .step(&mut net, &ctx.bias, None, only_coarse);
                }
                if n >= 2 {
                    let coarse_mid = Levels {
                        fine: false,
                        mid: true,
                        coarse: n == 3,
                    };
                    self.update_block
                        .step(&mut net, &ctx.bias, None, coarse_mid);
                }
            }
            let all = Levels {
                fine: true,
                mid: n >= 2,
                coarse: n == 3,
            };
            self.update_block
                .step(&mut net, &ctx.bias, Some((flow, corr)), all);
            let (mask, delta) = self.update_block.heads(net[0].clone());
            // Only Δx moves the match: the y component is projected out (epipolar line).
            coords1 = coords1 + delta.narrow(1, 0, 1).squeeze_dim::<3>(1);
            if test_mode && itr + 1 < iters {
                continue;
            }
            let flow_x = (coords1.clone() - coords0.clone()).unsqueeze_dim::<4>(1);
            disparities.push(convex_upsample(flow_x, mask, cfg.factor()).neg());
        }
        let low = (coords1 - coords0).unsqueeze_dim::<4>(1).neg();
        Refined { disparities, low }
    }

    /// Disparity of 0…255 images `[B, 3, H, W]` whose sides are multiples of 2^(K+3) (the
    /// inference wrapper pads).
    pub fn forward(
        &self,
        left: Tensor<4>,
        right: Tensor<4>,
        iters: usize,
        test_mode: bool,
    ) -> Refined {
        let (ctx, feats) = self.encode(normalize(left), normalize(right));
        let b = feats.converted.dims()[0] / 2;
        let f1 = feats.converted.clone().narrow(0, 0, b);
        let f2 = feats.converted.narrow(0, b, b);
        self.refine(f1, f2, ctx, iters, test_mode)
    }
}
