//! FFA-Net (Qin et al. 2020, Fig. 2): a 3×3 head, three groups of basic blocks (local
//! residual + feature attention), attention-weighted fusion of the three groups' outputs,
//! pixel attention, a two-conv tail and the global residual, as `net/models/FFA.py` builds it.

use crate::config::{FFA_MEAN, FFA_STD, FfaConfig};
use burn::prelude::*;
use netcore::attention::{ChannelAttention, PixelAttention};
use netcore::conv::Conv;

/// Basic block (`netcore::attention`).
pub use netcore::attention::FfaBlock as Block;

/// Group: `blocks` basic blocks and a 3×3 conv, with the group's residual.
#[derive(Module, Debug)]
pub struct Group {
    pub(crate) blocks: Vec<Block>,
    pub(crate) tail: Conv,
}

impl Group {
    pub(crate) fn new(dim: usize, blocks: usize, device: &Device) -> Self {
        Group {
            blocks: (0..blocks).map(|_| Block::new(dim, device)).collect(),
            tail: Conv::new([dim, dim], 3, 1, None, device),
        }
    }

    pub(crate) fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let mut h = x.clone();
        for b in &self.blocks {
            h = b.forward(h);
        }
        self.tail.forward(h) + x
    }
}

/// FFA-Net: the head `pre`, the groups, their fusion, pixel attention `palayer` and the tail
/// `post1`, `post2`, named as the official state dict names them.
#[derive(Module, Debug)]
pub struct FfaNet {
    pub(crate) pre: Conv,
    pub(crate) groups: Vec<Group>,
    /// Attention over the concatenated group outputs (3·dim → dim/16 → 3·dim).
    pub fusion: ChannelAttention,
    pub(crate) palayer: PixelAttention,
    pub(crate) post1: Conv,
    pub(crate) post2: Conv,
    #[module(skip)]
    pub(crate) dim: usize,
    /// Whether [`FfaNet::prepare`] normalises the input with [`crate::config::FFA_MEAN`] and
    /// [`crate::config::FFA_STD`] (the official model itself takes the input as given).
    #[module(skip)]
    pub normalize_input: bool,
}

impl FfaNet {
    pub(crate) fn new(cfg: &FfaConfig, device: &Device) -> Self {
        let d = cfg.dim;
        FfaNet {
            pre: Conv::new([3, d], 3, 1, None, device),
            groups: (0..cfg.groups)
                .map(|_| Group::new(d, cfg.blocks, device))
                .collect(),
            fusion: ChannelAttention::new(d * cfg.groups, d / 16, device),
            palayer: PixelAttention::new(d, device),
            post1: Conv::new([d, d], 3, 1, None, device),
            post2: Conv::new([d, 3], 3, 1, None, device),
            dim: d,
            normalize_input: cfg.normalize_input,
        }
    }

    /// The official pipeline's normalisation of the hazy input (when configured).
    pub fn prepare(&self, x: Tensor<4>) -> Tensor<4> {
        if !self.normalize_input {
            return x;
        }
        let dev = x.device();
        let mean = Tensor::<1>::from_floats(FFA_MEAN, &dev).reshape([1, 3, 1, 1]);
        let std = Tensor::<1>::from_floats(FFA_STD, &dev).reshape([1, 3, 1, 1]);
        (x - mean) / std
    }

    /// The network on an already prepared input: `[B, 3, H, W] → [B, 3, H, W]`.
    pub fn forward_prepared(&self, x1: Tensor<4>) -> Tensor<4> {
        let x = self.pre.forward(x1.clone());
        let mut outs = Vec::with_capacity(self.groups.len());
        let mut h = x;
        for g in &self.groups {
            h = g.forward(h);
            outs.push(h.clone());
        }
        let w = self.fusion.weights(Tensor::cat(outs.clone(), 1));
        let d = self.dim;
        let mut fused = None;
        for (i, o) in outs.into_iter().enumerate() {
            let t = w.clone().narrow(1, i * d, d) * o;
            fused = Some(match fused {
                Some(f) => f + t,
                None => t,
            });
        }
        let out = self.palayer.forward(fused.expect("three groups"));
        self.post2.forward(self.post1.forward(out)) + x1
    }

    /// `[B, 3, H, W]` hazy in 0…1 → dehazed.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        self.forward_prepared(self.prepare(x))
    }
}
