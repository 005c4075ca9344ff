//! SDNet's airlight head: four stride-2 3×3 convolutions with normalisation and ReLU on the
//! foggy left view (to 1/16: the DSSMD code defines its fourth conv twice, so the fifth never
//! runs), a global average, a linear layer and a sigmoid, giving one grey airlight per image.

use crate::config::SdNetConfig;
use burn::nn::{Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::activation::{relu, sigmoid};
use netcore::conv::Conv;
use netcore::norm::Norm;

#[derive(Module, Debug)]
pub(crate) struct AirlightHead {
    pub convs: Vec<Conv>,
    pub norms: Vec<Norm>,
    pub fc: Linear,
}

impl AirlightHead {
    pub fn new(c: &SdNetConfig, device: &Device) -> Self {
        let mut cin = 3;
        let (mut convs, mut norms) = (vec![], vec![]);
        for &w in &c.airlight {
            convs.push(Conv::new([cin, w], 3, 2, None, device));
            norms.push(Norm::new(c.norm, w, device));
            cin = w;
        }
        AirlightHead {
            convs,
            norms,
            fc: LinearConfig::new(cin, 1).init(device),
        }
    }

    /// `[B, 3, H, W]` foggy left view in 0…1 → `[B, 1]` airlight in (0, 1).
    pub fn forward(&self, x: Tensor<4>) -> Tensor<2> {
        let mut x = x;
        for (c, n) in self.convs.iter().zip(&self.norms) {
            x = relu(n.forward(c.forward(x)));
        }
        let [b, ch, _, _] = x.dims();
        let pooled = x.mean_dim(3).mean_dim(2).reshape([b, ch]);
        sigmoid(self.fc.forward(pooled))
    }
}
