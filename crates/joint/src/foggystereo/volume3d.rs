//! The 3-D layers of FoggyStereo's cost and fog volumes, on volumes laid out `[B, D, C, H, W]`
//! (disparity before channels) so that every 3×3×3 convolution is one 2-D convolution of the
//! `B·D` slices to three taps' outputs, summed over neighbouring slices: the 2-D path is the one
//! the CPU backend runs fastest (Winograd), and every backend differentiates it. Then the
//! hourglass of "3 downsamples and upsampling with skips".

use crate::blocks::upsample_axis;
use burn::module::Param;
use burn::prelude::*;
use burn::tensor::Slice;
use burn::tensor::activation::relu;
use netcore::conv::Conv;
use netcore::norm::{Norm, NormKind};

/// A 3×3×3 convolution with zero padding 1 on every axis and no bias (a norm follows, or a
/// softmax over disparity, which a bias cannot change); stride 1 or 2 on every axis.
#[derive(Module, Debug)]
pub(crate) struct Conv3 {
    /// `[3·Cout, Cin, 3, 3]`: the 2-D kernels of depth taps −1, 0, +1, in that order.
    pub taps: Conv,
    #[module(skip)]
    pub out: usize,
    #[module(skip)]
    pub stride: usize,
}

impl Conv3 {
    pub fn new(cin: usize, cout: usize, stride: usize, device: &Device) -> Self {
        let mut taps = Conv::new([cin, 3 * cout], 3, stride, None, device);
        taps.bias = None;
        // PyTorch's Conv3d draws from a fan-in of 27·Cin, not the 2-D kernel's 9·Cin.
        taps.weight = Param::from_tensor(taps.weight.val() / 3f32.sqrt());
        Conv3 {
            taps,
            out: cout,
            stride,
        }
    }

    /// `[B, D, Cin, H, W] → [B, ⌈D/s⌉, Cout, ⌈H/s⌉, ⌈W/s⌉]`
    pub fn forward(&self, x: Tensor<5>) -> Tensor<5> {
        let [b, d, c, h, w] = x.dims();
        let y = self.taps.forward(x.reshape([b * d, c, h, w]));
        let [_, _, h2, w2] = y.dims();
        let y = y.reshape([b, d, 3 * self.out, h2, w2]);
        let tap = |k: usize| y.clone().narrow(2, k * self.out, self.out);
        // out[z] = tap₋₁(x[z − 1]) + tap₀(x[z]) + tap₊₁(x[z + 1]).
        let mut sum = tap(1);
        if d > 1 {
            let zero = Tensor::zeros([b, 1, self.out, h2, w2], &y.device());
            let before = Tensor::cat(vec![zero.clone(), tap(0).narrow(1, 0, d - 1)], 1);
            let after = Tensor::cat(vec![tap(2).narrow(1, 1, d - 1), zero], 1);
            sum = sum + before + after;
        }
        if self.stride == 1 {
            return sum;
        }
        let all = Slice::new(0, None, 1);
        sum.slice([
            all,
            Slice::new(0, None, self.stride as isize),
            all,
            all,
            all,
        ])
    }
}

/// A [`Conv3`] and a norm (statistics over `B·D·H·W`, as BatchNorm3d's).
#[derive(Module, Debug)]
pub(crate) struct Block3 {
    pub conv: Conv3,
    pub norm: Norm,
}

impl Block3 {
    pub fn new(cin: usize, cout: usize, stride: usize, norm: NormKind, device: &Device) -> Self {
        Block3 {
            conv: Conv3::new(cin, cout, stride, device),
            norm: Norm::new(norm, cout, device),
        }
    }

    /// `[B, D, Cin, H, W] → [B, D/s, Cout, H/s, W/s]`, before any activation.
    pub fn forward(&self, x: Tensor<5>) -> Tensor<5> {
        let y = self.conv.forward(x);
        let [b, d, c, h, w] = y.dims();
        self.norm
            .forward(y.reshape([b * d, c, h, w]))
            .reshape([b, d, c, h, w])
    }
}

/// `[B, D, C, H, W] → [B, 2D, C, 2H, 2W]`, trilinear.
pub fn upsample3(x: Tensor<5>) -> Tensor<5> {
    let up = upsample_axis::<5, 6>;
    up(up(up(x, 1), 3), 4)
}

/// Three stride-2 stages down (each two [`Block3`]s at twice the volume's channels) and three
/// trilinear ×2 stages up, each a [`Block3`] added to the stage of its size (the skips).
#[derive(Module, Debug)]
pub(crate) struct Hourglass {
    pub down: Vec<Block3>,
    pub up: Vec<Block3>,
}

impl Hourglass {
    pub fn new(c: usize, norm: NormKind, device: &Device) -> Self {
        let mut down = vec![];
        for level in 0..3 {
            let cin = if level == 0 { c } else { 2 * c };
            down.push(Block3::new(cin, 2 * c, 2, norm, device));
            down.push(Block3::new(2 * c, 2 * c, 1, norm, device));
        }
        let up = vec![
            Block3::new(2 * c, 2 * c, 1, norm, device),
            Block3::new(2 * c, 2 * c, 1, norm, device),
            Block3::new(2 * c, c, 1, norm, device),
        ];
        Hourglass { down, up }
    }

