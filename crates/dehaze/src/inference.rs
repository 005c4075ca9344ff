//! Running a trained dehazer: on one image (`fogbench dehaze --model ffa:W`), and on both views
//! before a stereo model (`ffa:W+MODEL`, `aod:W+MODEL`).

use crate::checkpoint;
use crate::error::DehazeError;
use crate::model::DehazeNet;
use burn::prelude::*;
use matcher::{MatchError, Matcher, OutputVersion, StereoInput};
use std::path::{Path, PathBuf};
use stereo_io::{DisparityMap, Image};

/// Output version of FFA-Net's dehazing (golden test: crates/models/tests/output_versions.rs);
/// bump it with the hash whenever the dehazed bytes change for the same weights.
pub const FFA_OUTPUT: OutputVersion = OutputVersion {
    family: "ffa",
    version: 1,
    golden: "3afaf424d7d254d2d378c379cf39f410561610de29b0e29195d98f316bd363ce",
    file: file!(),
};

/// Output version of AOD-Net's dehazing, as [`FFA_OUTPUT`] is FFA-Net's.
pub const AOD_OUTPUT: OutputVersion = OutputVersion {
    family: "aod",
    version: 1,
    golden: "83fc3ad6e737dc93bf68eb1e4c971db3de8b6479589599697d40849213b6431a",
    file: file!(),
};

/// A loaded dehazer.
pub struct Dehazer {
    pub(crate) network: DehazeNet,
    pub(crate) device: Device,
    pub(crate) path: PathBuf,
}

impl Dehazer {
    /// A `.cfd` this crate wrote, or an official FFA-Net `.pth` / `.pk` state dict.
    pub fn open(path: &Path, device: &str) -> Result<Self, DehazeError> {
        let device = netcore::device::device(device)?;
        let official = path
            .extension()
            .is_some_and(|e| e == "pth" || e == "pt" || e == "pk");
        let network = if official {
            DehazeNet::Ffa(crate::official::load(path, &device)?.1)
        } else {
            checkpoint::load(path, &device)?.network
        };
        Ok(Dehazer {
            network,
            device,
            path: path.to_path_buf(),
        })
    }

    /// Opens a file that must hold `network` (`aod-net` or `ffa-net`).
    pub fn open_as(path: &Path, device: &str, network: &str) -> Result<Self, DehazeError> {
        let d = Self::open(path, device)?;
        let holds = match d.network {
            DehazeNet::Aod(_) => "aod-net",
            DehazeNet::Ffa(_) => "ffa-net",
        };
        if holds != network {
            return Err(DehazeError::Weights {
                path: path.to_path_buf(),
                reason: format!("holds {holds}, not {network}"),
            });
        }
        Ok(d)
    }

    /// The output version of the network the weights hold.
    pub fn output_version(&self) -> OutputVersion {
        match self.network {
            DehazeNet::Aod(_) => AOD_OUTPUT,
            DehazeNet::Ffa(_) => FFA_OUTPUT,
        }
    }

    /// The dehazed image (RGB, 0…1; a grey input is dehazed as RGB).
    pub fn dehaze(&self, img: &Image) -> Result<Image, DehazeError> {
        let img = if img.channels == 3 {
            img.clone()
        } else {
            img.to_rgb()
        };
        let (w, h) = (img.width, img.height);
        if w == 0 || h == 0 {
            return Err(DehazeError::Image {
                width: w,
                height: h,
                reason: "empty".into(),
            });
        }
        let n = w * h;
        let mut planar = vec![0.0f32; 3 * n];
        for (i, px) in img.data.chunks_exact(3).enumerate() {
            for c in 0..3 {
                planar[c * n + i] = px[c];
            }
        }
        let x = Tensor::<4>::from_data(TensorData::new(planar, [1, 3, h, w]), &self.device);
        let y = self.network.forward(x).clamp(0.0, 1.0);
        let v: Vec<f32> = y.into_data().try_to_vec().map_err(|e| DehazeError::Image {
            width: w,
            height: h,
            reason: format!("{e:?}"),
        })?;
        let mut out = vec![0.0f32; 3 * n];
        for i in 0..n {
            for c in 0..3 {
                out[i * 3 + c] = v[c * n + i];
            }
        }
        Ok(Image::from_vec(w, h, 3, out))
    }
}

