//! FFA-Net's official PyTorch weights (`zhilin007/FFA-Net`'s state dicts, as `torch.save`
//! writes them): module names mapped onto this crate's, read by `netcore`'s restricted `.pth`
//! reader (no pickle code runs), the number of blocks read off the keys.

use crate::config::FfaConfig;
use crate::error::{DehazeError, DetectError};
use crate::ffa::FfaNet;
use burn::prelude::*;
use netcore::pth::{PthTensor, read_state_dict};
use netcore::record::{Weights, apply_weights};
use std::collections::BTreeMap;
use std::path::Path;

/// This crate's module path of an official FFA-Net key (`g2.gp.0.calayer.ca.0.weight` →
/// `groups.1.blocks.0.calayer.down.weight`), `None` for keys no module holds.
pub fn our_name(key: &str, blocks: usize) -> Option<String> {
    let attention = |rest: &str, owner: &str| -> Option<String> {
        // CA / PA: Sequential(conv, ReLU, conv, Sigmoid) → down (0) and up (2).
        let (idx, param) = rest.split_once('.')?;
        let which = match idx {
            "0" => "down",
            "2" => "up",
            _ => return None,
        };
        Some(format!("{owner}.{which}.{param}"))
    };
    let parts: Vec<&str> = key.splitn(2, '.').collect();
    let (head, rest) = (parts.first()?, parts.get(1)?);
    match *head {
        "pre" => rest.strip_prefix("0.").map(|p| format!("pre.{p}")),
        "post" => {
            let (i, p) = rest.split_once('.')?;
            let n = match i {
                "0" => "post1",
                "1" => "post2",
                _ => return None,
            };
            Some(format!("{n}.{p}"))
        }
        "palayer" => attention(rest.strip_prefix("pa.")?, "palayer"),
        "ca" => {
            // Sequential(pool, conv, ReLU, conv, Sigmoid): convs at 1 and 3.
            let (i, p) = rest.split_once('.')?;
            let n = match i {
                "1" => "down",
                "3" => "up",
                _ => return None,
            };
            Some(format!("fusion.{n}.{p}"))
        }
        g if g.starts_with('g') => {
            let k: usize = g[1..].parse().ok()?;
            let rest = rest.strip_prefix("gp.")?;
            let (i, inner) = rest.split_once('.')?;
            let i: usize = i.parse().ok()?;
            let group = format!("groups.{}", k.checked_sub(1)?);
            if i == blocks {
                return Some(format!("{group}.tail.{inner}"));
            }
            let block = format!("{group}.blocks.{i}");
            if let Some(r) = inner.strip_prefix("calayer.ca.") {
                return attention(r, &format!("{block}.calayer"));
            }
            if let Some(r) = inner.strip_prefix("palayer.pa.") {
                return attention(r, &format!("{block}.palayer"));
            }
            Some(format!("{block}.{inner}"))
        }
        _ => None,
    }
}

/// The configuration an official state dict describes (dim 64 and 3 groups are fixed there).
pub fn detect(state: &BTreeMap<String, PthTensor>) -> Result<FfaConfig, DetectError> {
    let bare = |k: &String| k.strip_prefix("module.").unwrap_or(k).to_string();
    let blocks = state
        .keys()
        .map(bare)
        .filter(|k| k.starts_with("g1.gp.") && k.ends_with(".conv1.weight"))
        .count();
    if blocks == 0 || !state.keys().map(bare).any(|k| k == "pre.0.weight") {
        return Err(DetectError::NotFfaNet);
    }
    Ok(FfaConfig {
        groups: 3,
        blocks,
        dim: 64,
        normalize_input: true,
    })
}

/// The official network of `path` with its weights (the input normalisation of the official
/// data pipeline on, as the weights expect).
pub fn load(path: &Path, device: &Device) -> Result<(FfaConfig, FfaNet), DehazeError> {
    let state = read_state_dict(path)?;
    let werr = |reason: String| DehazeError::Weights {
        path: path.to_path_buf(),
        reason,
    };
    let cfg = detect(&state).map_err(|source| DehazeError::Detect {
        path: path.to_path_buf(),
        source,
    })?;
    let mut w: Weights = BTreeMap::new();
    for (k, t) in &state {
        // The released checkpoints were saved from nn.DataParallel.
        let bare = k.strip_prefix("module.").unwrap_or(k);
        let name = our_name(bare, cfg.blocks).ok_or_else(|| werr(format!("unexpected key {k}")))?;
        w.insert(name, (t.shape.clone(), t.data.clone()));
    }
    let net = apply_weights(FfaNet::new(&cfg, device), &w, path)?;
    Ok((cfg, net))
}

#[cfg(test)]
mod tests {
    use super::our_name;

    #[test]
    fn official_names_map_onto_ours() {
        let cases = [
            ("pre.0.weight", "pre.weight"),
            ("g1.gp.0.conv1.bias", "groups.0.blocks.0.conv1.bias"),
            (
                "g3.gp.18.calayer.ca.2.weight",
                "groups.2.blocks.18.calayer.up.weight",
            ),
            (
                "g2.gp.4.palayer.pa.0.bias",
                "groups.1.blocks.4.palayer.down.bias",
            ),
            ("g2.gp.19.weight", "groups.1.tail.weight"),
            ("ca.1.weight", "fusion.down.weight"),
            ("ca.3.bias", "fusion.up.bias"),
            ("palayer.pa.2.weight", "palayer.up.weight"),
            ("post.1.bias", "post2.bias"),
        ];
        for (k, want) in cases {
            assert_eq!(our_name(k, 19).as_deref(), Some(want), "{k}");
        }
        assert_eq!(our_name("ca.2.weight", 19), None);
        assert_eq!(our_name("g0.gp.0.conv1.weight", 19), None);
    }
}
