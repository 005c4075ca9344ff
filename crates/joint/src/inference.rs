//! Running a trained joint network: the disparity of a foggy pair (as any stereo matcher, for
//! `predict`, `densify` and `bench`) and beside it the network's transmission and airlight
//! estimates.

use crate::checkpoint;
use crate::config::JointConfig;
use crate::error::JointError;
use crate::model::JointNet;
use burn::prelude::*;
use matcher::{FogEstimate, MatchError, Matcher, OutputVersion, StereoInput};
use netcore::image::{padded_tensor, padding};
use std::path::{Path, PathBuf};
use stereo_io::{DisparityMap, Image};

/// Output version of SDNet's disparity and fog estimates (golden test:
/// crates/models/tests/output_versions.rs); bump it with the hash whenever they change for the
/// same weights.
pub const SDNET_OUTPUT: OutputVersion = OutputVersion {
    family: "sdnet",
    version: 1,
    golden: "4dbaf65c93a17197250550dab506b67a44049b7ce7dbf65ac99ec0a5255f252f",
    file: file!(),
};

/// Output version of SSMDNet, as [`SDNET_OUTPUT`] is SDNet's.
pub const SSMDNET_OUTPUT: OutputVersion = OutputVersion {
    family: "ssmdnet",
    version: 1,
    golden: "1146bbbbd1f0bb1c6662d952a0b0d9d2e57f2c1047a043e8d8b69683d2860f9c",
    file: file!(),
};

/// Output version of FoggyStereo, as [`SDNET_OUTPUT`] is SDNet's.
pub const FOGGYSTEREO_OUTPUT: OutputVersion = OutputVersion {
    family: "foggystereo",
    version: 1,
    golden: "9d6e4563a13d77fab79e0dfc24c7f110968c6cfecf5723b0ab9adcc69695a98c",
    file: file!(),
};

/// What a joint network estimates for one pair, at the input's size.
#[derive(Clone, Debug)]
pub struct Estimate {
    /// The left view's disparity in pixels (the network's last, full-resolution output).
    pub disparity: DisparityMap,
    /// Left-view transmission, row-major `width × height`.
    pub transmission: Vec<f32>,
    /// Grey airlight.
    pub airlight: f32,
}

/// A loaded joint network.
pub struct JointMatcher {
    pub(crate) name: String,
    pub(crate) network: JointNet,
    /// The configuration the network was built from (its file's, or the training run's).
    pub config: JointConfig,
    pub(crate) device: Device,
    pub(crate) path: PathBuf,
}

impl JointMatcher {
    /// Opens a `.cfd` this crate wrote.
    pub fn open(name: &str, path: &Path, device: &str) -> Result<Self, JointError> {
        let device = netcore::device::device(device)?;
        let l = checkpoint::load(path, &device)?;
        Ok(JointMatcher {
            name: name.to_string(),
            network: l.network,
            config: l.meta.network,
            device,
            path: path.to_path_buf(),
        })
    }

    /// The network on a network-ready model (validation during training).
    pub fn from_network(network: JointNet, config: JointConfig, device: &Device) -> Self {
        JointMatcher {
            name: config.name().to_string(),
            network,
            config,
            device: device.clone(),
            path: PathBuf::new(),
        }
    }

    /// Disparity, transmission and airlight of a foggy pair (sides padded to the network's
    /// multiple with replicated borders, the outputs cropped back).
    pub fn estimate(&self, left: &Image, right: &Image) -> Result<Estimate, JointError> {
        let (w, h) = (left.width, left.height);
        let bad = |reason: String| JointError::Image {
            width: w,
            height: h,
            reason,
        };
        if (right.width, right.height) != (w, h) {
            return Err(bad(format!(
                "the right view is {}x{}",
                right.width, right.height
            )));
        }
        if w < 2 || h < 2 {
            return Err(bad("too small".into()));
        }
        let pad = padding(w, h, self.config.multiple());
        let t = |i: &Image| padded_tensor(i, pad, 1.0, &self.device);
        let out = self.network.forward(t(left), t(right));
        let (l, _, top, _) = pad;
        let crop = |x: Tensor<4>| -> Result<Vec<f32>, JointError> {
            x.narrow(2, top, h)
                .narrow(3, l, w)
                .into_data()
                .try_to_vec()
                .map_err(|e| bad(format!("{e:?}")))
        };
        let d = out
            .disparities
            .last()
            .cloned()
            .ok_or_else(|| bad("no disparity output".into()))?;
        let airlight: Vec<f32> = out
            .airlight
            .into_data()
            .try_to_vec()
            .map_err(|e| bad(format!("{e:?}")))?;
        Ok(Estimate {
            disparity: DisparityMap::from_vec(w, h, crop(d)?),
            transmission: crop(out.transmission)?,
            airlight: airlight.first().copied().unwrap_or(f32::NAN),
        })
    }
}

impl Matcher for JointMatcher {
    fn name(&self) -> String {
        self.name.clone()
    }

    fn files(&self) -> Vec<PathBuf> {
        vec![self.path.clone()]
    }

    fn output_versions(&self) -> Vec<OutputVersion> {
        vec![match self.network {
            JointNet::Sdnet(_) => SDNET_OUTPUT,
            JointNet::Ssmdnet(_) => SSMDNET_OUTPUT,
            JointNet::Foggystereo(_) => FOGGYSTEREO_OUTPUT,
        }]
    }

    fn predict(&self, input: &StereoInput) -> Result<DisparityMap, MatchError> {
        self.predict_with_fog(input).map(|(d, _)| d)
    }

    fn estimates_fog(&self) -> bool {
        true
    }

    fn predict_with_fog(
        &self,
        input: &StereoInput,
    ) -> Result<(DisparityMap, Option<FogEstimate>), MatchError> {
        input.check_sizes()?;
        let e = self
            .estimate(input.left, input.right)
            .map_err(|e| MatchError::Failed {
                model: self.name.clone(),
                source: Box::new(e),
            })?;
        let (w, h) = (e.disparity.width, e.disparity.height);
        let fog = FogEstimate {
            transmission: Some(DisparityMap::from_vec(w, h, e.transmission)),
            airlight: Some([e.airlight; 3]),
        };
        Ok((e.disparity, Some(fog)))
    }
}
