//! Split selection: which samples of a dataset a command works on.
//!
//! A split is a file or a named rule:
//! - a file lists one sample per line (`#` comments); the first whitespace-separated field is a
//!   sample id or a path whose last three components end a sample's left-image path, so the
//!   first author's parameter lists (Magicboomliu/DSSMD `filenames/*.list`, `*_para.txt`)
//!   select their samples directly;
//! - `sceneflow-test` / `sceneflow-train`: FlyingThings3D `TEST` (4370 pairs) / `TRAIN`;
//! - `weather:NAME`: PixelAccurateDepth samples of one weather (`weather:clear`, `weather:fog45`),
//!   or DrivingStereo's (`weather:foggy`; `weather:rainy/full` for one size);
//! - `first:N`: the first N samples by id (quick runs).

use super::Dataset;
use crate::error::{IoError, Result};
use std::path::Path;

fn components_contain(id: &str, part: &str) -> bool {
    id.split('/').any(|c| c == part)
}

/// Number of trailing path components `listed` (a `/`-separated relative path from a list
/// file) shares with `path`.
pub fn trailing_match(listed: &str, path: &Path) -> usize {
    let a: Vec<&str> = listed
        .split('/')
        .filter(|c| !c.is_empty() && *c != ".")
        .collect();
    let b: Vec<String> = path
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    a.iter()
        .rev()
        .zip(b.iter().rev())
        .take_while(|(x, y)| **x == y.as_str())
        .count()
}

/// Whether a listed path names `path`: its last three components (or all, if fewer) match.
/// Lists written for another folder layout (DSSMD's `frames_cleanpass/flythings3d/TEST/…`)
/// thereby still find `FlyingThings3D/frames_cleanpass/TEST/…`.
pub fn path_matches(listed: &str, path: &Path) -> bool {
    let n = listed
        .split('/')
        .filter(|c| !c.is_empty() && *c != ".")
        .count();
    n > 0 && trailing_match(listed, path) >= n.min(3)
}

/// Restricts `ds` to the samples `spec` selects; an empty selection is an error.
pub fn apply(ds: &mut Dataset, spec: &str) -> Result<()> {
    let before = ds.samples.len();
    if spec == "sceneflow-test" || spec == "sceneflow-train" {
        let part = if spec.ends_with("test") {
            "TEST"
        } else {
            "TRAIN"
        };
        ds.samples.retain(|s| components_contain(&s.id, part));
    } else if let Some(w) = spec.strip_prefix("weather:") {
        // DrivingStereo ids start with the weather (and size): `foggy/half/…`; only its four
        // weathers count, so `weather:train` or `weather:TEST` select nothing.
        let prefix = format!("{w}/");
        let driving = super::drivingstereo::WEATHERS
            .iter()
            .any(|d| w.split('/').next() == Some(*d));
        ds.samples.retain(|s| {
            super::pixelaccurate::PixelAccurateId::parse(&s.id).is_some_and(|p| p.weather == w)
                || (driving && s.id.starts_with(&prefix))
        });
    } else if let Some(n) = spec.strip_prefix("first:") {
        let n: usize = n.parse().map_err(|_| IoError::Dataset {
            root: ds.root.clone(),
            reason: format!("split {spec:?}: N must be a count"),
        })?;
        ds.samples.truncate(n);
    } else {
        let path = Path::new(spec);
        let text = crate::bounded::read_text_bounded(path, crate::bounded::CONFIG_CAP).map_err(|e| IoError::Dataset {
            root: ds.root.clone(),
            reason: format!(
                "split {spec:?} is neither a known rule (sceneflow-test, sceneflow-train, weather:NAME, first:N) nor a readable file: {e}"
            ),
        })?;
        let wanted: Vec<String> = text
            .lines()
            .map(|l| l.split('#').next().unwrap_or("").trim())
            .filter(|l| !l.is_empty())
            .filter_map(|l| l.split_whitespace().next())
            .map(|t| t.trim_start_matches("./").to_string())
            .collect();
        let ids: std::collections::HashSet<&str> = wanted.iter().map(String::as_str).collect();
        let names = |w: &str, s: &super::Sample| {
            s.id == w || (w.contains('/') && s.left.to_string_lossy().ends_with(w))
        };
        ds.samples
            .retain(|s| ids.contains(s.id.as_str()) || wanted.iter().any(|w| names(w, s)));
        // An entry that names no sample (a list for another dataset, an incomplete copy) would
        // silently shrink what is scored: it is an error naming the first few.
        let unknown: Vec<&str> = wanted
            .iter()
            .map(String::as_str)
            .filter(|w| !ds.samples.iter().any(|s| names(w, s)))
            .collect();
        if !unknown.is_empty() {
            return Err(IoError::Dataset {
                root: ds.root.clone(),
                reason: format!(
                    "split {spec:?}: {} of its {} entries name no sample here (first: {})",
                    unknown.len(),
                    wanted.len(),
                    unknown
                        .iter()
                        .take(3)
                        .copied()
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            });
        }
    }
    if ds.samples.is_empty() {
        return Err(IoError::Dataset {
            root: ds.root.clone(),
            reason: format!("split {spec:?} selects none of the {before} samples"),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn listed_paths_match_by_their_last_components() {
        let p = Path::new("/d/FlyingThings3D/frames_cleanpass/TEST/A/0000/left/0006.png");
        assert!(path_matches(
            "frames_cleanpass/flythings3d/TEST/A/0000/left/0006.png",
            p
        ));
        assert_eq!(
            trailing_match("frames_cleanpass/flythings3d/TEST/A/0000/left/0006.png", p),
            5
        );
        assert!(!path_matches("TEST/A/0000/left/0007.png", p));
        assert!(path_matches(
            "training/image_2/000046_10.png",
            Path::new("/k/training/image_2/000046_10.png")
        ));
        assert!(!path_matches(
            "training/image_3/000046_10.png",
            Path::new("/k/training/image_2/000046_10.png")
        ));
    }
}
