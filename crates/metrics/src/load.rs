//! Matching predictions to ground truth: by sample id in a dataset layout, or file to file.
//! A missing or wrongly sized prediction is an error naming it (the KITTI devkit's behaviour),
//! unless missing ones are allowed.

use crate::error::{MetricsError, Result};
use crate::sample::EvalSample;
use std::path::{Path, PathBuf};
use stereo_io::{Calibration, DispFormat, DisparityMap, Sample, read_disparity};

/// Prediction file extensions [`find_prediction`] tries, in this order.
pub const PRED_EXTS: [&str; 5] = ["pfm", "png", "npy", "exr", "npz"];

/// Where [`find_prediction`] looks for sample `id`'s prediction, as an error message shows it:
/// `DIR/<id>.{pfm,png,…}`, and `DIR/<last id component>.{…}` when the id has folders.
pub fn prediction_pattern(dir: &Path, id: &str) -> String {
    let exts = PRED_EXTS.join(",");
    let last = id.rsplit('/').next().unwrap_or(id);
    let at = |stem: &str| format!("{}/{stem}.{{{exts}}}", dir.display());
    if last == id {
        at(id)
    } else {
        format!("{} or {}", at(id), at(last))
    }
}

/// The prediction of sample `id` in `dir`: `DIR/<id>.<ext>`, else `DIR/<last id component>.<ext>`
/// (KITTI submissions are flat `disp_0/000046_10.png`), for ext in pfm, png, npy, exr, npz.
/// Two candidates under the same stem (`000000.pfm` and `000000.npy`) are an error: picking one
/// silently could score a stale file.
pub fn find_prediction(dir: &Path, id: &str) -> Result<Option<PathBuf>> {
    let last = id.rsplit('/').next().unwrap_or(id);
    for stem in [id, last] {
        let found: Vec<PathBuf> = PRED_EXTS
            .iter()
            .map(|e| dir.join(format!("{stem}.{e}")))
            .filter(|p| p.is_file())
            .collect();
        match found.len() {
            0 => continue,
            1 => return Ok(found.into_iter().next()),
            _ => {
                return Err(MetricsError::AmbiguousPrediction {
                    id: id.to_string(),
                    paths: found
                        .iter()
                        .map(|p| p.display().to_string())
                        .collect::<Vec<_>>()
                        .join(", "),
                });
            }
        }
    }
    Ok(None)
}

/// A prediction file: disparity in any format, or metric depth in a PixelAccurateDepth `.npz`
/// (`arr_0`). Returns the map and whether it is depth.
pub fn read_prediction(path: &Path, format: Option<DispFormat>) -> Result<(DisparityMap, bool)> {
    if path.extension().is_some_and(|e| e == "npz") {
        let n = stereo_io::formats::npy::read_npz(path, "arr_0")?;
        return Ok((DisparityMap::from_vec(n.width, n.height, n.data), true));
    }
    Ok((read_disparity(path, format)?, false))
}

fn check_size(id: &str, path: &Path, pred: &DisparityMap, gt: &DisparityMap) -> Result<()> {
    if (pred.width, pred.height) != (gt.width, gt.height) {
        return Err(MetricsError::WrongSize {
            id: id.to_string(),
            path: path.to_path_buf(),
            pw: pred.width,
            ph: pred.height,
            gw: gt.width,
            gh: gt.height,
        });
    }
    Ok(())
}

/// Everything a dataset sample offers for scoring, with the prediction at `pred_path`.
pub fn from_dataset(
    s: &Sample,
    pred_path: &Path,
    pred_format: Option<DispFormat>,
    calib: Option<&Calibration>,
) -> Result<EvalSample> {
    let (gt, pred) = rayon::join(
        || s.read_disp_left(None),
        || read_prediction(pred_path, pred_format),
    );
    let gt = gt?.ok_or_else(|| MetricsError::Needs {
        id: s.id.clone(),
        protocol: "any".into(),
        what: "ground-truth disparity".into(),
    })?;
    let (pred, is_depth) = pred?;
    check_size(&s.id, pred_path, &pred, &gt)?;
    let mut e = EvalSample::new(s.id.clone(), pred, gt);
    e.pred_is_depth = is_depth;
    e.gt_noc = s.read_disp_left_noc(Some((e.width(), e.height())))?;
    if let Some((noc, all)) = s.read_masks_left()? {
        e.noc_mask = Some(noc);
        e.all_mask = Some(all);
    }
    e.foreground = s.read_foreground()?;
    e.calib = match calib {
        Some(c) => Some(c.clone()),
        None => s.calibration().ok(),
    };
    e.depth_gt = s.read_depth_gt()?.map(|(_, _, d)| d);
    Ok(e)
}

/// A GT file and a prediction file (formats from their extensions unless given).
pub fn from_files(
    id: &str,
    pred_path: &Path,
    gt_path: &Path,
    pred_format: Option<DispFormat>,
    gt_format: Option<DispFormat>,
    calib: Option<&Calibration>,
) -> Result<EvalSample> {
    let (gt, pred) = rayon::join(
        || read_disparity(gt_path, gt_format),
        || read_prediction(pred_path, pred_format),
    );
    let (gt, (pred, is_depth)) = (gt?, pred?);
    gt.ensure_any_valid(gt_path)?;
    check_size(id, pred_path, &pred, &gt)?;
    let mut e = EvalSample::new(id, pred, gt);
    e.pred_is_depth = is_depth;
    e.calib = calib.cloned();
    Ok(e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pattern_names_both_places_find_prediction_looks() {
        let dir = Path::new("preds");
        assert_eq!(
            prediction_pattern(dir, "000046_10"),
            "preds/000046_10.{pfm,png,npy,exr,npz}"
        );
        assert_eq!(
            prediction_pattern(dir, "TEST/A/0000/0006"),
            "preds/TEST/A/0000/0006.{pfm,png,npy,exr,npz} or preds/0006.{pfm,png,npy,exr,npz}"
        );
        // Both are where find_prediction finds a file.
        let tmp = tempfile::tempdir().unwrap();
        std::fs::write(tmp.path().join("0006.pfm"), b"").unwrap();
        assert_eq!(
            find_prediction(tmp.path(), "TEST/A/0000/0006").unwrap(),
            Some(tmp.path().join("0006.pfm"))
        );
    }
}