    /// `[B, D, C, H, W] → [B, D, C, H, W]`, D, H and W multiples of 8.
    pub fn forward(&self, x: Tensor<5>) -> Tensor<5> {
        let mut levels = vec![x];
        for pair in self.down.chunks(2) {
            let prev = levels.last().cloned().expect("the input level");
            let y = relu(pair[0].forward(prev));
            levels.push(relu(pair[1].forward(y)));
        }
        let mut y = levels.pop().expect("the deepest level");
        for block in &self.up {
            let skip = levels.pop().expect("one skip per up stage");
            y = relu(block.forward(upsample3(y)) + skip);
        }
        y
    }
}

/// Two [`Block3`]s from the volume's channels to `c`, then an [`Hourglass`]: FoggyStereo's
/// fog-volume aggregation, used for the cost volume too.
#[derive(Module, Debug)]
pub(crate) struct Aggregation {
    pub pre: Vec<Block3>,
    pub hourglass: Hourglass,
}

impl Aggregation {
    pub fn new(cin: usize, c: usize, norm: NormKind, device: &Device) -> Self {
        Aggregation {
            pre: vec![
                Block3::new(cin, c, 1, norm, device),
                Block3::new(c, c, 1, norm, device),
            ],
            hourglass: Hourglass::new(c, norm, device),
        }
    }

    /// `[B, D, Cin, H, W] → [B, D, C, H, W]`
    pub fn forward(&self, x: Tensor<5>) -> Tensor<5> {
        let x = self.pre.iter().fold(x, |x, b| relu(b.forward(x)));
        self.hourglass.forward(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn values(x: Tensor<5>) -> Vec<f32> {
        x.into_data().try_to_vec::<f32>().unwrap()
    }

    /// A direct 3×3×3 convolution by loops, from the taps' weights: the independent reference.
    fn direct(x: &[f32], dims: [usize; 5], weight: &[f32], cout: usize, stride: usize) -> Vec<f32> {
        let [b, d, c, h, w] = dims;
        let out = |n: usize| (n - 1) / stride + 1;
        let (od, oh, ow) = (out(d), out(h), out(w));
        let mut y = vec![0.0f32; b * od * cout * oh * ow];
        for bi in 0..b {
            for z in 0..od {
                for o in 0..cout {
                    for i in 0..oh {
                        for j in 0..ow {
                            let mut s = 0.0f32;
                            for kz in 0..3 {
                                for ci in 0..c {
                                    for ki in 0..3 {
                                        for kj in 0..3 {
                                            let zz = (z * stride + kz) as isize - 1;
                                            let ii = (i * stride + ki) as isize - 1;
                                            let jj = (j * stride + kj) as isize - 1;
                                            if zz < 0
                                                || ii < 0
                                                || jj < 0
                                                || zz >= d as isize
                                                || ii >= h as isize
                                                || jj >= w as isize
                                            {
                                                continue;
                                            }
                                            let (zz, ii, jj) =
                                                (zz as usize, ii as usize, jj as usize);
                                            let xv =
                                                x[(((bi * d + zz) * c + ci) * h + ii) * w + jj];
                                            let wv = weight
                                                [(((kz * cout + o) * c + ci) * 3 + ki) * 3 + kj];
                                            s += xv * wv;
                                        }
                                    }
                                }
                            }
                            y[(((bi * od + z) * cout + o) * oh + i) * ow + j] = s;
                        }
                    }
                }
            }
        }
        y
    }

    #[test]
    fn conv3_equals_a_direct_3d_convolution_at_both_strides() {
        let dev = Device::flex();
        let dims = [2, 5, 3, 6, 7];
        let x: Tensor<5> = Tensor::random(dims, burn::tensor::Distribution::Normal(0.0, 1.0), &dev);
        let xv = values(x.clone());
        for stride in [1, 2] {
            let conv = Conv3::new(3, 4, stride, &dev);
            let wv: Vec<f32> = conv.taps.weight.val().into_data().try_to_vec().unwrap();
            let got = conv.forward(x.clone());
            let want = direct(&xv, dims, &wv, 4, stride);
            let [_, od, _, oh, ow] = got.dims();
            assert_eq!(
                [od, oh, ow],
                [
                    (5 - 1) / stride + 1,
                    (6 - 1) / stride + 1,
                    (7 - 1) / stride + 1
                ]
            );
            for (g, w) in values(got).iter().zip(&want) {
                assert!((g - w).abs() < 1e-4, "stride {stride}: {g} vs {w}");
            }
        }
    }

    #[test]
    fn upsample3_is_trilinear_with_half_pixel_centres() {
        let dev = Device::flex();
        // Disparity slices 0 and 4 of a 1×1 image: [0, 1, 3, 4] along D (PyTorch: 0, 1, 3, 4).
        let x = Tensor::<5>::from_data(TensorData::new(vec![0.0f32, 4.0], [1, 2, 1, 1, 1]), &dev);
        let y = values(upsample3(x));
        // Each disparity value repeated over the 2×2 image.
        let want: Vec<f32> = [0.0, 1.0, 3.0, 4.0].iter().flat_map(|v| [*v; 4]).collect();
        assert_eq!(y, want);
    }

    #[test]
    fn the_hourglass_keeps_the_volume_shape() {
        let dev = Device::flex();
        let a = Aggregation::new(5, 4, NormKind::Batch, &dev);
        let x: Tensor<5> = Tensor::zeros([1, 8, 5, 16, 24], &dev);
        assert_eq!(a.forward(x).dims(), [1, 8, 4, 16, 24]);
    }
}
