//! AOD-Net (Li et al., ICCV 2017, Fig. 3): the K-estimation module, five convolutions whose
//! inputs concatenate earlier outputs, and the clean-image generation J = ReLU(K·I − K + 1)
//! (the atmospheric model with t and A folded into one K(x) and b = 1). 1,761 parameters.

use burn::prelude::*;
use burn::tensor::activation::relu;
use netcore::conv::Conv;

/// AOD-Net: the K-estimation convolutions `conv1`–`conv5` of Fig. 3, each 3 output channels.
#[derive(Module, Debug)]
pub struct AodNet {
    pub(crate) conv1: Conv,
    pub(crate) conv2: Conv,
    pub(crate) conv3: Conv,
    pub(crate) conv4: Conv,
    pub(crate) conv5: Conv,
}

impl AodNet {
    /// Weights drawn from N(0, 0.02) as the PyTorch ports do (the paper gives none): near-zero K
    /// keeps J = ReLU(K·I − K + 1) away from the dead side of the final ReLU at the start.
    pub fn new(device: &Device) -> Self {
        let init = burn::nn::Initializer::Normal {
            mean: 0.0,
            std: 0.02,
        };
        let c = |cin, k| Conv::new([cin, 3], k, 1, Some(init.clone()), device);
        AodNet {
            conv1: c(3, 1),
            conv2: c(3, 3),
            conv3: c(6, 5),
            conv4: c(6, 7),
            conv5: c(12, 3),
        }
    }

    /// K(x) of a hazy image `[B, 3, H, W]` in 0…1.
    pub fn k_estimation(&self, x: Tensor<4>) -> Tensor<4> {
        let x1 = relu(self.conv1.forward(x));
        let x2 = relu(self.conv2.forward(x1.clone()));
        let x3 = relu(
            self.conv3
                .forward(Tensor::cat(vec![x1.clone(), x2.clone()], 1)),
        );
        let x4 = relu(
            self.conv4
                .forward(Tensor::cat(vec![x2.clone(), x3.clone()], 1)),
        );
        relu(self.conv5.forward(Tensor::cat(vec![x1, x2, x3, x4], 1)))
    }

    /// `[B, 3, H, W]` hazy in 0…1 → `[B, 3, H, W]` dehazed.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let k = self.k_estimation(x.clone());
        relu(k.clone() * x - k + 1.0)
    }
}
