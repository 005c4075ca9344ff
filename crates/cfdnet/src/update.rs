//! The update operator (RAFT-Stereo's `core/update.py`): motion encoder, multi-level ConvGRUs
//! and the flow and mask heads.

use crate::config::RaftStereoConfig;
use crate::conv::Conv;
use crate::norm::{Init, conv};
use burn::prelude::*;
use burn::tensor::activation::{relu, sigmoid, tanh};
use burn::tensor::module::avg_pool2d;
use burn::tensor::ops::AvgPoolOptions;

/// Correlation features and the current flow → motion features (`encoder`).
#[derive(Module, Debug)]
pub struct MotionEncoder {
    pub(crate) convc1: Conv,
    pub(crate) convc2: Conv,
    pub(crate) convf1: Conv,
    pub(crate) convf2: Conv,
    pub(crate) conv: Conv,
}

impl MotionEncoder {
    fn new(planes: usize, m: usize, device: &Device) -> Self {
        let h = m / 2;
        let d = Init::Default;
        MotionEncoder {
            convc1: conv([planes, h], 1, 1, d, device),
            convc2: conv([h, h], 3, 1, d, device),
            convf1: conv([2, h], 7, 1, d, device),
            convf2: conv([h, h], 3, 1, d, device),
            conv: conv([m, m - 2], 3, 1, d, device),
        }
    }

    /// `flow: [B, 2, h, w]`, `corr: [B, planes, h, w]` → `[B, motion_dim, h, w]` (the flow is
    /// appended raw, as RAFT-Stereo does).
    pub fn forward(&self, flow: Tensor<4>, corr: Tensor<4>) -> Tensor<4> {
        let c = relu(self.convc2.forward(relu(self.convc1.forward(corr))));
        let f = relu(self.convf2.forward(relu(self.convf1.forward(flow.clone()))));
        let out = relu(self.conv.forward(Tensor::cat(vec![c, f], 1)));
        Tensor::cat(vec![out, flow], 1)
    }
}

/// `z = σ(Wz[h,x] + cz)`, `r = σ(Wr[h,x] + cr)`, `q = tanh(Wq[r·h, x] + cq)`,
/// `h' = (1 − z)h + zq`.
#[derive(Module, Debug)]
pub struct ConvGru {
    pub(crate) convz: Conv,
    pub(crate) convr: Conv,
    pub(crate) convq: Conv,
}

/// The constant gate biases of one level, from the context features (cz, cr, cq).
#[derive(Clone, Debug)]
pub struct GateBias {
    /// cz, added before the update gate's sigmoid, `[B, hidden, h, w]`.
    pub z: Tensor<4>,
    /// cr, added before the reset gate's sigmoid, same shape.
    pub r: Tensor<4>,
    /// cq, added before the candidate state's tanh, same shape.
    pub q: Tensor<4>,
}

impl ConvGru {
    fn new(hidden: usize, input: usize, device: &Device) -> Self {
        let d = Init::Default;
        ConvGru {
            convz: conv([hidden + input, hidden], 3, 1, d, device),
            convr: conv([hidden + input, hidden], 3, 1, d, device),
            convq: conv([hidden + input, hidden], 3, 1, d, device),
        }
    }

    /// `h: [B, hidden, h, w]`, inputs concatenated in order → the new `h`.
    pub fn forward(&self, h: Tensor<4>, bias: &GateBias, x: Vec<Tensor<4>>) -> Tensor<4> {
        let x = Tensor::cat(x, 1);
        let hx = Tensor::cat(vec![h.clone(), x.clone()], 1);
        // convz and convr read the same input: one convolution for both.
        let (z, r) = self.convz.forward_pair(&self.convr, hx);
        let z = sigmoid(z + bias.z.clone());
        let r = sigmoid(r + bias.r.clone());
        let q = tanh(self.convq.forward(Tensor::cat(vec![r * h.clone(), x], 1)) + bias.q.clone());
        h.clone() + z * (q - h)
    }
}

