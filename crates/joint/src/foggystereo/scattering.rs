//! FoggyStereo's scattering-parameter head: six convolutions encode the left image, two branches
//! decode it, and an average over the image gives one global airlight `L∞` (homogeneous fog, one
//! light source) and one extinction. The extinction is estimated as `β·f·b` in pixels, so that
//! `β·Z = β·f·b / d` needs no calibration: the network works on any rig, and `β` is this over
//! the rig's `f·b`.

use crate::config::FoggyStereoConfig;
use burn::prelude::*;
use burn::tensor::activation::{leaky_relu, sigmoid, softplus};
use netcore::conv::Conv;
use netcore::norm::Norm;

const STRIDES: [usize; 6] = [2, 1, 2, 1, 2, 1];
/// Where the heads start: airlight 0.8 and `β·f·b = beta_scale` (softplus(x) = 1).
const AIRLIGHT_START: f32 = 0.8;
const SOFTPLUS_ONE: f32 = 0.541_324_9; // ln(e − 1)

/// One decoding branch: a 3×3 convolution to half the width, LeakyReLU, a 1×1 to one map.
#[derive(Module, Debug)]
pub(crate) struct Branch {
    pub conv: Conv,
    pub out: Conv,
}

impl Branch {
    fn new(cin: usize, start: f32, device: &Device) -> Self {
        let mut out = Conv::new([cin / 2, 1], 1, 1, None, device);
        out.weight = burn::module::Param::from_tensor(out.weight.val() * 0.1);
        out.bias = Some(burn::module::Param::from_tensor(Tensor::full(
            [1],
            start,
            device,
        )));
        Branch {
            conv: Conv::new([cin, cin / 2], 3, 1, None, device),
            out,
        }
    }

    /// `[B, C, h, w] → [B, 1]`, the map's mean.
    fn forward(&self, x: Tensor<4>) -> Tensor<2> {
        let m = self.out.forward(leaky_relu(self.conv.forward(x), 0.1));
        let [b, _, _, _] = m.dims();
        m.mean_dim(3).mean_dim(2).reshape([b, 1])
    }
}

#[derive(Module, Debug)]
pub(crate) struct ScatteringHead {
    pub convs: Vec<Conv>,
    pub norms: Vec<Norm>,
    pub airlight: Branch,
    pub beta: Branch,
    #[module(skip)]
    pub beta_scale: f32,
}

impl ScatteringHead {
    pub fn new(c: &FoggyStereoConfig, device: &Device) -> Self {
        let (mut convs, mut norms, mut cin) = (vec![], vec![], 3);
        for (&w, s) in c.scattering.iter().zip(STRIDES) {
            convs.push(Conv::new([cin, w], 3, s, None, device));
            norms.push(Norm::new(c.norm, w, device));
            cin = w;
        }
        let logit = (AIRLIGHT_START / (1.0 - AIRLIGHT_START)).ln();
        ScatteringHead {
            convs,
            norms,
            airlight: Branch::new(cin, logit, device),
            beta: Branch::new(cin, SOFTPLUS_ONE, device),
            beta_scale: c.beta_scale,
        }
    }

    /// Foggy `[B, 3, H, W]` left view in 0…1 → (`β·f·b` in pixels `[B, 1]`, airlight in (0, 1) `[B, 1]`).
    pub fn forward(&self, left: Tensor<4>) -> (Tensor<2>, Tensor<2>) {
        let mut x = left;
        for (c, n) in self.convs.iter().zip(&self.norms) {
            x = leaky_relu(n.forward(c.forward(x)), 0.1);
        }
        let beta = softplus(self.beta.forward(x.clone()), 1.0) * self.beta_scale;
        (beta, sigmoid(self.airlight.forward(x)))
    }
}