/// Dehazes both views with a learned dehazer, then runs `inner`.
pub struct DehazeThenMatch {
    /// `ffa:W` or `aod:W`, as named.
    pub label: String,
    /// The dehazer both views go through first.
    pub dehazer: Dehazer,
    /// The stereo model that matches the dehazed pair.
    pub inner: Box<dyn Matcher>,
}

impl Matcher for DehazeThenMatch {
    fn name(&self) -> String {
        format!("{}+{}", self.label, self.inner.name())
    }

    fn files(&self) -> Vec<PathBuf> {
        let mut f = vec![self.dehazer.path.clone()];
        f.extend(self.inner.files());
        f
    }

    fn output_versions(&self) -> Vec<OutputVersion> {
        let mut v = vec![self.dehazer.output_version()];
        v.extend(self.inner.output_versions());
        v
    }

    fn cacheable(&self) -> bool {
        self.inner.cacheable()
    }

    fn needs_clean_pair(&self) -> bool {
        self.inner.needs_clean_pair()
    }

    fn predict(&self, input: &StereoInput) -> Result<DisparityMap, MatchError> {
        input.check_sizes()?;
        let fail = |e: DehazeError| MatchError::Failed {
            model: self.label.clone(),
            source: Box::new(e),
        };
        let l = self.dehazer.dehaze(input.left).map_err(fail)?;
        let r = self.dehazer.dehaze(input.right).map_err(fail)?;
        let mut inner = *input;
        inner.left = &l;
        inner.right = &r;
        self.inner.predict(&inner)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::DehazeConfig;
    use std::sync::{Arc, Mutex};

    /// Records the views it is given.
    struct Spy(Arc<Mutex<Vec<Image>>>);

    impl Matcher for Spy {
        fn name(&self) -> String {
            "spy".into()
        }
        fn output_versions(&self) -> Vec<OutputVersion> {
            vec![]
        }
        fn predict(&self, input: &StereoInput) -> Result<DisparityMap, MatchError> {
            let mut seen = self.0.lock().unwrap();
            seen.push(input.left.clone());
            seen.push(input.right.clone());
            Ok(DisparityMap::from_vec(
                input.left.width,
                input.left.height,
                vec![0.0; input.left.width * input.left.height],
            ))
        }
    }

    #[test]
    fn the_stereo_model_sees_exactly_the_dehazed_views() {
        let dev = Device::flex();
        dev.seed(4);
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("w.cfd");
        let meta = checkpoint::Meta {
            format: checkpoint::FORMAT,
            network: DehazeConfig::preset("ffa-tiny").unwrap(),
            step: 0,
            seed: 4,
            config_sha256: String::new(),
        };
        checkpoint::save(&p, &meta, &DehazeNet::new(&meta.network, &dev), None).unwrap();
        let img = |k: f32| {
            Image::from_vec(
                9,
                7,
                3,
                (0..9 * 7 * 3)
                    .map(|i| ((i as f32 * k).sin() + 1.0) / 2.0)
                    .collect(),
            )
        };
        let (l, r) = (img(0.3), img(0.7));
        let seen = Arc::new(Mutex::new(vec![]));
        let m = DehazeThenMatch {
            label: "ffa:w".into(),
            dehazer: Dehazer::open_as(&p, "cpu", "ffa-net").unwrap(),
            inner: Box::new(Spy(seen.clone())),
        };
        m.predict(&StereoInput::new(&l, &r)).unwrap();
        let d = Dehazer::open(&p, "cpu").unwrap();
        let want = [d.dehaze(&l).unwrap(), d.dehaze(&r).unwrap()];
        assert_ne!(want[0].data, l.data);
        assert!(want[0].data.iter().all(|v| (0.0..=1.0).contains(v)));
        assert_eq!(*seen.lock().unwrap(), want.to_vec());
        assert_eq!(m.name(), "ffa:w+spy");
        let e = Dehazer::open_as(&p, "cpu", "aod-net")
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("holds ffa-net"), "{e}");
    }
}