/// Two 3×3 convs: hidden → head → 2 (Δx, Δy).
#[derive(Module, Debug)]
pub struct FlowHead {
    pub(crate) conv1: Conv,
    pub(crate) conv2: Conv,
}

/// 3×3 conv, ReLU, 1×1 conv to 9·f² convex-combination weights (`mask.0`, `mask.2`).
#[derive(Module, Debug)]
pub struct MaskHead {
    pub(crate) conv1: Conv,
    pub(crate) conv2: Conv,
}

/// Which GRU levels one call updates.
#[derive(Clone, Copy, Debug)]
pub struct Levels {
    pub(crate) fine: bool,
    pub(crate) mid: bool,
    pub(crate) coarse: bool,
}

/// RAFT-Stereo's `update_block`: the motion encoder, one ConvGRU per level (`gru08` the finest,
/// whatever the factor), and the flow and mask heads on the finest hidden state.
#[derive(Module, Debug)]
pub struct UpdateBlock {
    pub(crate) encoder: MotionEncoder,
    pub(crate) gru08: ConvGru,
    pub(crate) gru16: Option<ConvGru>,
    pub(crate) gru32: Option<ConvGru>,
    pub(crate) flow_head: FlowHead,
    pub(crate) mask: MaskHead,
}

/// RAFT-Stereo's `pool2x`: 3×3 average, stride 2, padding 1 counted in the mean.
pub fn pool2x(x: Tensor<4>) -> Tensor<4> {
    avg_pool2d(
        x,
        AvgPoolOptions::new([3, 3])
            .with_stride([2, 2])
            .with_padding([1, 1])
            .with_count_include_pad(true),
    )
}

/// Bilinear resize with aligned corners to `like`'s size (`interp`), written as two small
/// matrix products (along W, then along H). Forward it equals burn's aligned-corner bilinear
/// `interpolate`; unlike it, every backend differentiates it (burn's JIT backends, wgpu and
/// cuda, have no bilinear-interpolate backward).
pub fn interp(x: Tensor<4>, like: &Tensor<4>) -> Tensor<4> {
    let [b, c, hi, wi] = x.dims();
    let [_, _, ho, wo] = like.dims();
    let device = x.device();
    // [B·C·hi, wi] × [wi, wo], then the same along H on the transposed result.
    let y = x
        .reshape([b * c * hi, wi])
        .matmul(resize_matrix(wi, wo, &device))
        .reshape([b, c, hi, wo]);
    y.swap_dims(2, 3)
        .reshape([b * c * wo, hi])
        .matmul(resize_matrix(hi, ho, &device))
        .reshape([b, c, wo, ho])
        .swap_dims(2, 3)
}

/// `[n_in, n_out]`: column j holds the linear-interpolation weights of output j, which samples
/// the input at `j·(n_in − 1)/(n_out − 1)` (aligned corners; one output samples the first).
fn resize_matrix(n_in: usize, n_out: usize, device: &Device) -> Tensor<2> {
    let mut m = vec![0f32; n_in * n_out];
    for j in 0..n_out {
        let src = if n_out > 1 {
            j as f64 * (n_in - 1) as f64 / (n_out - 1) as f64
        } else {
            0.0
        };
        let i0 = (src.floor() as usize).min(n_in - 1);
        let i1 = (i0 + 1).min(n_in - 1);
        let a = (src - i0 as f64) as f32;
        m[i0 * n_out + j] += 1.0 - a;
        m[i1 * n_out + j] += a;
    }
    Tensor::from_data(TensorData::new(m, [n_in, n_out]), device)
}

