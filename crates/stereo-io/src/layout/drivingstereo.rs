//! DrivingStereo (Yang et al., CVPR 2019), as its authors distribute it and as OpenStereo
//! expects it:
//! - train/test: `{train,test}-left-image/`, `-right-image/`, `-disparity-map/` (and
//!   `-depth-map/`, unused), each holding `<seq>/<seq>_<timestamp>.{jpg,png}` directly (the
//!   half-size archives) or under a `left-image-half-size/` / `left-image-full-size/` folder;
//! - the weather sets: `{foggy,rainy,sunny,cloudy}/left-image-half-size/<seq>_<timestamp>.jpg`,
//!   `right-image-…`, `disparity-map-…` (and the `-full-size` variants where released);
//! - calibration per sequence, KITTI-style: `calib_{train,test}/` or `calib/`, optionally under
//!   `half-image-calib/` / `full-image-calib/`, file `<seq>.txt`.
//!
//! Disparity is uint16 PNG, 0 invalid: ÷ 256 at half size, ÷ 128 at full size. Sample ids are
//! `{split or weather}/{half|full}/{stem}`, e.g. `foggy/half/2018-10-25-07-37-26_2018-10-25-07-40-08-139`.

use super::{CalibSource, Sample, has_ext, list_dir, stem, with_any_ext};
use crate::calib::KittiCameras;
use crate::disparity::DispFormat;
use crate::error::{IoError, Result};
use std::path::{Path, PathBuf};

/// The weather subsets, 500 frames each.
pub const WEATHERS: [&str; 4] = ["foggy", "rainy", "sunny", "cloudy"];

const IMAGE_EXTS: [&str; 3] = ["jpg", "jpeg", "png"];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Size {
    Half,
    Full,
}

impl Size {
    fn name(self) -> &'static str {
        match self {
            Size::Half => "half",
            Size::Full => "full",
        }
    }

    fn disp_format(self) -> DispFormat {
        match self {
            Size::Half => DispFormat::KittiPng,
            Size::Full => DispFormat::Png16 { scale: 128.0 },
        }
    }

    /// `left-image-half-size`, `disparity-map-full-size`, …
    fn folder(self, kind: &str) -> String {
        format!("{kind}-{}-size", self.name())
    }
}

/// `<seq>_<timestamp>` → `<seq>`.
fn sequence(stem: &str) -> &str {
    stem.split('_').next().unwrap_or(stem)
}

/// The sequence's calibration file, searched in `dirs` (and their `{size}-image-calib/`).
fn calib_for(dirs: &[PathBuf], size: Size, seq: &str) -> CalibSource {
    let sub = format!("{}-image-calib", size.name());
    for d in dirs {
        // An unsized `SEQ.txt` is taken for half size only: full-size frames read with the
        // half-size focal would halve every depth.
        let unsized_ok = size == Size::Half;
        for dir in [Some(d.join(&sub)), unsized_ok.then(|| d.clone())]
            .into_iter()
            .flatten()
        {
            let p = dir.join(format!("{seq}.txt"));
            if p.is_file() {
                return CalibSource::KittiFile(p, KittiCameras::DrivingStereo);
            }
        }
    }
    CalibSource::Missing(format!(
        "no {sub}/{seq}.txt or {seq}.txt under calib_train/, calib_test/ or calib/"
    ))
}

/// Calibration folders: `root` itself (for its `*-image-calib/`), its `calib_*` and `calib`
/// folders, and the same beside its parent (for a weather folder given as the root).
fn calib_dirs(root: &Path, split: Option<&str>) -> Vec<PathBuf> {
    let mut bases = vec![root.to_path_buf()];
    if let Some(p) = root.parent() {
        bases.push(p.to_path_buf());
    }
    let mut out = Vec::new();
    for b in bases {
        // `half-image-calib/` as the calibration archives unpack, beside the data.
        out.push(b.clone());
        match split {
            Some(s) => out.push(b.join(format!("calib_{s}"))),
            None => {
                out.push(b.join("calib_train"));
                out.push(b.join("calib_test"));
            }
        }
        out.push(b.join("calib"));
    }
    out
}

