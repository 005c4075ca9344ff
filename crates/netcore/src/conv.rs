//! The 2-D convolution every network uses: the backend's conv2d, except
//! - in inference on burn's CPU backend (flex), where 3×3 stride-1 convolutions with at least
//!   [`WINOGRAD_MIN_CHANNELS`] channels on each side run the `kernels` crate's Winograd
//!   convolution ([`CpuConv`]: 4 multiply-adds per output and channel pair instead of 9;
//!   docs/cfdnet.md has the timings), and
//! - in training for convs with at most 16 output channels on a batch of at most 4, which are
//!   computed as im2col (strided slices) times a matrix. burn derives the weight gradient of
//!   conv2d as a convolution whose input channels are the batch and whose kernel is the whole
//!   output map; with a batch ≤ 4 and ≤ 16 outputs burn-flex runs that on its direct
//!   "small-channel" path, which made the backward pass 4–5× the forward on the tiny network
//!   here (see docs/cfdnet.md).

use burn::module::Param;
use burn::nn::conv::Conv2dConfig;
use burn::nn::{Initializer, PaddingConfig2d};
use burn::prelude::*;
use burn::tensor::Slice;
use burn::tensor::module::conv2d;
use burn::tensor::ops::{ConvOptions, PadMode};
use burn::tensor::{DType, TensorData};
use kernels::Nchw;
use std::sync::atomic::{AtomicU8, Ordering};

/// Below this many input or output channels burn-flex's own convolution is as fast: the
/// transforms, not the products, dominate.
pub const WINOGRAD_MIN_CHANNELS: usize = 16;

/// Which convolution inference on the CPU uses for the 3×3 stride-1 layers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CpuConv {
    /// burn-flex's own conv2d (im2col and a matrix product).
    Burn,
    /// Winograd F(2×2, 3×3): the default; a direct convolution's rounding, so the parity test
    /// against the official RAFT-Stereo keeps its bounds.
    WinogradF2,
    /// Winograd F(4×4, 3×3): fewer products, about 25× the rounding error (RAFT-Stereo's
    /// context features then miss the parity bounds by up to 2×).
    WinogradF4,
}

static CPU_CONV: AtomicU8 = AtomicU8::new(CpuConv::WinogradF2 as u8);

/// Sets the process's [`CpuConv`] (benchmarks compare them in one build).
pub fn set_cpu_conv(conv: CpuConv) {
    CPU_CONV.store(conv as u8, Ordering::Relaxed);
}