impl UpdateBlock {
    pub(crate) fn new(cfg: &RaftStereoConfig, device: &Device) -> Self {
        let h = &cfg.hidden_dims;
        let n = cfg.n_gru_layers;
        let m = cfg.motion_dim;
        let d = Init::Default;
        let f = cfg.factor();
        UpdateBlock {
            encoder: MotionEncoder::new(cfg.corr_planes(), m, device),
            gru08: ConvGru::new(h[0], m + if n > 1 { h[1] } else { 0 }, device),
            gru16: (n > 1).then(|| ConvGru::new(h[1], h[0] + if n > 2 { h[2] } else { 0 }, device)),
            gru32: (n > 2).then(|| ConvGru::new(h[2], h[1], device)),
            flow_head: FlowHead {
                conv1: conv([h[0], cfg.head_dim], 3, 1, d, device),
                conv2: conv([cfg.head_dim, 2], 3, 1, d, device),
            },
            mask: MaskHead {
                conv1: conv([h[0], cfg.head_dim], 3, 1, d, device),
                conv2: conv([cfg.head_dim, 9 * f * f], 1, 1, d, device),
            },
        }
    }

    /// Updates the hidden states `net` (finest first) in place: coarse, then mid, then fine.
    /// `motion` is `(flow [B,2,h,w], corr [B,planes,h,w])`, needed when the fine level runs.
    pub fn step(
        &self,
        net: &mut [Tensor<4>],
        bias: &[GateBias],
        motion: Option<(Tensor<4>, Tensor<4>)>,
        levels: Levels,
    ) {
        if levels.coarse
            && let Some(g) = &self.gru32
        {
            net[2] = g.forward(net[2].clone(), &bias[2], vec![pool2x(net[1].clone())]);
        }
        if levels.mid
            && let Some(g) = &self.gru16
        {
            let mut x = vec![pool2x(net[0].clone())];
            if self.gru32.is_some() {
                x.push(interp(net[2].clone(), &net[1]));
            }
            net[1] = g.forward(net[1].clone(), &bias[1], x);
        }
        if levels.fine
            && let Some((flow, corr)) = motion
        {
            let mut x = vec![self.encoder.forward(flow, corr)];
            if self.gru16.is_some() {
                x.push(interp(net[1].clone(), &net[0]));
            }
            net[0] = self.gru08.forward(net[0].clone(), &bias[0], x);
        }
    }

    /// From the finest hidden state: `(mask [B, 9f², h, w] × 0.25, Δflow [B, 2, h, w])`.
    pub fn heads(&self, h: Tensor<4>) -> (Tensor<4>, Tensor<4>) {
        let delta = self
            .flow_head
            .conv2
            .forward(relu(self.flow_head.conv1.forward(h.clone())));
        // RAFT scales the mask by 0.25 "to balance gradients".
        let mask = self
            .mask
            .conv2
            .forward(relu(self.mask.conv1.forward(h)))
            .mul_scalar(0.25);
        (mask, delta)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::module::interpolate;
    use burn::tensor::ops::{InterpolateMode, InterpolateOptions};

    #[test]
    fn matrix_resize_equals_aligned_corner_bilinear_interpolate() {
        let device = Device::flex();
        for (hi, wi, ho, wo) in [
            (3, 5, 6, 10),
            (4, 7, 7, 13),
            (5, 5, 2, 3),
            (1, 4, 3, 1),
            (6, 9, 6, 9),
        ] {
            let n = 2 * 3 * hi * wi;
            let v: Vec<f32> = (0..n)
                .map(|i| ((i * 37 % 101) as f32 - 50.0) / 7.0)
                .collect();
            let x: Tensor<4> = Tensor::from_data(TensorData::new(v, [2, 3, hi, wi]), &device);
            let like: Tensor<4> = Tensor::zeros([2, 3, ho, wo], &device);
            let want = interpolate(
                x.clone(),
                InterpolateOptions::new(InterpolateMode::Bilinear)
                    .with_align_corners(true)
                    .with_output_size([ho, wo]),
            );
            let got = interp(x, &like);
            assert_eq!(got.dims(), [2, 3, ho, wo]);
            let diff: f32 = (got - want).abs().max().into_scalar();
            assert!(
                diff <= 1e-5,
                "{hi}x{wi} -> {ho}x{wo}: max difference {diff}"
            );
        }
    }
}
