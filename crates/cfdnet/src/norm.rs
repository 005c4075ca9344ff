//! The conv helpers the architecture files share, with the normalisation layers RAFT-Stereo's
//! encoders switch between (`netcore::norm`).

use crate::conv::Conv;
use burn::nn::Initializer;
use burn::prelude::*;
pub use netcore::norm::Norm;

/// How a conv's weights start: RAFT-Stereo's encoders use Kaiming-normal (fan-out, ReLU gain);
/// everything else keeps PyTorch's default (Kaiming-uniform with a = √5), which burn's default
/// initializer reproduces.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Init {
    Encoder,
    Default,
}

/// A 2-D convolution with "same"-style symmetric padding `k / 2` and a bias.
pub(crate) fn conv(
    channels: [usize; 2],
    kernel: usize,
    stride: usize,
    init: Init,
    device: &Device,
) -> Conv {
    let init = match init {
        Init::Encoder => Some(Initializer::KaimingNormal {
            gain: std::f64::consts::SQRT_2,
            fan_out_only: true,
        }),
        Init::Default => None,
    };
    Conv::new(channels, kernel, stride, init, device)
}
