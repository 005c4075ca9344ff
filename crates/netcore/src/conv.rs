//! The 2-D convolution every network uses: the backend's conv2d, except on burn's CPU backend
//! (flex), where some of burn-flex's own paths are slow:
//! - in inference and training, 3×3 stride-1 convolutions with at least
//!   [`WINOGRAD_MIN_CHANNELS`] input channels (and as many outputs, in inference) run the
//!   `kernels` crate's Winograd convolution and its gradients ([`CpuConv`]: 4 multiply-adds per
//!   output and channel pair instead of 9; [`crate::winograd`] is burn's side; docs/cfdnet.md
//!   has the timings), and
//! - in training for 1×1 stride-1 convolutions, which are one matrix product per image (unless
//!   [`CpuConv::Burn`] asks for burn's conv2d), and
//! - in training for convs with at most 16 output channels on a batch of at most 4, which are
//!   computed as im2col (strided slices) times a matrix. burn derives the weight gradient of
//!   conv2d as a convolution whose input channels are the batch and whose kernel is the whole
//!   output map; with a batch ≤ 4 and ≤ 16 outputs burn-flex runs that on its direct
//!   "small-channel" path, which made the backward pass 4–5× the forward on the tiny network
//!   here (see docs/cfdnet.md).
//!
//! Other backends (wgpu, cuda) always take their own conv2d.

use burn::module::Param;
use burn::nn::conv::Conv2dConfig;
use burn::nn::{Initializer, PaddingConfig2d};
use burn::prelude::*;
use burn::tensor::DType;
use burn::tensor::Slice;
use burn::tensor::module::conv2d;
use burn::tensor::ops::{ConvOptions, PadMode};
use std::sync::atomic::{AtomicU8, Ordering};

/// Below this many input or output channels burn-flex's own convolution is as fast: the
/// transforms, not the products, dominate.
pub const WINOGRAD_MIN_CHANNELS: usize = 16;

/// Which convolution the CPU uses for the 3×3 stride-1 layers, in inference and training (both
/// gradients).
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

/// The process's [`CpuConv`]: [`CpuConv::WinogradF2`] unless [`set_cpu_conv`] chose another.
pub fn cpu_conv() -> CpuConv {
    match CPU_CONV.load(Ordering::Relaxed) {
        0 => CpuConv::Burn,
        1 => CpuConv::WinogradF2,
        _ => CpuConv::WinogradF4,
    }
}

/// The implementation one convolution call takes (see the module comment).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Path {
    Winograd(kernels::winograd::Tile),
    Matmul,
    Im2col,
    Burn,
}

impl Path {
    /// Its name in profiles.
    fn name(self) -> &'static str {
        match self {
            Path::Winograd(kernels::winograd::Tile::F2) => "winograd-f2",
            Path::Winograd(kernels::winograd::Tile::F4) => "winograd-f4",
            Path::Matmul => "matmul",
            Path::Im2col => "im2col",
            Path::Burn => "burn",
        }
    }
}

