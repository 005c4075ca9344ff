//! Middlebury 2014 (MiddEval3 and full scenes), Middlebury 2006 and ETH3D two-view: folders
//! holding one scene each, with a Middlebury-style `calib.txt` (2014, ETH3D).

use super::{CalibSource, MaskKind, Sample, list_dir};
use crate::calib;
use crate::disparity::DispFormat;
use crate::error::Result;
use std::path::{Path, PathBuf};

/// Folders at most `depth` levels below `dir` (including `dir`) that contain all of `files`.
fn scene_dirs(dir: &Path, files: &[&str], depth: usize, out: &mut Vec<PathBuf>) {
    if files.iter().all(|f| dir.join(f).is_file()) {
        out.push(dir.to_path_buf());
        return;
    }
    if depth == 0 {
        return;
    }
    for d in list_dir(dir) {
        if d.is_dir() {
            scene_dirs(&d, files, depth - 1, out);
        }
    }
}

/// The scene folder's path below `root` as an id (`trainingQ/Motorcycle`); the folder name
/// itself when `root` is the scene.
fn scene_id(root: &Path, dir: &Path) -> String {
    let rel = dir.strip_prefix(root).unwrap_or(dir);
    if rel.as_os_str().is_empty() {
        return dir
            .file_name()
            .map_or_else(|| "scene".into(), |n| n.to_string_lossy().into_owned());
    }
    rel.components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join("/")
}

fn existing(p: PathBuf) -> Option<PathBuf> {
    p.is_file().then_some(p)
}

fn is_eth3d(root: &Path, dir: &Path) -> bool {
    root.components()
        .chain(dir.components())
        .any(|c| c.as_os_str().to_string_lossy().starts_with("two_view"))
}

/// Middlebury 2014: `im0.png`, `im1.png`, `calib.txt`, GT `disp0GT.pfm` (MiddEval3) or
/// `disp0.pfm` (full scenes), masks `mask0nocc.png`.
pub fn middlebury2014(root: &Path) -> Result<Vec<Sample>> {
    let mut dirs = Vec::new();
    scene_dirs(root, &["im0.png", "im1.png", "calib.txt"], 3, &mut dirs);
    Ok(dirs
        .into_iter()
        .filter(|d| !is_eth3d(root, d))
        .map(|d| {
            let mut s = Sample::new(
                scene_id(root, &d),
                d.join("im0.png"),
                d.join("im1.png"),
                CalibSource::MiddleburyFile(d.join("calib.txt")),
            );
            s.disp_format = DispFormat::Pfm;
            s.disp_left = existing(d.join("disp0GT.pfm")).or_else(|| existing(d.join("disp0.pfm")));
            s.disp_right =
                existing(d.join("disp1GT.pfm")).or_else(|| existing(d.join("disp1.pfm")));
            s.mask_left = existing(d.join("mask0nocc.png")).map(|p| (p, MaskKind::MiddleburyNocc));
            s.mask_right = existing(d.join("mask1nocc.png")).map(|p| (p, MaskKind::MiddleburyNocc));
            s
        })
        .collect())
}

/// ETH3D two-view: scenes under `two_view_training/`, GT in the scene folder or in the
/// sibling tree `two_view_training_gt/<scene>/disp0GT.pfm` + `mask0nocc.png`.
pub fn eth3d(root: &Path) -> Result<Vec<Sample>> {
    let mut dirs = Vec::new();
    scene_dirs(root, &["im0.png", "im1.png", "calib.txt"], 2, &mut dirs);
    Ok(dirs
        .into_iter()
        .filter(|d| is_eth3d(root, d))
        .map(|d| {
            let name = d
                .file_name()
                .map(std::ffi::OsStr::to_os_string)
                .unwrap_or_default();
            let gt_dir = d
                .parent()
                .and_then(|p| {
                    let pname = p.file_name()?.to_string_lossy().into_owned();
                    Some(p.with_file_name(format!("{pname}_gt")).join(&name))
                })
                .filter(|g| g.is_dir())
                .unwrap_or_else(|| d.clone());
            let mut s = Sample::new(
                scene_id(root, &d),
                d.join("im0.png"),
                d.join("im1.png"),
                CalibSource::MiddleburyFile(d.join("calib.txt")),
            );
            s.disp_format = DispFormat::Pfm;
            s.disp_left = existing(gt_dir.join("disp0GT.pfm"));
            s.mask_left =
                existing(gt_dir.join("mask0nocc.png")).map(|p| (p, MaskKind::MiddleburyNocc));
            s
        })
        .collect())
}

/// Middlebury 2006: `view1.png` (left), `view5.png` (right), `disp1.png`/`disp5.png` as 8-bit
/// PNG scaled by the resolution factor. The factor (1 full, 2 half, 3 third size) is read off
/// the image width (full-size scenes are 1240–1396 px wide), and the focal length scaled with it.
pub fn middlebury2006(root: &Path) -> Result<Vec<Sample>> {
    let mut dirs = Vec::new();
    scene_dirs(root, &["view1.png", "view5.png"], 3, &mut dirs);
    let mut out = Vec::new();
    for d in dirs {
        let left = d.join("view1.png");
        let Ok((w, _)) = image::image_dimensions(&left) else {
            continue;
        };
        let factor = if w > 1000 {
            1.0
        } else if w > 550 {
            2.0
        } else {
            3.0
        };
        let dmin = std::fs::read_to_string(d.join("dmin.txt"))
            .ok()
            .and_then(|t| t.trim().parse::<f64>().ok())
            .map(|v| v / factor);
        let mut s = Sample::new(
            scene_id(root, &d),
            left,
            d.join("view5.png"),
            CalibSource::Known(calib::middlebury2006(factor, dmin)),
        );
        // Stored values are the full-size disparity: `v = d · factor` at each resolution.
        s.disp_format = DispFormat::Middlebury2006 {
            scale: factor as f32,
        };
        s.disp_left = existing(d.join("disp1.png"));
        s.disp_right = existing(d.join("disp5.png"));
        out.push(s);
    }
    Ok(out)
}
