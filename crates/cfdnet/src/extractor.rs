//! Feature and context encoders (RAFT-Stereo's `core/extractor.py`): residual blocks with a
//! choice of normalisation, the matching-feature encoder (`fnet`) and the multi-level context
//! encoder (`cnet`) with one hidden-state and one context head per GRU level.

use crate::config::{NormKind, RaftStereoConfig};
use crate::conv::Conv;
use crate::norm::{Init, Norm, conv};
use burn::prelude::*;
use burn::tensor::activation::relu;

/// The 1×1 shortcut of a block that changes resolution or width (`downsample.0`, `.1`).
#[derive(Module, Debug)]
pub struct Shortcut {
    pub(crate) conv: Conv,
    pub(crate) norm: Norm,
}

/// conv3×3 → norm → ReLU → conv3×3 → norm → ReLU, plus the (projected) input, then ReLU.
#[derive(Module, Debug)]
pub struct ResidualBlock {
    pub(crate) conv1: Conv,
    pub(crate) norm1: Norm,
    pub(crate) conv2: Conv,
    pub(crate) norm2: Norm,
    pub(crate) downsample: Option<Shortcut>,
}

impl ResidualBlock {
    pub(crate) fn new(
        cin: usize,
        cout: usize,
        norm: NormKind,
        stride: usize,
        device: &Device,
    ) -> Self {
        let downsample = (stride != 1 || cin != cout).then(|| Shortcut {
            conv: conv([cin, cout], 1, stride, Init::Encoder, device),
            norm: Norm::new(norm, cout, device),
        });
        ResidualBlock {
            conv1: conv([cin, cout], 3, stride, Init::Encoder, device),
            norm1: Norm::new(norm, cout, device),
            conv2: conv([cout, cout], 3, 1, Init::Encoder, device),
            norm2: Norm::new(norm, cout, device),
            downsample,
        }
    }

    /// `[B, Cin, H, W] → [B, Cout, H/s, W/s]`
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let y = relu(self.norm1.forward(self.conv1.forward(x.clone())));
        let y = relu(self.norm2.forward(self.conv2.forward(y)));
        let x = match &self.downsample {
            Some(s) => s.norm.forward(s.conv.forward(x)),
            None => x,
        };
        relu(x + y)
    }
}

fn stage(
    cin: usize,
    cout: usize,
    norm: NormKind,
    stride: usize,
    device: &Device,
) -> Vec<ResidualBlock> {
    vec![
        ResidualBlock::new(cin, cout, norm, stride, device),
        ResidualBlock::new(cout, cout, norm, 1, device),
    ]
}

fn run(blocks: &[ResidualBlock], mut x: Tensor<4>) -> Tensor<4> {
    for b in blocks {
        x = b.forward(x);
    }
    x
}

/// The trunk both encoders share in shape: a 7×7 stem and three two-block stages.
#[derive(Module, Debug)]
pub struct Trunk {
    pub(crate) conv1: Conv,
    pub(crate) norm1: Norm,
    pub(crate) layer1: Vec<ResidualBlock>,
    pub(crate) layer2: Vec<ResidualBlock>,
    pub(crate) layer3: Vec<ResidualBlock>,
}

impl Trunk {
    fn new(cfg: &RaftStereoConfig, norm: NormKind, device: &Device) -> Self {
        let [c1, c2, c3] = [
            cfg.encoder_dims[0],
            cfg.encoder_dims[1],
            cfg.encoder_dims[2],
        ];
        let k = cfg.n_downsample;
        Trunk {
            conv1: conv([3, c1], 7, 1 + usize::from(k > 2), Init::Encoder, device),
            norm1: Norm::new(norm, c1, device),
            layer1: stage(c1, c1, norm, 1, device),
            layer2: stage(c1, c2, norm, 1 + usize::from(k > 1), device),
            layer3: stage(c2, c3, norm, 1 + usize::from(k > 0), device),
        }
    }

    /// `[B, 3, H, W] → [B, C3, H/2^K, W/2^K]`
    fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let x = relu(self.norm1.forward(self.conv1.forward(x)));
        run(&self.layer3, run(&self.layer2, run(&self.layer1, x)))
    }
}

/// The matching-feature encoder (`fnet`): trunk, then a 1×1 conv to `feature_dim`.
#[derive(Module, Debug)]
pub struct FeatureEncoder {
    pub(crate) trunk: Trunk,
    /// The final 1×1 conv, trunk width → `feature_dim`.
    pub conv2: Conv,
}

impl FeatureEncoder {
    pub(crate) fn new(cfg: &RaftStereoConfig, device: &Device) -> Self {
        FeatureEncoder {
            trunk: Trunk::new(cfg, cfg.feature_norm, device),
            conv2: conv(
                [cfg.encoder_dims[2], cfg.feature_dim],
                1,
                1,
                Init::Encoder,
                device,
            ),
        }
    }

