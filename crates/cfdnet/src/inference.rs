//! Inference behind fogbench's [`Matcher`] trait: a trained `.cfd` (student, teacher or
//! converted RAFT-Stereo) or an official RAFT-Stereo `.pth`, with RAFT-Stereo's input handling:
//! 0…255 RGB, replicate padding to a multiple of 32 split evenly (extra pixel right/bottom),
//! unpadding, positive disparity out.

use crate::checkpoint::{self, Meta, Network};
use crate::config::{NormKind, RaftStereoConfig};
use crate::error::{CfdError, DetectError};
use crate::model::RaftStereo;
use crate::pth::{PthTensor, read_state_dict};
use crate::teacher::Quad;
use crate::weights::{LoadReport, load_official};
use burn::prelude::*;
use matcher::{MatchError, Matcher, OutputVersion, StereoInput};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use stereo_io::{DisparityMap, Image};

/// Output version of the RAFT-Stereo backbone's inference: CFDNet students, converted and
/// official RAFT-Stereo weights (golden test: crates/models/tests/output_versions.rs); bump it
/// with the hash whenever their disparities change for the same weights.
pub const RAFT_STEREO_OUTPUT: OutputVersion = OutputVersion {
    family: "raft-stereo",
    version: 1,
    golden: "6dde52c735617875880491a4621e605440caa2b1d3cc3ef34117661368d88294",
    file: file!(),
};

/// Output version of the CFDNet teacher's inference (clean and foggy pair), as
/// [`RAFT_STEREO_OUTPUT`] is the students'.
pub const CFDNET_TEACHER_OUTPUT: OutputVersion = OutputVersion {
    family: "cfdnet-teacher",
    version: 1,
    golden: "6533cfa0aa9de67b4925129270ce501ecdcea42f2585feacd87efea831b320c7",
    file: file!(),
};

/// The network configuration an official state dict was saved from, read off its keys and
/// shapes: shared backbone (no `fnet.*`), downsampling (mask head width), GRU levels and widths
/// (`context_zqr_convs`), context normalisation (which norm keys exist).
pub fn detect_config(state: &BTreeMap<String, PthTensor>) -> Result<RaftStereoConfig, DetectError> {
    let key = |k: &str| state.get(k).or_else(|| state.get(&format!("module.{k}")));
    let mut cfg = RaftStereoConfig::new();
    cfg.shared_backbone = key("fnet.conv1.weight").is_none();
    let mask = key("update_block.mask.2.weight").ok_or(DetectError::MissingKey {
        key: "update_block.mask.2.weight",
    })?;
    // 9·f² outputs exactly: a width between two factors is no RAFT-Stereo mask head.
    let f2 = (mask.shape[0] % 9 == 0).then_some(mask.shape[0] / 9);
    cfg.n_downsample = match f2 {
        Some(4) => 1,
        Some(16) => 2,
        Some(64) => 3,
        _ => {
            return Err(DetectError::MaskHead {
                outputs: mask.shape[0],
            });
        }
    };
    let mut hidden = vec![];
    while let Some(t) = key(&format!("context_zqr_convs.{}.weight", hidden.len())) {
        hidden.push(t.shape[0] / 3);
    }
    if hidden.is_empty() {
        return Err(DetectError::MissingKey {
            key: "context_zqr_convs",
        });
    }
    cfg.n_gru_layers = hidden.len();
    // RAFT-Stereo builds all three levels' GRUs; widths of unused levels follow the last.
    while hidden.len() < 3 {
        hidden.push(*hidden.last().unwrap_or(&128));
    }
    cfg.hidden_dims = hidden;
    cfg.context_norm = if key("cnet.norm1.running_mean").is_some() {
        NormKind::Batch
    } else if key("cnet.norm1.weight").is_some() {
        NormKind::Group
    } else {
        NormKind::Instance
    };
    if let Some(c) = key("update_block.encoder.convc1.weight") {
        // corr planes = levels·(2r+1); the official defaults (4, 4) give 36.
        if c.shape[1] != cfg.corr_planes() {
            return Err(DetectError::CorrPlanes { planes: c.shape[1] });
        }
    }
    if cfg.shared_backbone {
        cfg.slow_fast_gru = true; // the realtime model's setting
        cfg.iters = 7;
    } else {
        cfg.iters = 32; // RAFT-Stereo's --valid_iters
    }
    cfg.validate()?;
    Ok(cfg)
}

