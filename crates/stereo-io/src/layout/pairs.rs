//! A plain folder of stereo pairs, as a user's own rig or footage gives them:
//! `ROOT/left/NAME.{png,jpg,jpeg,webp}` and `ROOT/right/NAME.*` of the same name. No ground
//! truth and no calibration: it serves the commands that need neither (`predict`, `adapt`,
//! `synth` with a fixed focal length and baseline).

use super::{CalibSource, Sample, has_ext, list_dir, stem, with_any_ext};
use crate::error::{IoError, Result};
use std::path::Path;

const IMAGE_EXTS: [&str; 4] = ["png", "jpg", "jpeg", "webp"];

/// Every left image under `root/left` with its right image of the same name; a left image
/// without one is an error naming both places.
pub(crate) fn samples(root: &Path) -> Result<Vec<Sample>> {
    let (left, right) = (root.join("left"), root.join("right"));
    if !left.is_dir() || !right.is_dir() {
        return Ok(Vec::new());
    }
    let mut out = Vec::new();
    for l in list_dir(&left) {
        if !l.is_file() || !has_ext(&l, &IMAGE_EXTS) {
            continue;
        }
        let id = stem(&l);
        let Some(r) = with_any_ext(&right.join(&id), &IMAGE_EXTS) else {
            return Err(IoError::Dataset {
                root: l.clone(),
                reason: format!(
                    "left image without its right image (looked for {}.{{{}}})",
                    right.join(&id).display(),
                    IMAGE_EXTS.join(",")
                ),
            });
        };
        out.push(Sample::new(
            id,
            l,
            r,
            CalibSource::Missing("a plain folder of pairs has no calibration".into()),
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairs_by_name_and_a_missing_right_view_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let (l, r) = (dir.path().join("left"), dir.path().join("right"));
        std::fs::create_dir_all(&l).unwrap();
        std::fs::create_dir_all(&r).unwrap();
        for n in ["b.png", "a.jpg", "notes.txt"] {
            std::fs::write(l.join(n), b"x").unwrap();
        }
        std::fs::write(r.join("a.png"), b"x").unwrap();
        std::fs::write(r.join("b.png"), b"x").unwrap();
        let s = samples(dir.path()).unwrap();
        let ids: Vec<&str> = s.iter().map(|s| s.id.as_str()).collect();
        assert_eq!(ids, ["a", "b"]);
        assert_eq!(s[0].right, r.join("a.png"));
        assert!(s.iter().all(|s| s.disp_left.is_none()));
        std::fs::write(l.join("c.png"), b"x").unwrap();
        let e = samples(dir.path()).unwrap_err().to_string();
        assert!(
            e.contains("c.png") && e.contains("without its right image"),
            "{e}"
        );
        // Without both folders it is not this layout.
        let empty = tempfile::tempdir().unwrap();
        assert!(samples(empty.path()).unwrap().is_empty());
    }
}
