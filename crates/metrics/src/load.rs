//! Matching predictions to ground truth: by sample id in a dataset layout, or file to file.
//! A missing or wrongly sized prediction is an error naming it (the KITTI devkit's behaviour),
//! unless missing ones are allowed. [`GroundTruth`] finds the samples of an evaluation (a
//! dataset's, one GT file, or a folder of GT files named by sample id) and loads each with its
//! prediction, for [`crate::evaluate`].

use crate::error::{MetricsError, Result};
use crate::sample::EvalSample;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use stereo_io::{Calibration, Dataset, DispFormat, DisparityMap, Sample, read_disparity};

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

/// How every sample of an evaluation is loaded.
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// Prediction format when the extension is not enough.
    pub pred_format: Option<DispFormat>,
    /// GT format when the extension is not enough (GT files only; a dataset knows its own).
    pub gt_format: Option<DispFormat>,
    /// Calibration for depth metrics, instead of the dataset's.
    pub calib: Option<Calibration>,
    /// Skip samples without a prediction instead of failing.
    pub allow_missing: bool,
}

/// Where the ground truth of an evaluation is.
enum Source<'a> {
    /// A dataset's samples by id.
    Dataset(HashMap<&'a str, &'a Sample>),
    /// One GT file, scored against one prediction file.
    File(&'a Path),
    /// A folder of GT files, by sample id (their path under the folder, without extension).
    Folder(HashMap<String, PathBuf>),
}

/// The samples of an evaluation: their ids, in order, and how each is loaded with its
/// prediction.
pub struct GroundTruth<'a> {
    ids: Vec<String>,
    source: Source<'a>,
}

impl<'a> GroundTruth<'a> {
    /// The samples of a dataset (predictions are looked up by sample id in a folder).
    pub fn dataset(ds: &'a Dataset) -> Self {
        GroundTruth {
            ids: ds.samples.iter().map(|s| s.id.clone()).collect(),
            source: Source::Dataset(ds.samples.iter().map(|s| (s.id.as_str(), s)).collect()),
        }
    }

    /// A GT file (one sample, named by its stem, scored against a prediction file), or a folder
    /// of GT files in any prediction format, found recursively, each sample named by its path
    /// under `gt` without extension (predictions are looked up by that id). A folder without
    /// any is an error.
    pub fn path(gt: &'a Path) -> Result<Self> {
        if gt.is_file() {
            let id = gt
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            return Ok(GroundTruth {
                ids: vec![id],
                source: Source::File(gt),
            });
        }
        let mut files = Vec::new();
        files_in(gt, &mut files);
        if files.is_empty() {
            return Err(MetricsError::NoGroundTruth(gt.to_path_buf()));
        }
        let ids: Vec<String> = files.iter().map(|p| stem_id(gt, p)).collect();
        let map = ids.iter().cloned().zip(files).collect();
        Ok(GroundTruth {
            ids,
            source: Source::Folder(map),
        })
    }

    /// Whether this is one GT file (its prediction is then a file too).
    pub fn is_file(&self) -> bool {
        matches!(self.source, Source::File(_))
    }

    /// The sample ids, in order.
    pub fn ids(&self) -> &[String] {
        &self.ids
    }

    /// Sample `id` with its prediction from `pred` (a file for a GT file, else a folder where
    /// [`find_prediction`] looks): `Ok(None)` when it has none and missing ones are allowed.
    pub fn load(&self, pred: &Path, id: &str, o: &LoadOptions) -> Result<Option<EvalSample>> {
        let (pf, gf, calib) = (o.pred_format, o.gt_format, o.calib.as_ref());
        if let Source::File(gt) = &self.source {
            return from_files(id, pred, gt, pf, gf, calib).map(Some);
        }
        let Some(p) = find_prediction(pred, id)? else {
            if o.allow_missing {
                return Ok(None);
            }
            return Err(MetricsError::MissingPrediction {
                id: id.to_string(),
                looked: prediction_pattern(pred, id),
            });
        };
        match &self.source {
            Source::Dataset(by_id) => from_dataset(by_id[id], &p, pf, calib).map(Some),
            Source::Folder(map) => from_files(id, &p, &map[id], pf, gf, calib).map(Some),
            Source::File(_) => unreachable!("handled above"),
        }
    }
}

/// The id of GT file `p` under `root`: its relative path without extension, `/`-separated.
fn stem_id(root: &Path, p: &Path) -> String {
    let rel = p.strip_prefix(root).unwrap_or(p).with_extension("");
    rel.components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join("/")
}

/// The files under `dir` (recursively, sorted per folder) with a prediction extension.
fn files_in(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|rd| rd.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            files_in(&p, out);
        } else if p
            .extension()
            .is_some_and(|e| PRED_EXTS.contains(&e.to_string_lossy().as_ref()))
        {
            out.push(p);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_folder_of_ground_truth_is_its_files_by_relative_path() {
        let tmp = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(tmp.path().join("a")).unwrap();
        for f in ["a/2.pfm", "1.png", "notes.txt"] {
            std::fs::write(tmp.path().join(f), b"").unwrap();
        }
        let gt = GroundTruth::path(tmp.path()).unwrap();
        assert_eq!(gt.ids(), ["1", "a/2"]);
        assert!(!gt.is_file());
        let e = gt
            .load(tmp.path(), "a/2", &LoadOptions::default())
            .err()
            .unwrap();
        assert!(e.to_string().contains("a/2"), "{e}");
        let empty = tempfile::tempdir().unwrap();
        let e = GroundTruth::path(empty.path()).err().unwrap().to_string();
        assert!(e.contains("no ground-truth files (pfm, png"), "{e}");
        let file = tmp.path().join("1.png");
        let one = GroundTruth::path(&file).unwrap();
        assert!(one.is_file());
        assert_eq!(one.ids(), ["1"]);
    }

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
