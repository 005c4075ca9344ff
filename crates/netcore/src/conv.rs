//! The 2-D convolution every network uses: the backend's conv2d, except in training for convs
//! with at most 16 output channels on a batch of at most 4, which are computed as im2col
//! (strided slices) times a matrix. burn derives the weight gradient of conv2d as a convolution whose input
//! channels are the batch and whose kernel is the whole output map; with a batch ≤ 4 and ≤ 16
//! outputs burn-flex runs that on its direct "small-channel" path, which made the backward pass
//! 4–5× the forward on the tiny network here (see docs/cfdnet.md).

use burn::module::Param;
use burn::nn::conv::Conv2dConfig;
use burn::nn::{Initializer, PaddingConfig2d};
use burn::prelude::*;
use burn::tensor::Slice;
use burn::tensor::module::conv2d;
use burn::tensor::ops::{ConvOptions, PadMode};

/// A k×k convolution with symmetric zero padding and a bias.
#[derive(Module, Debug)]
pub struct Conv {
    pub weight: Param<Tensor<4>>,
    pub bias: Option<Param<Tensor<1>>>,
    #[module(skip)]
    pub stride: usize,
    #[module(skip)]
    pub padding: usize,
}

impl Conv {
    /// `init`: `None` for PyTorch's default (Kaiming-uniform, a = √5), or an initializer.
    pub fn new(
        channels: [usize; 2],
        kernel: usize,
        stride: usize,
        init: Option<Initializer>,
        device: &Device,
    ) -> Self {
        let p = kernel / 2;
        let mut cfg = Conv2dConfig::new(channels, [kernel, kernel])
            .with_stride([stride, stride])
            .with_padding(PaddingConfig2d::Explicit(p, p, p, p));
        if let Some(i) = init {
            cfg = cfg.with_initializer(i);
        }
        let c = cfg.init(device);
        Conv {
            weight: c.weight,
            bias: c.bias,
            stride,
            padding: p,
        }
    }

    /// `[B, Cin, H, W] → [B, Cout, ⌊(H + 2p − k)/s⌋ + 1, …]`
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let w = self.weight.val();
        let b = self.bias.as_ref().map(|b| b.val());
        // burn-flex's small-channel path takes a weight-gradient conv with ≤ 16 outputs and a
        // batch ≤ 4; past that batch its own conv2d is faster (AOD-Net, batch 16: 0.63 s a step
        // against 1.03 s through im2col).
        if w.is_require_grad() && w.dims()[0] <= 16 && x.dims()[0] <= 4 {
            im2col_conv(x, w, b, self.stride, self.padding)
        } else {
            let (s, p) = (self.stride, self.padding);
            conv2d(x, w, b, ConvOptions::new([s, s], [p, p], [1, 1], 1))
        }
    }
}

/// The same convolution as strided slices of the padded input, stacked, times the weights.
pub fn im2col_conv(
    x: Tensor<4>,
    w: Tensor<4>,
    bias: Option<Tensor<1>>,
    stride: usize,
    pad: usize,
) -> Tensor<4> {
    let [b, c, h, wd] = x.dims();
    let [o, _, k, _] = w.dims();
    let ho = (h + 2 * pad - k) / stride + 1;
    let wo = (wd + 2 * pad - k) / stride + 1;
    let xp = if pad > 0 {
        x.pad((pad, pad, pad, pad), PadMode::Constant(0.0))
    } else {
        x
    };
    let cols = if k == 1 && stride == 1 {
        xp.reshape([b, c, ho * wo])
    } else {
        let full = |n: usize| Slice::new(0, Some(n as isize), 1);
        let mut taps = Vec::with_capacity(k * k);
        for ki in 0..k {
            for kj in 0..k {
                let ys = Slice::new(
                    ki as isize,
                    Some((ki + stride * (ho - 1) + 1) as isize),
                    stride as isize,
                );
                let xs = Slice::new(
                    kj as isize,
                    Some((kj + stride * (wo - 1) + 1) as isize),
                    stride as isize,
                );
                taps.push(xp.clone().slice([full(b), full(c), ys, xs]));
            }
        }
        // [B, C, k·k, ho, wo]: the weight's (c, ki, kj) order.
        Tensor::stack::<5>(taps, 2).reshape([b, c * k * k, ho * wo])
    };
    let y = w
        .reshape([1, o, c * k * k])
        .expand([b, o, c * k * k])
        .matmul(cols);
    let y = y.reshape([b, o, ho, wo]);
    match bias {
        Some(bb) => y + bb.reshape([1, o, 1, 1]),
        None => y,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn im2col_equals_the_backend_convolution() {
        let dev = Device::flex();
        dev.seed(1);
        for (k, s, cin, cout, h, w) in [
            (3, 1, 3, 4, 7, 9),
            (3, 2, 2, 5, 8, 11),
            (7, 2, 3, 2, 12, 10),
            (1, 1, 4, 3, 5, 6),
            (1, 2, 4, 3, 5, 6),
        ] {
            let c = Conv::new([cin, cout], k, s, None, &dev);
            let x: Tensor<4> = Tensor::random(
                [2, cin, h, w],
                burn::tensor::Distribution::Normal(0.0, 1.0),
                &dev,
            );
            let want = c.forward(x.clone());
            let got = im2col_conv(
                x,
                c.weight.val(),
                c.bias.as_ref().map(|b| b.val()),
                s,
                k / 2,
            );
            assert_eq!(got.dims(), want.dims());
            let e: f32 = (got - want).abs().max().into_scalar();
            assert!(e < 1e-4, "k{k} s{s}: {e}");
        }
    }
}