/// A k×k convolution with symmetric zero padding and a bias.
#[derive(Module, Debug)]
pub struct Conv {
    /// `[Cout, Cin, k, k]`, PyTorch's layout.
    pub weight: Param<Tensor<4>>,
    /// `[Cout]`; [`Conv::new`] always makes one, a caller whose norm follows may drop it.
    pub bias: Option<Param<Tensor<1>>>,
    /// The same along both axes.
    #[module(skip)]
    pub stride: usize,
    /// `k / 2` zeros on every side.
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
        let b = self.bias.as_ref().map(burn::module::Param::val);
        self.apply(x, self.weight.val(), b)
    }

    /// `(self(x), other(x))` for two convolutions of one shape: one convolution with both
    /// weight sets stacked, so the Winograd path copies and transforms `x` once (a ConvGRU's
    /// update and reset gates). The same values as two calls, to rounding.
    pub fn forward_pair(&self, other: &Conv, x: Tensor<4>) -> (Tensor<4>, Tensor<4>) {
        let o = self.weight.dims()[0];
        let same = other.weight.dims() == self.weight.dims()
            && (other.stride, other.padding) == (self.stride, self.padding)
            && other.bias.is_some() == self.bias.is_some();
        if !same {
            return (self.forward(x.clone()), other.forward(x));
        }
        let w = Tensor::cat(vec![self.weight.val(), other.weight.val()], 0);
        let b = match (&self.bias, &other.bias) {
            (Some(a), Some(b)) => Some(Tensor::cat(vec![a.val(), b.val()], 0)),
            _ => None,
        };
        let y = self.apply(x, w, b);
        let [n, _, h, wd] = y.dims();
        (
            y.clone().slice([0..n, 0..o, 0..h, 0..wd]),
            y.slice([0..n, o..2 * o, 0..h, 0..wd]),
        )
    }

    /// This layer's convolution (stride, padding, path) with weights `w` and bias `b`.
    fn apply(&self, x: Tensor<4>, w: Tensor<4>, b: Option<Tensor<1>>) -> Tensor<4> {
        let path = self.path(&x, &w);
        let [o, c, k, _] = w.dims();
        let (s, p) = (self.stride, self.padding);
        let kind = || format!("conv {k}×{k} s{s} {}", path.name());
        crate::profile::timed(kind, x.dims(), [o, c, k, s], || match path {
            Path::Winograd(tile) => crate::winograd::conv3x3(x, w, b, tile),
            // A 1×1 stride-1 im2col is the input itself: one matrix product per image.
            Path::Matmul | Path::Im2col => im2col_conv(x, w, b, s, p),
            Path::Burn => conv2d(x, w, b, ConvOptions::new([s, s], [p, p], [1, 1], 1)),
        })
    }

    /// Which implementation runs this convolution of `x` with `w`.
    fn path(&self, x: &Tensor<4>, w: &Tensor<4>) -> Path {
        if let Some(tile) = self.winograd_tile(x, w) {
            return Path::Winograd(tile);
        }
        let k = w.dims()[2];
        // In training a 1×1 stride-1 convolution is one matrix product per image, forward and
        // backward (burn's conv2d backward takes a transposed convolution and a weight-gradient
        // convolution for it; `conv_speed -- train`: 1.6–2.4× faster). In inference burn's
        // conv2d is faster than the product (`conv_speed`: 0.6–0.9×), so it stays.
        let training = self.weight.is_require_grad() && x.device().is_autodiff();
        // Both are burn-flex's workarounds, and on burn-wgpu the matrix-product path made the
        // weight gradients of the layers ahead of CFDNet's correlation wrong (issue 43,
        // docs/cfdnet.md): other backends take their own conv2d.
        if x.device() != Device::flex() {
            Path::Burn
        } else if training
            && (k, self.stride, self.padding) == (1, 1, 0)
            && cpu_conv() != CpuConv::Burn
        {
            Path::Matmul
        } else if self.narrow_training(x, w) {
            Path::Im2col
        } else {
            Path::Burn
        }
    }

    /// burn-flex's small-channel path takes a weight-gradient conv with ≤ 16 outputs and a
    /// batch ≤ 4; past that batch its own conv2d is faster (AOD-Net, batch 16: 0.63 s a step
    /// against 1.03 s through im2col).
    fn narrow_training(&self, x: &Tensor<4>, w: &Tensor<4>) -> bool {
        self.weight.is_require_grad() && w.dims()[0] <= 16 && x.dims()[0] <= 4
    }

    /// The Winograd tile where `kernels::winograd` applies: a 3×3 stride-1 padding-1
    /// convolution on burn-flex (with or without autodiff), in f32, with enough channels.
    fn winograd_tile(&self, x: &Tensor<4>, w: &Tensor<4>) -> Option<kernels::winograd::Tile> {
        let tile = match cpu_conv() {
            CpuConv::Burn => return None,
            CpuConv::WinogradF2 => kernels::winograd::Tile::F2,
            CpuConv::WinogradF4 => kernels::winograd::Tile::F4,
        };
        let [o, c, kh, kw] = w.dims();
        let device = x.device();
        let applies = (kh, kw, self.stride, self.padding) == (3, 3, 1, 1)
            && c >= WINOGRAD_MIN_CHANNELS
            // A narrow output in training: the alternatives (im2col, or burn's small-channel
            // weight-gradient path) are slower than the transforms' overhead.
            && (o >= WINOGRAD_MIN_CHANNELS || device.is_autodiff())
            && device == Device::flex()
            && x.dtype() == DType::F32
            && w.dtype() == DType::F32;
        applies.then_some(tile)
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
            assert!(c.winograd_tile(&x, &c.weight.val()).is_some());
            let got = c.forward(x.clone());
            let b = c.bias.as_ref().map(burn::module::Param::val);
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
        // Training takes it too (`winograd::tests` checks its gradients), narrow outputs
        // included; inference keeps burn's conv for them, and both for narrow inputs.
        let ad = dev.clone().autodiff();
        let tile = |cin, cout, dev: &Device| {
            let c = Conv::new([cin, cout], 3, 1, None, dev);
            let x: Tensor<4> = Tensor::zeros([1, cin, 4, 4], dev);
            c.winograd_tile(&x, &c.weight.val()).is_some()
        };
        assert!(tile(16, 16, &ad) && tile(16, 2, &ad));
        assert!(!tile(16, 2, &dev) && !tile(8, 16, &ad) && !tile(8, 16, &dev));
    }

    #[test]
    fn a_pair_equals_two_convolutions_forward_and_backward() {
        let dev = Device::flex().autodiff();
        dev.seed(3);
        let (a, b) = (
            Conv::new([24, 16], 3, 1, None, &dev),
            Conv::new([24, 16], 3, 1, None, &dev),
        );
        let normal = burn::tensor::Distribution::Normal(0.0, 1.0);
        let x: Tensor<4> = Tensor::random([2, 24, 9, 7], normal, &dev).require_grad();
        let (pa, pb) = (
            Tensor::<4>::random([2, 16, 9, 7], normal, &dev),
            Tensor::<4>::random([2, 16, 9, 7], normal, &dev),
        );
        let loss = |ya: Tensor<4>, yb: Tensor<4>| (ya * pa.clone() + yb * pb.clone()).sum();
        let (ya, yb) = a.forward_pair(&b, x.clone());
        let g_pair = loss(ya.clone(), yb.clone()).backward();
        let g_two = loss(a.forward(x.clone()), b.forward(x.clone())).backward();
        let diff = |p: Tensor<4>, q: Tensor<4>| -> f32 { (p - q).abs().max().into_scalar() };
        assert!(diff(ya, a.forward(x.clone())) < 1e-5);
        assert!(diff(yb, b.forward(x.clone())) < 1e-5);
        for (w, name) in [(&a.weight, "first"), (&b.weight, "second")] {
            let e = diff(w.grad(&g_pair).unwrap(), w.grad(&g_two).unwrap());
            assert!(e < 1e-4, "{name} weight gradient {e}");
        }
        let e = diff(x.grad(&g_pair).unwrap(), x.grad(&g_two).unwrap());
        assert!(e < 1e-4, "input gradient {e}");
        let bias = |c: &Conv, g| c.bias.as_ref().unwrap().grad(g).unwrap();
        let e: f32 = (bias(&b, &g_pair) - bias(&b, &g_two))
            .abs()
            .max()
            .into_scalar();
        assert!(e < 1e-4, "bias gradient {e}");
    }

    #[test]
    fn pointwise_training_equals_burns_convolution_and_its_gradients() {
        let dev = Device::flex().autodiff();
        dev.seed(4);
        let c = Conv::new([24, 40], 1, 1, None, &dev);
        let normal = burn::tensor::Distribution::Normal(0.0, 1.0);
        let x: Tensor<4> = Tensor::random([2, 24, 5, 7], normal, &dev).require_grad();
        let probe: Tensor<4> = Tensor::random([2, 40, 5, 7], normal, &dev);
        assert_eq!(c.path(&x, &c.weight.val()), Path::Matmul);
        let ours = c.forward(x.clone());
        let b = c.bias.as_ref().map(burn::module::Param::val);
        let opts = ConvOptions::new([1, 1], [0, 0], [1, 1], 1);
        let want = conv2d(x.clone(), c.weight.val(), b, opts);
        let e: f32 = (ours.clone() - want.clone()).abs().max().into_scalar();
        assert!(e < 1e-5, "forward {e}");
        let g1 = (ours * probe.clone()).sum().backward();
        let g2 = (want * probe).sum().backward();
        let d = |p: Tensor<4>, q: Tensor<4>| -> f32 { (p - q).abs().max().into_scalar() };
        assert!(d(x.grad(&g1).unwrap(), x.grad(&g2).unwrap()) < 1e-4);
        assert!(d(c.weight.grad(&g1).unwrap(), c.weight.grad(&g2).unwrap()) < 1e-4);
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
                c.bias.as_ref().map(burn::module::Param::val),
                s,
                k / 2,
            );
            assert_eq!(got.dims(), want.dims());
            let e: f32 = (got - want).abs().max().into_scalar();
            assert!(e < 1e-4, "k{k} s{s}: {e}");
        }
    }
}
