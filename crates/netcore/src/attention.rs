//! FFA-Net's feature attention (Qin et al. 2020, Fig. 3), as `net/models/FFA.py` builds it:
//! channel attention (global average pool, 1×1 C→C/8, ReLU, 1×1 C/8→C, sigmoid) and pixel
//! attention (1×1 C→C/8, ReLU, 1×1 C/8→1, sigmoid), each multiplying its input, and FFA-Net's
//! basic block around them (FFA-Net's groups and SSMDNet's fusion are made of it).

use crate::conv::Conv;
use burn::prelude::*;
use burn::tensor::activation::{relu, sigmoid};

/// Channel attention: `x · σ(W2 ReLU(W1 avgpool(x)))`.
#[derive(Module, Debug)]
pub struct ChannelAttention {
    /// The 1×1 conv to the hidden width.
    pub down: Conv,
    /// The 1×1 conv back to the input's channels.
    pub up: Conv,
}

impl ChannelAttention {
    /// `hidden` channels between the two 1×1 convs: C/8 in the blocks; the fusion of the groups
    /// uses its own (dim·3 → dim/16).
    pub fn new(channels: usize, hidden: usize, device: &Device) -> Self {
        ChannelAttention {
            down: Conv::new([channels, hidden], 1, 1, None, device),
            up: Conv::new([hidden, channels], 1, 1, None, device),
        }
    }

    /// The weights alone, `[B, C, 1, 1]`.
    pub fn weights(&self, x: Tensor<4>) -> Tensor<4> {
        let pooled = x.mean_dim(3).mean_dim(2);
        sigmoid(self.up.forward(relu(self.down.forward(pooled))))
    }

    /// `[B, C, H, W] → [B, C, H, W]`
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let w = self.weights(x.clone());
        x * w
    }
}

/// Pixel attention: `x · σ(W2 ReLU(W1 x))`, one weight per pixel.
#[derive(Module, Debug)]
pub struct PixelAttention {
    /// The 1×1 conv to `channels / 8`.
    pub down: Conv,
    /// The 1×1 conv to one weight per pixel.
    pub up: Conv,
}

impl PixelAttention {
    /// Its hidden width is `channels / 8`, as FFA-Net's.
    pub fn new(channels: usize, device: &Device) -> Self {
        PixelAttention {
            down: Conv::new([channels, channels / 8], 1, 1, None, device),
            up: Conv::new([channels / 8, 1], 1, 1, None, device),
        }
    }

    /// `[B, C, H, W] → [B, C, H, W]`
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let w = sigmoid(self.up.forward(relu(self.down.forward(x.clone()))));
        x * w
    }
}

/// FFA-Net's basic block: `x + PA(CA(conv2(x + ReLU(conv1 x))))`.
#[derive(Module, Debug)]
pub struct FfaBlock {
    /// The first 3×3 conv (its ReLU output is added to the input).
    pub conv1: Conv,
    /// The second 3×3 conv, before the attention.
    pub conv2: Conv,
    /// Channel attention.
    pub calayer: ChannelAttention,
    /// Pixel attention.
    pub palayer: PixelAttention,
}

impl FfaBlock {
    /// `dim` channels in and out; its attention layers reduce to `dim / 8`.
    pub fn new(dim: usize, device: &Device) -> Self {
        FfaBlock {
            conv1: Conv::new([dim, dim], 3, 1, None, device),
            conv2: Conv::new([dim, dim], 3, 1, None, device),
            calayer: ChannelAttention::new(dim, dim / 8, device),
            palayer: PixelAttention::new(dim, device),
        }
    }

    /// `[B, C, H, W] → [B, C, H, W]`
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let res = relu(self.conv1.forward(x.clone())) + x.clone();
        let res = self
            .palayer
            .forward(self.calayer.forward(self.conv2.forward(res)));
        res + x
    }
}
