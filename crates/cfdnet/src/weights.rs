//! Loading RAFT-Stereo's official PyTorch state dicts into [`RaftStereo`]: every parameter of
//! our module tree is named by its path, translated to the official key (anchors §1.12), shape-
//! checked and replaced. Missing or mis-shaped keys are errors naming them; keys the official
//! code constructs but never runs for this configuration are ignored and listed.

use crate::error::CfdError;
use crate::model::RaftStereo;
use crate::paths::PathStack;
use crate::pth::PthTensor;
use burn::module::{ModuleMapper, Param};
use burn::prelude::*;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// What a load did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LoadReport {
    /// Parameters replaced from the file.
    pub applied: usize,
    /// Our parameters that RAFT-Stereo does not have (the converter), left as initialised.
    pub kept: Vec<String>,
    /// File keys deliberately not used: BatchNorm counters, `norm3` duplicates, modules of GRU
    /// levels this configuration does not run.
    pub ignored: Vec<String>,
    /// File keys that match nothing (an error when strict).
    pub unexpected: Vec<String>,
}

/// Our module path → the official state-dict key (without `module.`).
pub fn official_key(path: &str) -> String {
    let mut s: Vec<String> = path.split('.').map(str::to_string).collect();
    if s.len() > 1 && (s[0] == "fnet" || s[0] == "cnet") && s[1] == "trunk" {
        s.remove(1);
    }
    // The shared-backbone feature head is RAFTStereo.conv2, not part of cnet.
    if s.len() > 2 && s[0] == "cnet" && s[1] == "conv2" {
        s.remove(0);
    }
    let n = s.len();
    for i in 0..n {
        let sub = |v: &str, a: &str, b: &str| -> Option<String> {
            match v {
                x if x == a => Some("0".into()),
                x if x == b => Some("1".into()),
                _ => None,
            }
        };
        match s[i].as_str() {
            "downsample" if i + 1 < n => {
                if let Some(v) = sub(&s[i + 1], "conv", "norm") {
                    s[i + 1] = v;
                }
            }
            "outputs08" | "outputs16" if i + 2 < n => {
                if let Some(v) = sub(&s[i + 2], "res", "conv") {
                    s[i + 2] = v;
                }
            }
            "conv2" if i == 0 && i + 1 < n => {
                if let Some(v) = sub(&s[1], "res", "conv") {
                    s[1] = v;
                }
            }
            "mask" if i > 0 && s[i - 1] == "update_block" && i + 1 < n => {
                s[i + 1] = match s[i + 1].as_str() {
                    "conv1" => "0".into(),
                    "conv2" => "2".into(),
                    o => o.into(),
                };
            }
            _ => {}
        }
    }
    if let Some(last) = s.last_mut() {
        *last = match last.as_str() {
            "gamma" => "weight".into(),
            "beta" => "bias".into(),
            o => o.into(),
        };
    }
    s.join(".")
}

struct Loader<'a> {
    state: &'a BTreeMap<String, PthTensor>,
    path: PathStack,
    used: BTreeSet<String>,
    missing: Vec<String>,
    misshaped: Vec<String>,
    kept: Vec<String>,
    applied: usize,
}

impl ModuleMapper for Loader<'_> {
    fn enter_module(&mut self, name: &str, container_type: &str) {
        self.path.enter(name, container_type);
    }

    fn exit_module(&mut self, _name: &str, container_type: &str) {
        self.path.exit(container_type);
    }

    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let ours = self.path.path();
        if ours.starts_with("converter.") {
            self.kept.push(ours);
            return param;
        }
        let key = official_key(&ours);
        let Some(t) = self.state.get(&key) else {
            self.missing.push(format!("{key} (ours: {ours})"));
            return param;
        };
        let want: Vec<usize> = param.lazy_shape().dims::<D>().to_vec();
        if t.shape != want {
            self.misshaped
                .push(format!("{key}: file {:?}, network {:?}", t.shape, want));
            return param;
        }
        self.used.insert(key);
        self.applied += 1;
        let data = TensorData::new(t.data.clone(), t.shape.clone());
        param.map(|old| Tensor::from_data(data, &old.device()))
    }
}

/// Prefixes of modules RAFT-Stereo builds whatever the number of GRU levels, which this
/// configuration never runs.
fn unbuilt_prefixes(net: &RaftStereo) -> Vec<&'static str> {
    let n = net.config.n_gru_layers;
    let mut v = vec![];
    if n < 3 {
        v.extend(["cnet.layer5.", "cnet.outputs32.", "update_block.gru32."]);
    }
    if n < 2 {
        v.extend(["cnet.layer4.", "cnet.outputs16.", "update_block.gru16."]);
    }
    v
}

