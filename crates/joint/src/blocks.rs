//! The layers SDNet's boxes are made of, as the DSSMD code defines them: `conv` (a convolution
//! ending in LeakyReLU 0.1), the residual block (two 3×3 conv + norm, a 1×1 shortcut), `deconv`
//! (a 4×4 stride-2 transposed convolution, LeakyReLU 0.1) and the ×2 bilinear upsampling of a
//! disparity map.

use burn::nn::conv::{ConvTranspose2d, ConvTranspose2dConfig};
use burn::prelude::*;
use burn::tensor::activation::{leaky_relu, relu};
use netcore::conv::Conv;
use netcore::norm::{Norm, NormKind};

const SLOPE: f64 = 0.1;

/// A k×k convolution (padding k/2) and LeakyReLU 0.1.
#[derive(Module, Debug)]
pub(crate) struct ConvAct {
    pub conv: Conv,
}

impl ConvAct {
    pub fn new(channels: [usize; 2], kernel: usize, stride: usize, device: &Device) -> Self {
        ConvAct {
            conv: Conv::new(channels, kernel, stride, None, device),
        }
    }

    /// `[B, Cin, H, W] → [B, Cout, H/s, W/s]`
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        leaky_relu(self.conv.forward(x), SLOPE)
    }
}

/// `relu(norm(conv3(relu(norm(conv3_s(x))))) + conv1_s(x))`.
#[derive(Module, Debug)]
pub(crate) struct ResBlock {
    pub conv1: Conv,
    pub norm1: Norm,
    pub conv2: Conv,
    pub norm2: Norm,
    pub shortcut: Conv,
}

impl ResBlock {
    pub fn new(cin: usize, cout: usize, stride: usize, norm: NormKind, device: &Device) -> Self {
        ResBlock {
            conv1: Conv::new([cin, cout], 3, stride, None, device),
            norm1: Norm::new(norm, cout, device),
            conv2: Conv::new([cout, cout], 3, 1, None, device),
            norm2: Norm::new(norm, cout, device),
            shortcut: Conv::new([cin, cout], 1, stride, None, device),
        }
    }

    /// `[B, Cin, H, W] → [B, Cout, H/s, W/s]`
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let y = relu(self.norm1.forward(self.conv1.forward(x.clone())));
        let y = self.norm2.forward(self.conv2.forward(y));
        relu(y + self.shortcut.forward(x))
    }
}

/// A 4×4 stride-2 transposed convolution (padding 1: exactly twice the size) and LeakyReLU 0.1.
#[derive(Module, Debug)]
pub(crate) struct Deconv {
    pub conv: ConvTranspose2d,
}

impl Deconv {
    pub fn new(channels: [usize; 2], device: &Device) -> Self {
        Deconv {
            conv: ConvTranspose2dConfig::new(channels, [4, 4])
                .with_stride([2, 2])
                .with_padding([1, 1])
                .init(device),
        }
    }

    /// `[B, Cin, H, W] → [B, Cout, 2H, 2W]`
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        leaky_relu(self.conv.forward(x), SLOPE)
    }
}

/// A 3×3 convolution to one channel (the disparity and transmission heads) whose bias starts
/// at `bias`: a disparity head ends in ReLU, and one that starts negative everywhere never
/// learns (SSMDNet's did, at PyTorch's default zero-mean bias), so it starts at +1 px.
pub fn head(cin: usize, bias: f32, device: &Device) -> Conv {
    let mut c = Conv::new([cin, 1], 3, 1, None, device);
    c.bias = Some(burn::module::Param::from_tensor(Tensor::full(
        [1],
        bias,
        device,
    )));
    c
}

/// PyTorch's `F.interpolate(x, scale_factor=2, align_corners=False)` (bilinear, trilinear) along
/// axis `dim` of a rank-`N` tensor (`N1` = N + 1), from shifted copies (edges clamped): every
/// backend differentiates it.
pub fn upsample_axis<const N: usize, const N1: usize>(x: Tensor<N>, dim: usize) -> Tensor<N> {
    let mut shape = x.dims();
    let n = shape[dim];
    shape[dim] = 2 * n;
    if n == 1 {
        return Tensor::stack::<N1>(vec![x.clone(), x], dim + 1).reshape(shape);
    }
    let prev = Tensor::cat(
        vec![x.clone().narrow(dim, 0, 1), x.clone().narrow(dim, 0, n - 1)],
        dim,
    );
    let next = Tensor::cat(
        vec![
            x.clone().narrow(dim, 1, n - 1),
            x.clone().narrow(dim, n - 1, 1),
        ],
        dim,
    );
    let even = prev * 0.25 + x.clone() * 0.75;
    let odd = x * 0.75 + next * 0.25;
    Tensor::stack::<N1>(vec![even, odd], dim + 1).reshape(shape)
}

/// `[B, C, H, W] → [B, C, 2H, 2W]`, bilinear (half-pixel centres, edges clamped).
pub fn upsample2(x: Tensor<4>) -> Tensor<4> {
    upsample_axis::<4, 5>(upsample_axis::<4, 5>(x, 2), 3)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn upsample2_matches_pytorch_bilinear_by_hand() {
        let dev = Device::flex();
        // One row [0, 4, 8]: source x of output j is (j + 0.5)/2 − 0.5, clamped to [0, 2].
        let x = Tensor::<4>::from_data(TensorData::new(vec![0.0f32, 4.0, 8.0], [1, 1, 1, 3]), &dev);
        let y: Vec<f32> = upsample2(x).into_data().try_to_vec::<f32>().unwrap();
        // Rows are duplicated (one source row); columns 0, 1, 3, 5, 7, 8.
        let row = [0.0, 1.0, 3.0, 5.0, 7.0, 8.0];
        assert_eq!(y, [row, row].concat());
    }

    #[test]
    fn blocks_give_the_documented_shapes() {
        let dev = Device::flex();
        let x: Tensor<4> = Tensor::zeros([2, 3, 16, 24], &dev);
        assert_eq!(
            ConvAct::new([3, 5], 7, 2, &dev).forward(x.clone()).dims(),
            [2, 5, 8, 12]
        );
        let r = ResBlock::new(3, 6, 2, NormKind::Batch, &dev);
        assert_eq!(r.forward(x.clone()).dims(), [2, 6, 8, 12]);
        assert_eq!(Deconv::new([3, 4], &dev).forward(x).dims(), [2, 4, 32, 48]);
    }
}
