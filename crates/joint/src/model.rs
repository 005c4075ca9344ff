//! Every joint network behind one module, and what they estimate.

use crate::config::JointConfig;
use crate::foggystereo::FoggyStereo;
use crate::sdnet::SdNet;
use crate::ssmdnet::SsmdNet;
use burn::prelude::*;

/// What a joint network estimates for a pair.
#[derive(Clone, Debug)]
pub struct JointOutput {
    /// Coarse to fine, the last `[B, 1, H, W]`, in pixels of their scale: SDNet's and SSMDNet's
    /// at the scales of [`SCALES`], FoggyStereo's at full resolution only.
    pub disparities: Vec<Tensor<4>>,
    /// `[B, 1, H, W]` in (0, 1).
    pub transmission: Tensor<4>,
    /// `[B, 1]` grey airlight in (0, 1).
    pub airlight: Tensor<2>,
}

/// The scales of SDNet's and SSMDNet's [`JointOutput::disparities`], coarse to fine.
pub const SCALES: [usize; 4] = [8, 4, 2, 1];

// Built once and moved rarely; boxing would hide the variants from burn's Module derive.
#[allow(clippy::large_enum_variant)]
#[derive(Module, Debug)]
/// One joint network, of the variant of the [`JointConfig`] it was built from.
pub enum JointNet {
    /// From [`JointConfig::Sdnet`].
    Sdnet(SdNet),
    /// From [`JointConfig::Ssmdnet`].
    Ssmdnet(SsmdNet),
    /// From [`JointConfig::Foggystereo`].
    Foggystereo(FoggyStereo),
}

impl JointNet {
    /// A seeded initialisation with canonical parameter ids (so optimizer state reloads).
    pub fn new(cfg: &JointConfig, device: &Device) -> Self {
        netcore::record::canonical_ids(match cfg {
            JointConfig::Sdnet(c) => JointNet::Sdnet(SdNet::new(c, device)),
            JointConfig::Ssmdnet(c) => JointNet::Ssmdnet(SsmdNet::new(c, device)),
            JointConfig::Foggystereo(c) => JointNet::Foggystereo(FoggyStereo::new(c, device)),
        })
    }

    /// Foggy `[B, 3, H, W]` views in 0…1, sides multiples of [`JointConfig::multiple`].
    pub fn forward(&self, left: Tensor<4>, right: Tensor<4>) -> JointOutput {
        match self {
            JointNet::Sdnet(n) => n.forward(left, right),
            JointNet::Ssmdnet(n) => n.forward(left, right),
            JointNet::Foggystereo(n) => n.joint(n.forward(left, right)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::PRESETS;

    #[test]
    fn outputs_have_the_documented_shapes_and_ranges() {
        let dev = Device::flex();
        for p in PRESETS
            .iter()
            .filter(|p| p.ends_with("-tiny") && !p.starts_with("foggystereo"))
        {
            let net = JointNet::new(&JointConfig::preset(p).unwrap(), &dev);
            let x: Tensor<4> = Tensor::random(
                [2, 3, 64, 128],
                burn::tensor::Distribution::Uniform(0.0, 1.0),
                &dev,
            );
            let o = net.forward(x.clone(), x);
            let dims: Vec<[usize; 4]> = o.disparities.iter().map(burn::Tensor::dims).collect();
            assert_eq!(
                dims,
                vec![
                    [2, 1, 8, 16],
                    [2, 1, 16, 32],
                    [2, 1, 32, 64],
                    [2, 1, 64, 128]
                ],
                "{p}"
            );
            assert_eq!(o.transmission.dims(), [2, 1, 64, 128], "{p}");
            assert_eq!(o.airlight.dims(), [2, 1], "{p}");
            let t: Vec<f32> = o.transmission.into_data().try_to_vec::<f32>().unwrap();
            assert!(t.iter().all(|v| *v > 0.0 && *v < 1.0), "{p}");
            let d: Vec<f32> = o.disparities[3]
                .clone()
                .into_data()
                .try_to_vec::<f32>()
                .unwrap();
            assert!(d.iter().all(|v| *v >= 0.0), "{p}");
        }
    }

    #[test]
    fn foggystereo_gives_full_resolution_disparity_transmission_and_airlight() {
        let dev = Device::flex();
        let net = JointNet::new(&JointConfig::preset("foggystereo-tiny").unwrap(), &dev);
        let x: Tensor<4> = Tensor::random(
            [2, 3, 64, 96],
            burn::tensor::Distribution::Uniform(0.0, 1.0),
            &dev,
        );
        let o = net.forward(x.clone(), x);
        let dims: Vec<[usize; 4]> = o.disparities.iter().map(burn::Tensor::dims).collect();
        assert_eq!(dims, vec![[2, 1, 64, 96]]);
        assert_eq!(o.transmission.dims(), [2, 1, 64, 96]);
        assert_eq!(o.airlight.dims(), [2, 1]);
        let d: Vec<f32> = o.disparities[0].clone().into_data().try_to_vec().unwrap();
        // Soft argmin over 48 candidates of 4 px: within 0…188 px.
        assert!(d.iter().all(|v| (0.0..=188.0).contains(v)), "{:?}", &d[..4]);
        let t: Vec<f32> = o.transmission.into_data().try_to_vec().unwrap();
        assert!(t.iter().all(|v| *v > 0.0 && *v <= 1.0));
        let a: Vec<f32> = o.airlight.into_data().try_to_vec().unwrap();
        // The head starts near 0.8.
        assert!(a.iter().all(|v| (0.6..0.95).contains(v)), "{a:?}");
    }
}