    /// `[B, 3, H, W] → [B, feature_dim, H/2^K, W/2^K]`. Callers batch both views (and both
    /// domains) into one call, as RAFT-Stereo does; instance norm keeps samples independent.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        self.conv2.forward(self.trunk.forward(x))
    }
}

/// A context head of the two finer levels: a residual block and a 3×3 conv.
#[derive(Module, Debug)]
pub struct ContextHead {
    pub(crate) res: ResidualBlock,
    pub(crate) conv: Conv,
}

impl ContextHead {
    fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        self.conv.forward(self.res.forward(x))
    }
}

/// The hidden-state (index 0) and context (index 1) maps of one GRU level.
pub struct ContextLevel {
    /// `[B, hidden_l, H_l, W_l]`, before the tanh that makes it the GRU's initial state.
    pub hidden: Tensor<4>,
    /// Same shape, before the ReLU and `context_zqr_convs` that make it the gate biases.
    pub context: Tensor<4>,
}

/// The shared-backbone head that turns the context trunk into matching features (`conv2`).
#[derive(Module, Debug)]
pub struct SharedFeatureHead {
    pub(crate) res: ResidualBlock,
    pub(crate) conv: Conv,
}

/// The multi-level context encoder (`cnet`). Only the levels the GRUs use are built.
#[derive(Module, Debug)]
pub struct ContextEncoder {
    pub(crate) trunk: Trunk,
    pub(crate) layer4: Vec<ResidualBlock>,
    pub(crate) layer5: Vec<ResidualBlock>,
    pub(crate) outputs08: Vec<ContextHead>,
    pub(crate) outputs16: Vec<ContextHead>,
    pub(crate) outputs32: Vec<Conv>,
    pub(crate) conv2: Option<SharedFeatureHead>,
}

impl ContextEncoder {
    pub(crate) fn new(cfg: &RaftStereoConfig, device: &Device) -> Self {
        let c = cfg.encoder_dims[2];
        let norm = cfg.context_norm;
        let n = cfg.n_gru_layers;
        let h = &cfg.hidden_dims;
        let head = |dim: usize| ContextHead {
            res: ResidualBlock::new(c, c, norm, 1, device),
            conv: conv([c, dim], 3, 1, Init::Encoder, device),
        };
        ContextEncoder {
            trunk: Trunk::new(cfg, norm, device),
            layer4: if n > 1 {
                stage(c, c, norm, 2, device)
            } else {
                vec![]
            },
            layer5: if n > 2 {
                stage(c, c, norm, 2, device)
            } else {
                vec![]
            },
            outputs08: vec![head(h[0]), head(h[0])],
            outputs16: if n > 1 {
                vec![head(h[1]), head(h[1])]
            } else {
                vec![]
            },
            outputs32: if n > 2 {
                vec![
                    conv([c, h[2]], 3, 1, Init::Encoder, device),
                    conv([c, h[2]], 3, 1, Init::Encoder, device),
                ]
            } else {
                vec![]
            },
            conv2: cfg.shared_backbone.then(|| SharedFeatureHead {
                res: ResidualBlock::new(c, c, NormKind::Instance, 1, device),
                conv: conv([c, cfg.feature_dim], 3, 1, Init::Encoder, device),
            }),
        }
    }

    /// `[B, 3, H, W]` → per level, finest first: raw head outputs `[B, hidden_l, H_l, W_l]`.
    pub fn forward(&self, x: Tensor<4>) -> Vec<ContextLevel> {
        self.heads(self.trunk.forward(x))
    }

    fn heads(&self, x: Tensor<4>) -> Vec<ContextLevel> {
        let pair = |heads: &[ContextHead], x: &Tensor<4>| ContextLevel {
            hidden: heads[0].forward(x.clone()),
            context: heads[1].forward(x.clone()),
        };
        let mut out = vec![pair(&self.outputs08, &x)];
        if self.outputs16.is_empty() {
            return out;
        }
        let y = run(&self.layer4, x);
        out.push(pair(&self.outputs16, &y));
        if self.outputs32.is_empty() {
            return out;
        }
        let z = run(&self.layer5, y);
        out.push(ContextLevel {
            hidden: self.outputs32[0].forward(z.clone()),
            context: self.outputs32[1].forward(z),
        });
        out
    }

    /// Shared backbone: the trunk runs on both views `[2B, 3, H, W]`; the heads see the left
    /// half, `conv2` turns the whole trunk output into matching features `[2B, F, h, w]`.
    pub fn forward_shared(&self, both: Tensor<4>) -> (Vec<ContextLevel>, Tensor<4>) {
        let v = self.trunk.forward(both);
        let b = v.dims()[0] / 2;
        let levels = self.heads(v.clone().narrow(0, 0, b));
        let head = self
            .conv2
            .as_ref()
            .expect("forward_shared needs a shared-backbone context encoder");
        (levels, head.conv.forward(head.res.forward(v)))
    }
}