/// Reads an official `.pth` into a RAFT-Stereo network of its detected configuration.
pub fn load_pth(
    path: &Path,
    strict: bool,
    device: &Device,
) -> Result<(RaftStereo, LoadReport), CfdError> {
    let state = read_state_dict(path)?;
    let cfg = detect_config(&state).map_err(|source| CfdError::Detect {
        path: path.to_path_buf(),
        source,
    })?;
    load_official(RaftStereo::new(&cfg, device), &state, strict, path)
}

/// Initialises `net` from `path`: an official `.pth` (loaded non-strictly; the converter keeps
/// its initialisation) or a `.cfd` of the same configuration.
pub fn init_from(net: Network, path: &Path, device: &Device) -> Result<Network, CfdError> {
    if path.extension().is_some_and(|e| e == "pth" || e == "pt") {
        let state = read_state_dict(path)?;
        return Ok(match net {
            Network::Student(s) => Network::Student(load_official(s, &state, false, path)?.0),
            Network::Teacher(mut t) => {
                t.net = load_official(t.net, &state, false, path)?.0;
                Network::Teacher(t)
            }
        });
    }
    let l = checkpoint::load(path, device)?;
    match (net, l.network) {
        (Network::Student(_), Network::Student(s)) => Ok(Network::Student(s)),
        (Network::Teacher(_), Network::Teacher(t)) => Ok(Network::Teacher(t)),
        // A student may start from its teacher's network.
        (Network::Student(_), Network::Teacher(t)) => Ok(Network::Student(t.net)),
        (Network::Teacher(mut t), Network::Student(s)) => {
            t.net = s;
            Ok(Network::Teacher(t))
        }
    }
}

/// Converts an official `.pth` to a `.cfd` (fast to load, carries its configuration).
pub fn convert_pth(input: &Path, output: &Path, strict: bool) -> Result<LoadReport, CfdError> {
    let device = Device::flex();
    let (net, report) = load_pth(input, strict, &device)?;
    let meta = Meta::untrained_student(net.config.clone(), "raft-stereo");
    checkpoint::save(output, &meta, Network::Student(net), None)?;
    Ok(report)
}

/// A network ready to predict.
pub struct NetMatcher {
    pub(crate) name: String,
    pub(crate) network: Network,
    pub(crate) device: Device,
    pub(crate) iters: usize,
    pub(crate) path: PathBuf,
}

impl NetMatcher {
    /// Opens a `.cfd` or an official `.pth`.
    pub fn open(
        name: &str,
        path: &Path,
        iters: Option<usize>,
        device: &str,
        strict: bool,
    ) -> Result<Self, CfdError> {
        let device = crate::device::device(device)?;
        let (network, default_iters) = if path.extension().is_some_and(|e| e == "pth" || e == "pt")
        {
            let (net, _) = load_pth(path, strict, &device)?;
            let it = net.config.iters;
            (Network::Student(net), it)
        } else {
            let l = checkpoint::load(path, &device)?;
            (l.network, l.meta.network.iters)
        };
        Ok(NetMatcher {
            name: name.to_string(),
            network,
            device,
            iters: iters.unwrap_or(default_iters),
            path: path.to_path_buf(),
        })
    }

    fn config(&self) -> &RaftStereoConfig {
        match &self.network {
            Network::Student(s) => &s.config,
            Network::Teacher(t) => &t.net.config,
        }
    }
}

pub use netcore::image::padding;

