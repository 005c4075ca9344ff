//! SDNet (Song et al., BMVC 2018) as the first author's DSSMD code re-implements it: a stereo
//! encoder and a dehazing encoder to 1/64, whose outputs are concatenated and decoded twice, to
//! disparity at four scales and to transmission, beside an airlight head.

use crate::airlight::AirlightHead;
use crate::config::SdNetConfig;
use crate::decoder::{Decoder, Output};
use crate::encoder::{DehazeEncoder, StereoEncoder};
use burn::prelude::*;

#[derive(Module, Debug)]
pub struct SdNet {
    pub stereo: StereoEncoder,
    pub dehaze: DehazeEncoder,
    pub disparity: Decoder,
    pub transmission: Decoder,
    pub airlight: AirlightHead,
}

/// What SDNet estimates for a pair.
#[derive(Clone, Debug)]
pub struct SdNetOutput {
    /// `[B, 1, H/s, W/s]` for s = 8, 4, 2, 1, in pixels of their scale.
    pub disparities: Vec<Tensor<4>>,
    /// `[B, 1, H, W]` in (0, 1).
    pub transmission: Tensor<4>,
    /// `[B, 1]` grey airlight in (0, 1).
    pub airlight: Tensor<2>,
}

/// The scales of [`SdNetOutput::disparities`], coarse to fine.
pub const SCALES: [usize; 4] = [8, 4, 2, 1];

impl SdNet {
    pub fn new(c: &SdNetConfig, device: &Device) -> Self {
        SdNet {
            stereo: StereoEncoder::new(c, device),
            dehaze: DehazeEncoder::new(c, device),
            disparity: Decoder::new(c, Output::Disparity, device),
            transmission: Decoder::new(c, Output::Transmission, device),
            airlight: AirlightHead::new(c, device),
        }
    }

    /// Foggy `[B, 3, H, W]` views in 0…1, H and W multiples of 64.
    pub fn forward(&self, left: Tensor<4>, right: Tensor<4>) -> SdNetOutput {
        let s = self.stereo.forward(left.clone(), right);
        let d = self.dehaze.forward(left.clone());
        let bottom = Tensor::cat(vec![s.s64.clone(), d.s64.clone()], 1);
        let disparities = self.disparity.forward(bottom.clone(), &s);
        let transmission = self
            .transmission
            .forward(bottom, &d)
            .pop()
            .expect("the transmission decoder has one output");
        SdNetOutput {
            disparities,
            transmission,
            airlight: self.airlight.forward(left),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::JointConfig;

    #[test]
    fn outputs_have_the_documented_shapes_and_ranges() {
        let dev = Device::flex();
        let JointConfig::Sdnet(c) = JointConfig::preset("sdnet-tiny").unwrap();
        let net = SdNet::new(&c, &dev);
        let x: Tensor<4> = Tensor::random(
            [2, 3, 64, 128],
            burn::tensor::Distribution::Uniform(0.0, 1.0),
            &dev,
        );
        let o = net.forward(x.clone(), x);
        let dims: Vec<[usize; 4]> = o.disparities.iter().map(|d| d.dims()).collect();
        assert_eq!(
            dims,
            vec![
                [2, 1, 8, 16],
                [2, 1, 16, 32],
                [2, 1, 32, 64],
                [2, 1, 64, 128]
            ]
        );
        assert_eq!(o.transmission.dims(), [2, 1, 64, 128]);
        assert_eq!(o.airlight.dims(), [2, 1]);
        let t: Vec<f32> = o.transmission.into_data().try_to_vec::<f32>().unwrap();
        assert!(t.iter().all(|v| *v > 0.0 && *v < 1.0));
        let d: Vec<f32> = o.disparities[3]
            .clone()
            .into_data()
            .try_to_vec::<f32>()
            .unwrap();
        assert!(d.iter().all(|v| *v >= 0.0));
    }
}
