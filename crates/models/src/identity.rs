//! A model's identity for caches and provenance records: its canonical name with parameters,
//! plus the SHA-256 of every file its spec names (weights, scripts), so that retrained weights
//! or an edited script never pass for the old ones.

use matcher::Matcher;
use std::path::{Path, PathBuf};

/// Files a spec names (weights, scripts): tokens of the spec that are existing files.
pub fn named_files(spec: &str) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = spec
        .split([':', ',', ' ', '=', '\'', '"', '+'])
        .map(PathBuf::from)
        .filter(|p| !p.as_os_str().is_empty() && p.is_file())
        .collect();
    out.sort();
    out.dedup();
    out
}

/// `name file <sha256> …` for the model built from `spec` (the spec itself when it did not
/// build, so a failing model still has a stable identity).
pub fn identity(spec: &str, built: Option<&dyn Matcher>) -> String {
    let mut id = built.map(|m| m.name()).unwrap_or_else(|| spec.to_string());
    for f in named_files(spec) {
        let h = stereo_io::provenance::file_sha256(&f)
            .unwrap_or_else(|| format!("unreadable {}", Path::display(&f)));
        id.push_str(&format!(" file {h}"));
    }
    id
}

/// The networks, the models that run on a burn device.
const NETWORKS: [&str; 5] = ["cfdnet", "raft-stereo", "sdnet", "ssmdnet", "foggystereo"];

/// `spec` with its network run on burn device `device` (`cpu`, `wgpu`, `cuda`, …): a
/// `device=` parameter set or replaced; `None` when the model is not a network (SGM, `cmd:`, …
/// run on the CPU whatever the device). Dehazing stages (`dcp+`, `ffa:W+`) keep their place.
pub fn on_device(spec: &str, device: &str) -> Option<String> {
    let parsed = matcher::ModelSpec::parse(spec).ok()?;
    let prefix: String = parsed.stages.iter().map(|s| format!("{s}+")).collect();
    let body = spec.trim().strip_prefix(prefix.as_str()).unwrap_or(spec);
    let name = body.split([':', '[', ',']).next().unwrap_or(body);
    if !NETWORKS.contains(&name) || !body.contains(':') {
        return None;
    }
    let mut parts: Vec<&str> = body
        .split(',')
        .filter(|p| !p.trim_start().starts_with("device="))
        .collect();
    let d = format!("device={device}");
    parts.push(&d);
    Some(format!("{prefix}{}", parts.join(",")))
}

#[cfg(test)]
mod tests {
    use super::on_device;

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
        assert_eq!(on_device("sgm:disp=64", "wgpu"), None);
        assert_eq!(on_device("cmd:run cfdnet:x", "wgpu"), None);
    }
}