/// An image as `[1, 3, H + pads, W + pads]` in 0…255 with replicated borders.
fn padded_tensor(img: &Image, pad: (usize, usize, usize, usize), dev: &Device) -> Tensor<4> {
    netcore::image::padded_tensor(img, pad, 255.0, dev)
}

impl Matcher for NetMatcher {
    fn name(&self) -> String {
        self.name.clone()
    }

    fn files(&self) -> Vec<PathBuf> {
        vec![self.path.clone()]
    }

    fn output_versions(&self) -> Vec<OutputVersion> {
        vec![match self.network {
            Network::Student(_) => RAFT_STEREO_OUTPUT,
            Network::Teacher(_) => CFDNET_TEACHER_OUTPUT,
        }]
    }

    fn needs_clean_pair(&self) -> bool {
        matches!(self.network, Network::Teacher(_))
    }

    fn predict(&self, input: &StereoInput) -> Result<DisparityMap, MatchError> {
        input.check_sizes()?;
        let (w, h) = (input.left.width, input.left.height);
        if w < 2 || h < 2 {
            return Err(MatchError::Model {
                model: self.name.clone(),
                reason: format!("image {w}x{h} is too small"),
            });
        }
        let pad = padding(w, h, 32.max(1 << (self.config().n_downsample + 2)));
        let t = |i: &Image| padded_tensor(i, pad, &self.device);
        let out = match &self.network {
            Network::Student(s) => s.forward(t(input.left), t(input.right), self.iters, true),
            Network::Teacher(teacher) => {
                let (cl, cr) = input.clean.ok_or_else(|| MatchError::NeedsCleanPair {
                    model: self.name.clone(),
                })?;
                let q = Quad {
                    clean_left: t(cl),
                    clean_right: t(cr),
                    fog_left: t(input.left),
                    fog_right: t(input.right),
                };
                teacher.forward(&q, self.iters, true).refined
            }
        };
        let d = out
            .disparities
            .last()
            .cloned()
            .ok_or_else(|| MatchError::Model {
                model: self.name.clone(),
                reason: "no iterations".into(),
            })?;
        let (l, _, top, _) = pad;
        let d = d.narrow(2, top, h).narrow(3, l, w);
        let v: Vec<f32> = d.into_data().try_to_vec().map_err(|e| MatchError::Model {
            model: self.name.clone(),
            reason: format!("{e:?}"),
        })?;
        Ok(DisparityMap::from_vec(w, h, v))
    }
}

#[cfg(test)]
mod tests {
    use super::{DetectError, PthTensor, detect_config, padding};

    #[test]
    fn a_mask_head_between_two_factors_is_refused() {
        // 9·4 = 36 outputs is factor 2; 37 and 40 are no factor (integer division took them
        // for 2 before).
        for (outputs, ok) in [(36, true), (37, false), (40, false), (144, true)] {
            let mut state = std::collections::BTreeMap::new();
            let t = |shape: Vec<usize>| PthTensor {
                data: vec![0.0; shape.iter().product()],
                shape,
                dtype: "FloatStorage".into(),
            };
            state.insert(
                "update_block.mask.2.weight".into(),
                t(vec![outputs, 1, 1, 1]),
            );
            state.insert("context_zqr_convs.0.weight".into(), t(vec![3 * 8, 1, 1, 1]));
            let r = detect_config(&state);
            assert_eq!(
                !matches!(r, Err(DetectError::MaskHead { .. })),
                ok,
                "{outputs} outputs: {r:?}"
            );
        }
    }

    #[test]
    fn padding_matches_raft_stereo_input_padder() {
        // KITTI 1242×375 → 1248×384: 6 wide (3 + 3), 9 high (4 top, 5 bottom).
        assert_eq!(padding(1242, 375, 32), (3, 3, 4, 5));
        assert_eq!(padding(192, 96, 32), (0, 0, 0, 0));
        assert_eq!(padding(33, 1, 32), (15, 16, 15, 16));
    }
}