/// Loads an official state dict (keys with or without `module.`) into `net`.
pub fn load_official(
    net: RaftStereo,
    state: &BTreeMap<String, PthTensor>,
    strict: bool,
    source: &Path,
) -> Result<(RaftStereo, LoadReport), CfdError> {
    let stripped: BTreeMap<String, PthTensor> = state
        .iter()
        .map(|(k, v)| {
            (
                k.strip_prefix("module.").unwrap_or(k).to_string(),
                v.clone(),
            )
        })
        .collect();
    let mut loader = Loader {
        state: &stripped,
        path: PathStack::default(),
        used: BTreeSet::new(),
        missing: vec![],
        misshaped: vec![],
        kept: vec![],
        applied: 0,
    };
    let unbuilt = unbuilt_prefixes(&net);
    let net = net.map(&mut loader);
    let fail = |reason: String| CfdError::Weights {
        path: source.to_path_buf(),
        reason,
    };
    if !loader.misshaped.is_empty() {
        return Err(fail(format!(
            "{} tensor(s) have the wrong shape for this configuration: {}",
            loader.misshaped.len(),
            loader.misshaped.join("; ")
        )));
    }
    if !loader.missing.is_empty() {
        return Err(fail(format!(
            "{} key(s) missing: {}",
            loader.missing.len(),
            loader.missing.join(", ")
        )));
    }
    let mut report = LoadReport {
        applied: loader.applied,
        kept: loader.kept,
        ..Default::default()
    };
    for (k, t) in &stripped {
        if loader.used.contains(k) {
            continue;
        }
        if k.ends_with("num_batches_tracked") || unbuilt.iter().any(|p| k.starts_with(p)) {
            report.ignored.push(k.clone());
            continue;
        }
        // `norm3` is the same module as `downsample.1`, saved twice: it must hold the same values.
        if k.contains(".norm3.") {
            let twin = k.replace(".norm3.", ".downsample.1.");
            if stripped.get(&twin).is_some_and(|d| d.data == t.data) {
                report.ignored.push(k.clone());
                continue;
            }
            return Err(fail(format!("{k} differs from its twin {twin}")));
        }
        report.unexpected.push(k.clone());
    }
    if strict && !report.unexpected.is_empty() {
        return Err(fail(format!(
            "{} key(s) match nothing in the {} configuration (use --strict false to ignore): {}",
            report.unexpected.len(),
            describe(&net),
            report.unexpected.join(", ")
        )));
    }
    Ok((net, report))
}

fn describe(net: &RaftStereo) -> String {
    let c = &net.config;
    format!(
        "n_gru_layers={}, n_downsample={}, shared_backbone={}",
        c.n_gru_layers, c.n_downsample, c.shared_backbone
    )
}

#[cfg(test)]
mod tests {
    use super::official_key;

    #[test]
    fn our_paths_translate_to_the_official_keys() {
        let cases = [
            ("fnet.trunk.conv1.weight", "fnet.conv1.weight"),
            ("cnet.trunk.norm1.gamma", "cnet.norm1.weight"),
            (
                "cnet.trunk.layer2.0.downsample.conv.weight",
                "cnet.layer2.0.downsample.0.weight",
            ),
            (
                "cnet.trunk.layer2.0.downsample.norm.running_var",
                "cnet.layer2.0.downsample.1.running_var",
            ),
            (
                "cnet.outputs08.1.res.conv2.bias",
                "cnet.outputs08.1.0.conv2.bias",
            ),
            ("cnet.outputs16.0.conv.weight", "cnet.outputs16.0.1.weight"),
            ("cnet.outputs32.1.weight", "cnet.outputs32.1.weight"),
            ("cnet.conv2.res.conv1.weight", "conv2.0.conv1.weight"),
            ("cnet.conv2.conv.bias", "conv2.1.bias"),
            (
                "update_block.mask.conv2.weight",
                "update_block.mask.2.weight",
            ),
            (
                "update_block.flow_head.conv2.weight",
                "update_block.flow_head.conv2.weight",
            ),
            ("context_zqr_convs.2.bias", "context_zqr_convs.2.bias"),
        ];
        for (ours, theirs) in cases {
            assert_eq!(official_key(ours), theirs, "{ours}");
        }
    }
}