/// Image files under `dir` and its sub-folders one level down (sequence folders), with the
/// path relative to `dir` minus the extension.
fn frames(dir: &Path) -> Vec<(PathBuf, PathBuf)> {
    let mut out = Vec::new();
    for e in list_dir(dir) {
        if e.is_dir() {
            for f in list_dir(&e) {
                if has_ext(&f, &IMAGE_EXTS) {
                    let rel = e
                        .file_name()
                        .map(PathBuf::from)
                        .unwrap_or_default()
                        .join(stem(&f));
                    out.push((f, rel));
                }
            }
        } else if has_ext(&e, &IMAGE_EXTS) {
            out.push((e.clone(), PathBuf::from(stem(&e))));
        }
    }
    out
}

/// Pairs every left frame under `folder("left-image")` with the right frame and disparity of
/// the same name under `folder("right-image")` and `folder("disparity-map")`.
fn pairs(
    group: &str,
    size: Size,
    folder: &dyn Fn(&str) -> PathBuf,
    calib: &[PathBuf],
) -> Result<Vec<Sample>> {
    let (left, right, disp) = (
        folder("left-image"),
        folder("right-image"),
        folder("disparity-map"),
    );
    let mut out = Vec::new();
    for (l, rel) in frames(&left) {
        // A frame whose right view is missing would vanish from every command without a
        // word (an incomplete download, a deleted file): it is an error naming both places.
        let Some(r) = with_any_ext(&right.join(&rel), &IMAGE_EXTS) else {
            return Err(IoError::Dataset {
                root: l.clone(),
                reason: format!(
                    "left frame without its right frame (looked for {}.{{{}}})",
                    right.join(&rel).display(),
                    IMAGE_EXTS.join(",")
                ),
            });
        };
        let st = stem(&l);
        let cal = calib_for(calib, size, sequence(&st));
        let mut s = Sample::new(format!("{group}/{}/{st}", size.name()), l, r, cal);
        s.disp_format = size.disp_format();
        s.disp_left = Some(disp.join(&rel).with_extension("png")).filter(|p| p.is_file());
        out.push(s);
    }
    Ok(out)
}

/// The train and test splits.
pub fn train_test(root: &Path) -> Result<Vec<Sample>> {
    let mut out = Vec::new();
    for split in ["train", "test"] {
        let dir = |kind: &str| root.join(format!("{split}-{kind}"));
        if !dir("left-image").is_dir() {
            continue;
        }
        let calib = calib_dirs(root, Some(split));
        let sized: Vec<Size> = [Size::Half, Size::Full]
            .into_iter()
            .filter(|s| dir("left-image").join(s.folder("left-image")).is_dir())
            .collect();
        if sized.is_empty() {
            // The half-size archives unpack straight into `{split}-left-image/<seq>/`.
            out.extend(pairs(split, Size::Half, &dir, &calib)?);
        }
        for size in sized {
            let sub = |kind: &str| dir(kind).join(size.folder(kind));
            out.extend(pairs(split, size, &sub, &calib)?);
        }
    }
    Ok(out)
}

/// The weather subsets: `root` holds `foggy/`, `rainy/`, … or is one of them.
pub fn weather(root: &Path) -> Result<Vec<Sample>> {
    let has_sizes = |d: &Path| {
        [Size::Half, Size::Full]
            .iter()
            .any(|s| d.join(s.folder("left-image")).is_dir())
    };
    let mut sets: Vec<(String, PathBuf)> = WEATHERS
        .iter()
        .map(|w| (w.to_string(), root.join(w)))
        .filter(|(_, d)| has_sizes(d))
        .collect();
    if sets.is_empty() && has_sizes(root) {
        let name = root
            .file_name()
            .map_or_else(|| "weather".into(), |n| n.to_string_lossy().into_owned());
        sets.push((name, root.to_path_buf()));
    }
    let calib = calib_dirs(root, None);
    let mut out = Vec::new();
    for (name, dir) in sets {
        for size in [Size::Half, Size::Full] {
            let sub = |kind: &str| dir.join(size.folder(kind));
            out.extend(pairs(&name, size, &sub, &calib)?);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sequences_are_the_stem_before_the_timestamp() {
        assert_eq!(
            sequence("2018-10-25-07-37-26_2018-10-25-07-40-08-139"),
            "2018-10-25-07-37-26"
        );
        assert_eq!(sequence("plain"), "plain");
    }
}
