//! A model's identity for caches and provenance records: its canonical name with parameters,
//! plus the SHA-256 of every file its spec names (weights, scripts), so that retrained weights
//! or an edited script never pass for the old ones.

use matcher::Matcher;
use std::path::{Path, PathBuf};

/// Files a spec names (weights, scripts): tokens of the spec that are existing files.
pub fn named_files(spec: &str) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = spec
        .split([':', ',', ' ', '=', '\'', '"'])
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
