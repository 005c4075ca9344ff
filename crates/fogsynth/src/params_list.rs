//! The first author's per-image fog lists (Magicboomliu/DSSMD `filenames/`), read as they are,
//! so `synth --params-list FILE` reproduces that protocol image by image.
//!
//! SceneFlow lines: `left right left_disp right_disp f b β A`; KITTI lines:
//! `left right gt left_pseudo right_pseudo b f β A`. The last four numbers are read; of the
//! first two the larger is f and the smaller b (f ≥ 450 px, b ≤ 1 in both datasets).

use crate::error::{FogError, Result};
use std::path::Path;
use stereo_io::layout::split::trailing_match;

/// One line of a list: the left image path as listed, and its fog and calibration.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ListEntry {
    pub left: String,
    pub focal: f64,
    pub baseline: f64,
    pub beta: f64,
    pub airlight: f32,
}

/// The entries of a `synth --params-list` file, in file order.
pub struct ParamsList {
    pub(crate) entries: Vec<ListEntry>,
}

impl ParamsList {
    /// Reads a list; blank and `#` lines are skipped, and an empty list is an error.
    pub fn read(path: &Path) -> Result<Self> {
        let text = stereo_io::bounded::read_text_bounded(path, stereo_io::bounded::CONFIG_CAP)
            .map_err(|e| {
                FogError::InvalidParameter(format!(
                    "{}: cannot read the parameter list: {e}",
                    path.display()
                ))
            })?;
        let mut entries = Vec::new();
        for (n, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let toks: Vec<&str> = line.split_whitespace().collect();
            let bad = |why: &str| {
                FogError::InvalidParameter(format!("{}:{}: {why}", path.display(), n + 1))
            };
            if toks.len() < 5 {
                return Err(bad(
                    "expected a left path and four numbers (f b β A or b f β A)",
                ));
            }
            let nums: Vec<f64> = toks[toks.len() - 4..]
                .iter()
                .map(|t| t.parse::<f64>())
                .collect::<std::result::Result<_, _>>()
                .map_err(|_| bad("the last four fields must be numbers"))?;
            let (focal, baseline) = if nums[0] >= nums[1] {
                (nums[0], nums[1])
            } else {
                (nums[1], nums[0])
            };
            entries.push(ListEntry {
                left: toks[0].to_string(),
                focal,
                baseline,
                beta: nums[2],
                airlight: nums[3] as f32,
            });
        }
        if entries.is_empty() {
            return Err(FogError::InvalidParameter(format!(
                "{}: the parameter list is empty",
                path.display()
            )));
        }
        Ok(ParamsList { entries })
    }

    /// The entry whose left path matches `left` on the most trailing components (at least three,
    /// or all of a shorter listed path).
    pub(crate) fn lookup(&self, left: &Path) -> Option<&ListEntry> {
        self.entries
            .iter()
            .map(|e| (trailing_match(&e.left, left), e))
            .filter(|(m, e)| *m >= e.left.split('/').filter(|c| !c.is_empty()).count().min(3))
            .max_by_key(|(m, _)| *m)
            .map(|(_, e)| e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_both_list_formats() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("l.txt");
        std::fs::write(
            &p,
            "frames_cleanpass/flythings3d/TEST/A/0000/left/0006.png r l r 1050 0.1 0.07 0.9\n\
             training/image_2/000046_10.png training/image_3/000046_10.png g l r 0.54 721.277 0.038 0.87\n",
        )
        .unwrap();
        let l = ParamsList::read(&p).unwrap();
        assert_eq!(
            (l.entries[0].focal, l.entries[0].baseline, l.entries[0].beta),
            (1050.0, 0.1, 0.07)
        );
        assert_eq!((l.entries[1].focal, l.entries[1].baseline), (721.277, 0.54));
        let e = l
            .lookup(Path::new("/x/kitti/training/image_2/000046_10.png"))
            .unwrap();
        assert_eq!(e.airlight, 0.87);
        assert!(
            l.lookup(Path::new("/x/training/image_2/000047_10.png"))
                .is_none()
        );
        std::fs::write(&p, "a b 1 2\n").unwrap();
        assert!(ParamsList::read(&p).is_err());
    }
}