pub fn cpu_conv() -> CpuConv {
    match CPU_CONV.load(Ordering::Relaxed) {
        0 => CpuConv::Burn,
        1 => CpuConv::WinogradF2,
        _ => CpuConv::WinogradF4,
    }
}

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
        let tile = self.winograd_tile(&x);
        let [o, c, k, _] = self.weight.dims();
        let path = match tile {
            Some(kernels::winograd::Tile::F2) => "winograd-f2",
            Some(kernels::winograd::Tile::F4) => "winograd-f4",
            None if self.narrow_training(&x) => "im2col",
            None => "burn",
        };
        let kind = || format!("conv {k}×{k} s{} {path}", self.stride);
        crate::profile::timed(kind, x.dims(), [o, c, k, self.stride], || match tile {
            Some(tile) => self.winograd(x, tile),
            None => self.backend(x),
        })
    }

    /// burn-flex's small-channel path takes a weight-gradient conv with ≤ 16 outputs and a
    /// batch ≤ 4; past that batch its own conv2d is faster (AOD-Net, batch 16: 0.63 s a step
    /// against 1.03 s through im2col).
    fn narrow_training(&self, x: &Tensor<4>) -> bool {
        self.weight.is_require_grad() && self.weight.dims()[0] <= 16 && x.dims()[0] <= 4
    }

    /// burn's conv2d, or im2col for the narrow layers in training (see the module comment).
    fn backend(&self, x: Tensor<4>) -> Tensor<4> {
        let w = self.weight.val();
        let b = self.bias.as_ref().map(|b| b.val());
        if self.narrow_training(&x) {
            im2col_conv(x, w, b, self.stride, self.padding)
        } else {
            let (s, p) = (self.stride, self.padding);
            conv2d(x, w, b, ConvOptions::new([s, s], [p, p], [1, 1], 1))
        }
    }

    /// The Winograd tile where `kernels::winograd` applies: a 3×3 stride-1 padding-1
    /// convolution in inference (no autodiff) on burn-flex, in f32, with enough channels.
    fn winograd_tile(&self, x: &Tensor<4>) -> Option<kernels::winograd::Tile> {
        let tile = match cpu_conv() {
            CpuConv::Burn => return None,
            CpuConv::WinogradF2 => kernels::winograd::Tile::F2,
            CpuConv::WinogradF4 => kernels::winograd::Tile::F4,
        };
        let [o, c, kh, kw] = self.weight.dims();
        let device = x.device();
        let applies = (kh, kw, self.stride, self.padding) == (3, 3, 1, 1)
            && c.min(o) >= WINOGRAD_MIN_CHANNELS
            && !device.is_autodiff()
            && device == Device::flex()
            && x.dtype() == DType::F32
            && self.weight.val().dtype() == DType::F32;
        applies.then_some(tile)
    }

    /// The convolution through `kernels::winograd`. Taking `x` by value lets burn-flex hand
    /// over its buffer without a copy when nothing else holds it.
    fn winograd(&self, x: Tensor<4>, tile: kernels::winograd::Tile) -> Tensor<4> {
        let [o, c, _, _] = self.weight.dims();
        let device = x.device();
        let [batch, channels, height, width] = x.dims();
        let shape = Nchw {
            batch,
            channels,
            height,
            width,
        };
        let wd = self.weight.val().into_data();
        let bd = self.bias.as_ref().map(|b| b.val().into_data());
        let xd = x.into_data();
        // The dtypes were checked; a buffer burn cannot view as f32 goes to burn's conv.
        let view = |d: &TensorData| d.as_slice::<f32>().is_ok();
        if !(view(&xd) && view(&wd) && bd.as_ref().is_none_or(view)) {
            return self.backend(Tensor::from_data(xd, &device));
        }
        let f32s = |d: &TensorData| d.as_slice::<f32>().unwrap_or_default().to_vec();
        let bias = bd.as_ref().map(f32s);
        let weights = wd.as_slice::<f32>().unwrap_or_default();
        let filter = kernels::winograd::Filter::new(tile, weights, o, c, bias.as_deref());
        let y =
            kernels::winograd::conv3x3(xd.as_slice::<f32>().unwrap_or_default(), shape, &filter);
        Tensor::from_data(TensorData::new(y, [batch, o, height, width]), &device)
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
    fn winograd_inference_equals_the_backend_convolution() {
        let dev = Device::flex();
        dev.seed(2);
        assert_eq!(cpu_conv(), CpuConv::WinogradF2, "the default");
        for (cin, cout, h, w) in [(16, 16, 7, 9), (24, 40, 13, 6), (33, 17, 10, 10)] {
            let c = Conv::new([cin, cout], 3, 1, None, &dev);
            let x: Tensor<4> = Tensor::random(
                [2, cin, h, w],
                burn::tensor::Distribution::Normal(0.0, 1.0),
                &dev,
            );
            assert!(c.winograd_tile(&x).is_some());
            let got = c.forward(x.clone());
            let b = c.bias.as_ref().map(|b| b.val());
            let want = conv2d(
                x,
                c.weight.val(),
                b,
                ConvOptions::new([1, 1], [1, 1], [1, 1], 1),
            );
            assert_eq!(got.dims(), want.dims());
            let e: f32 = (got - want).abs().max().into_scalar();
            assert!(e < 1e-5, "{cin}→{cout}: {e}");
        }
        // Training keeps burn's convolution (the kernel has no backward pass).
        let c = Conv::new([16, 16], 3, 1, None, &dev.clone().autodiff());
        let x: Tensor<4> = Tensor::zeros([1, 16, 4, 4], &dev.autodiff());
        assert!(c.winograd_tile(&x).is_none());
    }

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
