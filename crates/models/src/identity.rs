//! A model's identity for caches and provenance records: its canonical name with parameters,
//! plus the SHA-256 of every file the model says it depends on (weights, the scripts and data a
//! command declares), so that retrained weights or an edited script never pass for the old ones,
//! and the output versions of the code that makes its maps, so that an upgrade that changes them
//! never serves the old ones either.

use matcher::Matcher;
use std::path::Path;

/// `name file <sha256> … output sgm@1 …` for the model built from `spec` (the spec itself when
/// it did not build, so a failing model still has a stable identity).
pub fn identity(spec: &str, built: Option<&dyn Matcher>) -> String {
    let Some(m) = built else {
        return spec.to_string();
    };
    let mut id = m.name();
    let versions = m.output_versions();
    let mut files = m.files();
    files.sort();
    files.dedup();
    for f in files {
        let h = stereo_io::provenance::file_sha256(&f)
            .unwrap_or_else(|| format!("unreadable {}", Path::display(&f)));
        id.push_str(&format!(" file {h}"));
    }
    if !versions.is_empty() {
        id.push_str(&format!(" output {}", matcher::output_tag(&versions)));
    }
    id
}

/// `spec` with its network run on burn device `device` (`cpu`, `wgpu`, `cuda`, …): a
/// `device=` parameter set or replaced; `None` when the model is not a network (SGM, `cmd:`, …
/// run on the CPU whatever the device). A bare shipped name (`sdnet`) gets `sdnet:device=…`.
/// Dehazing stages (`dcp+`, `ffa:W+`) keep their place.
pub fn on_device(spec: &str, device: &str) -> Option<String> {
    let parsed = matcher::ModelSpec::parse(spec).ok()?;
    if !crate::Model::from_name(&parsed.name).is_some_and(crate::Model::is_network) {
        return None;
    }
    let prefix: String = parsed.stages.iter().map(|s| format!("{s}+")).collect();
    let body = spec
        .trim()
        .strip_prefix(prefix.as_str())
        .unwrap_or(spec)
        .trim();
    let d = format!("device={device}");
    let Some((name, tail)) = body.split_once(':') else {
        return Some(format!("{prefix}{body}:{d}"));
    };
    let mut parts: Vec<&str> = tail
        .split(',')
        .filter(|p| !p.trim().is_empty() && !p.trim_start().starts_with("device="))
        .collect();
    parts.push(&d);
    Some(format!("{prefix}{name}:{}", parts.join(",")))
}

#[cfg(test)]
mod tests {
    use super::{identity, on_device};

    #[test]
    fn declared_and_named_files_decide_a_command_identity() {
        let dir = tempfile::tempdir().unwrap();
        let (script, weights) = (dir.path().join("run.sh"), dir.path().join("model.pt"));
        std::fs::write(&script, "echo 1").unwrap();
        std::fs::write(&weights, "w1").unwrap();
        let spec = format!(
            "cmd[files={},timeout=9]:sh {} {{left}} {{right}} {{out}}",
            weights.display(),
            script.display()
        );
        let id = |s: &str| identity(s, Some(crate::build_str(s).unwrap().as_ref()));
        let before = id(&spec);
        assert_eq!(before.matches(" file ").count(), 2, "{before}");
        std::fs::write(&weights, "w2").unwrap();
        let after_weights = id(&spec);
        assert_ne!(before, after_weights, "a declared file's bytes count");
        std::fs::write(&script, "echo 2").unwrap();
        assert_ne!(
            after_weights,
            id(&spec),
            "the script the command runs counts"
        );
        // A list value runs on past its commas; a declared file that is missing is an error.
        let two = format!("cmd[files={},{}]:true", weights.display(), script.display());
        assert_eq!(id(&two).matches(" file ").count(), 2);
        let e = crate::build_str("cmd[files=/no/such/file.pt]:true")
            .err()
            .unwrap();
        assert!(
            e.to_string().contains("/no/such/file.pt is not a file"),
            "{e}"
        );
        // Predictions are read afresh: never cached; a dehazer in front keeps that.
        assert!(!crate::build_str("preds:/tmp").unwrap().cacheable());
        assert!(!crate::build_str("dcp+preds:/tmp").unwrap().cacheable());
        assert!(crate::build_str("sgm").unwrap().cacheable());
    }

    #[test]
    fn every_setting_that_can_change_a_map_changes_the_identity() {
        let id = |s: &str| identity(s, Some(crate::build_str(s).unwrap().as_ref()));
        // The defaults spelled out are the same model.
        assert_eq!(id("sgm"), id("sgm:paths=5,disp=192,p1=6,p2=40,subpixel=1"));
        let settings = [
            "paths=8",
            "paths=3",
            "disp=128",
            "window=5x5",
            "cost=adcensus",
            "p1=7",
            "p2=41",
            "adaptive=1",
            "uniq=6",
            "lr=2",
            "speckle=50",
            "speckle_range=3",
            "median=0",
            "subpixel=0",
        ];
        let mut seen = vec![id("sgm")];
        for s in settings {
            let i = id(&format!("sgm:{s}"));
            assert!(!seen.contains(&i), "sgm:{s} shares an identity: {i}");
            seen.push(i);
        }
        for s in ["radius=3", "cost=census", "uniq=11", "disp=64"] {
            assert_ne!(id("bm"), id(&format!("bm:{s}")), "bm:{s}");
        }
        // The code's output versions are part of it, the stages' in front of the model's.
        assert!(id("sgm").ends_with(" output sgm@1"), "{}", id("sgm"));
        assert!(id("dcp+sgm").ends_with(" output dcp@1 sgm@1"));
        assert!(id("sgm:scale=0.5").ends_with(" output rescale@1 sgm@1"));
        assert!(!id("cmd:true").contains(" output "));
        assert_ne!(id("cmd:true"), id("cmd[ext=png]:true"));
        assert_eq!(id("cmd:true"), id("cmd[timeout=5]:true"));
    }

    #[test]
    fn device_goes_to_networks_only() {
        assert_eq!(
            on_device("cfdnet:w.cfd", "wgpu").as_deref(),
            Some("cfdnet:w.cfd,device=wgpu")
        );
        assert_eq!(
            on_device("raft-stereo:w.pth,device=cpu,iters=7", "wgpu").as_deref(),
            Some("raft-stereo:w.pth,iters=7,device=wgpu")
        );
        assert_eq!(
            on_device("dcp+cfdnet:w.cfd", "cuda").as_deref(),
            Some("dcp+cfdnet:w.cfd,device=cuda")
        );
        assert_eq!(
            on_device("ffa:f.cfd,device=cpu+cfdnet:w.cfd,device=cpu", "wgpu").as_deref(),
            Some("ffa:f.cfd,device=cpu+cfdnet:w.cfd,device=wgpu")
        );
        // A bare shipped network, with or without parameters.
        assert_eq!(
            on_device("sdnet", "wgpu").as_deref(),
            Some("sdnet:device=wgpu")
        );
        assert_eq!(
            on_device("cfdnet:iters=4", "wgpu").as_deref(),
            Some("cfdnet:iters=4,device=wgpu")
        );
        assert_eq!(
            on_device("cfdnet:device=cpu", "wgpu").as_deref(),
            Some("cfdnet:device=wgpu")
        );
        assert_eq!(on_device("sgm:disp=64", "wgpu"), None);
        assert_eq!(on_device("sgm", "wgpu"), None);
        assert_eq!(on_device("cmd:run cfdnet:x", "wgpu"), None);
    }
}
