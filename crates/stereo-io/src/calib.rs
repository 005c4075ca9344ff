//! Stereo calibration: focal length, baseline and disparity offset, from every file format the
//! supported datasets ship, and the published constants of those that ship none.
//!
//! Depth follows `Z = f · B / (d + doffs)`; `doffs` is non-zero only for Middlebury/ETH3D,
//! whose cameras have different principal points.

use crate::error::{IoError, Result};
use std::path::Path;

/// What the fog renderer and the depth metrics need to turn disparity into depth.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Calibration {
    /// Focal length in pixels.
    pub focal: f64,
    /// Baseline in metres (or the dataset's scene unit, see SceneFlow).
    pub baseline: f64,
    /// Disparity offset in pixels (Middlebury `doffs`, else 0).
    pub doffs: f64,
    /// Principal point x of the left camera, in pixels; NaN when unknown.
    pub cx: f64,
    /// Principal point y of the left camera, in pixels; NaN when unknown.
    pub cy: f64,
    /// Where the numbers came from (a file path or a named constant).
    pub source: String,
}

impl Calibration {
    /// A calibration with an unknown principal point (`cx`, `cy` NaN); units as the fields say.
    pub fn new(focal: f64, baseline: f64, doffs: f64, source: impl Into<String>) -> Self {
        Calibration {
            focal,
            baseline,
            doffs,
            cx: f64::NAN,
            cy: f64::NAN,
            source: source.into(),
        }
    }

    /// Depth of disparity `d`: `f·B / (d + doffs)`; non-positive denominators give +inf.
    pub fn depth(&self, d: f32) -> f32 {
        let den = f64::from(d) + self.doffs;
        if den > 0.0 {
            (self.focal * self.baseline / den) as f32
        } else {
            f32::INFINITY
        }
    }

    /// Disparity of depth `z`: `f·B / z − doffs`.
    pub fn disparity(&self, z: f32) -> f32 {
        (self.focal * self.baseline / f64::from(z) - self.doffs) as f32
    }

    /// Rejects zero, negative or non-finite focal length and baseline.
    pub fn validate(&self) -> Result<()> {
        let bad = |reason: String| IoError::Calibration {
            path: self.source.clone().into(),
            reason,
        };
        if !(self.focal.is_finite() && self.focal > 0.0) {
            return Err(bad(format!(
                "focal length must be positive, got {}",
                self.focal
            )));
        }
        if !(self.baseline.is_finite() && self.baseline > 0.0) {
            return Err(bad(format!(
                "baseline must be positive, got {}",
                self.baseline
            )));
        }
        if !self.doffs.is_finite() {
            return Err(bad(format!("doffs must be finite, got {}", self.doffs)));
        }
        Ok(())
    }
}

fn bad(path: &Path, reason: impl Into<String>) -> IoError {
    IoError::Calibration {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

fn read_text(path: &Path) -> Result<String> {
    crate::bounded::read_text_bounded(path, crate::bounded::CONFIG_CAP)
        .map_err(|e| IoError::open(path, e))
}

/// The 12 numbers of a KITTI projection-matrix line `KEY: p00 … p23`.
fn kitti_matrix(path: &Path, text: &str, key: &str) -> Result<Option<[f64; 12]>> {
    for line in text.lines() {
        let Some((k, rest)) = line.split_once(':') else {
            continue;
        };
        if k.trim() != key {
            continue;
        }
        let vals: Vec<f64> = rest
            .split_whitespace()
            .map(str::parse::<f64>)
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| bad(path, format!("{key} has a non-numeric entry")))?;
        if vals.len() != 12 {
            return Err(bad(
                path,
                format!("{key} has {} numbers, expected 12", vals.len()),
            ));
        }
        let mut m = [0.0; 12];
        m.copy_from_slice(&vals);
        return Ok(Some(m));
    }
    Ok(None)
}

/// Which rectified camera pair of a KITTI calibration the images come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KittiCameras {
    /// Grey cameras 0/1 (`image_0/1` in KITTI 2012).
    Gray,
    /// Colour cameras 2/3 (`colored_0/1` in 2012, `image_2/3` in 2015).
    Color,
    /// DrivingStereo's cameras 101/103 (`P_rect_101`, `P_rect_103`, `T_103`). The baseline is
    /// `|T_103[0]|` (metres): the half-size files' `P_rect_103[0,3]` is −2·f·B (the
    /// full-resolution focal kept), so KITTI's formula would double it.
    DrivingStereo,
}

/// Parses a KITTI 2012 `calib/*.txt` (`P0:`…`P3:`) or a KITTI 2015 `calib_cam_to_cam/*.txt`
/// (`P_rect_00:`…`P_rect_03:`). `f = P_l[0,0]`, `B = (P_l[0,3] − P_r[0,3]) / f`.
pub fn read_kitti(path: &Path, cams: KittiCameras) -> Result<Calibration> {
    let text = read_text(path)?;
    let (l, r) = match cams {
        KittiCameras::Gray => (["P0", "P_rect_00"], ["P1", "P_rect_01"]),
        KittiCameras::Color => (["P2", "P_rect_02"], ["P3", "P_rect_03"]),
        KittiCameras::DrivingStereo => (["P_rect_101", "P_rect_101"], ["P_rect_103", "P_rect_103"]),
    };
    let find = |keys: [&str; 2]| -> Result<Option<[f64; 12]>> {
        for k in keys {
            if let Some(m) = kitti_matrix(path, &text, k)? {
                return Ok(Some(m));
            }
        }
        Ok(None)
    };
    let pl = find(l)?.ok_or_else(|| bad(path, format!("no {} or {} line", l[0], l[1])))?;
    let pr = find(r)?.ok_or_else(|| bad(path, format!("no {} or {} line", r[0], r[1])))?;
    let focal = pl[0];
    let baseline = match cams {
        KittiCameras::DrivingStereo => driving_stereo_baseline(path, &text)?,
        _ => (pl[3] - pr[3]) / focal,
    };
    let c = Calibration {
        focal,
        baseline,
        doffs: 0.0,
        cx: pl[2],
        cy: pl[6],
        source: path.display().to_string(),
    };
    c.validate()?;
    Ok(c)
}

/// `|T_103[0]|`, the translation of camera 103 from 101 in metres.
fn driving_stereo_baseline(path: &Path, text: &str) -> Result<f64> {
    let line = text
        .lines()
        .find_map(|l| l.trim().strip_prefix("T_103:"))
        .ok_or_else(|| bad(path, "no T_103 line (the DrivingStereo baseline)"))?;
    let x: f64 = line
        .split_whitespace()
        .next()
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| bad(path, format!("T_103: {line:?} is not three numbers")))?;
    Ok(x.abs())
}

/// Extra fields of a Middlebury / ETH3D `calib.txt`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MiddleburyCalib {
    /// Focal length, baseline (converted to metres) and `doffs`; always set by
    /// [`read_middlebury`].
    pub calib: Option<Calibration>,
    /// Image width in pixels, if the file gives one.
    pub width: Option<usize>,
    /// Image height in pixels, if the file gives one.
    pub height: Option<usize>,
    /// Dataset's bound on the number of disparity levels (pixels), if given.
    pub ndisp: Option<usize>,
    /// Dataset's lower bound on the scene's disparities (pixels, for visualisation), if given.
    pub vmin: Option<f64>,
    /// Dataset's upper bound on the scene's disparities (pixels, for visualisation), if given.
    pub vmax: Option<f64>,
}

fn parse_cam(path: &Path, key: &str, v: &str) -> Result<[f64; 9]> {
    let nums: Vec<f64> = v
        .trim()
        .trim_start_matches('[')
        .trim_end_matches(']')
        .split([' ', ';', ','])
        .filter(|t| !t.is_empty())
        .map(str::parse::<f64>)
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| bad(path, format!("{key} has a non-numeric entry")))?;
    if nums.len() != 9 {
        return Err(bad(
            path,
            format!("{key} has {} numbers, expected 9", nums.len()),
        ));
    }
    let mut m = [0.0; 9];
    m.copy_from_slice(&nums);
    Ok(m)
}

/// Parses Middlebury 2014 / ETH3D `calib.txt` (`cam0=[f 0 cx; 0 f cy; 0 0 1]`, `doffs`,
/// `baseline` in millimetres, `width`, `height`, `ndisp`, `vmin`, `vmax`).
/// The baseline is converted to metres. A missing `doffs` is `cam1.cx − cam0.cx`.
pub fn read_middlebury(path: &Path) -> Result<MiddleburyCalib> {
    let text = read_text(path)?;
    let mut cam0 = None;
    let mut cam1 = None;
    let mut doffs = None;
    let mut baseline = None;
    let mut out = MiddleburyCalib::default();
    for line in text.lines() {
        let Some((k, v)) = line.split_once('=') else {
            continue;
        };
        let k = k.trim();
        let num = |v: &str| -> Result<f64> {
            v.trim()
                .parse::<f64>()
                .map_err(|_| bad(path, format!("{k}={} is not a number", v.trim())))
        };
        match k {
            "cam0" => cam0 = Some(parse_cam(path, k, v)?),
            "cam1" => cam1 = Some(parse_cam(path, k, v)?),
            "doffs" => doffs = Some(num(v)?),
            "baseline" => baseline = Some(num(v)?),
            "width" => out.width = Some(num(v)? as usize),
            "height" => out.height = Some(num(v)? as usize),
            "ndisp" => out.ndisp = Some(num(v)? as usize),
            "vmin" => out.vmin = Some(num(v)?),
            "vmax" => out.vmax = Some(num(v)?),
            _ => {}
        }
    }
    let cam0 = cam0.ok_or_else(|| bad(path, "no cam0= line"))?;
    let baseline = baseline.ok_or_else(|| bad(path, "no baseline= line"))?;
    let doffs = match (doffs, cam1) {
        (Some(d), _) => d,
        (None, Some(c1)) => c1[2] - cam0[2],
        (None, None) => 0.0,
    };
    let c = Calibration {
        focal: cam0[0],
        baseline: baseline / 1000.0,
        doffs,
        cx: cam0[2],
        cy: cam0[5],
        source: path.display().to_string(),
    };
    c.validate()?;
    out.calib = Some(c);
    Ok(out)
}

/// Writes a Middlebury-style `calib.txt` (used for FlyingShapes), baseline given in metres.
pub fn middlebury_text(c: &Calibration, width: usize, height: usize, ndisp: usize) -> String {
    let f = c.focal;
    format!(
        "cam0=[{f} 0 {cx}; 0 {f} {cy}; 0 0 1]\ncam1=[{f} 0 {cx1}; 0 {f} {cy}; 0 0 1]\ndoffs={d}\nbaseline={b}\nwidth={width}\nheight={height}\nndisp={ndisp}\n",
        cx = c.cx,
        cy = c.cy,
        cx1 = c.cx + c.doffs,
        d = c.doffs,
        b = c.baseline * 1000.0,
    )
}

/// SceneFlow's baseline convention: the dataset's own unit, or the CFDNet author's 0.1
/// (Magicboomliu/DSSMD fog lists use `f = 1050, b = 0.1`, so `Z = 105 / d`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum SceneFlowBaseline {
    /// 1.0 Blender unit: `Z = f / d`.
    Dataset,
    /// 0.1, the first author's fog lists.
    Dssmd,
}

impl SceneFlowBaseline {
    pub(crate) fn value(self) -> f64 {
        match self {
            SceneFlowBaseline::Dataset => 1.0,
            SceneFlowBaseline::Dssmd => 0.1,
        }
    }
}

/// SceneFlow's virtual cameras: 35 mm lens (f = 1050 px) except Driving's `15mm_focallength`
/// (f = 450 px); principal point (479.5, 269.5) at 960×540.
pub fn sceneflow(focal_15mm: bool, baseline: SceneFlowBaseline) -> Calibration {
    let focal = if focal_15mm { 450.0 } else { 1050.0 };
    Calibration {
        focal,
        baseline: baseline.value(),
        doffs: 0.0,
        cx: 479.5,
        cy: 269.5,
        source: format!(
            "SceneFlow constants (f={focal}, baseline={} {:?})",
            baseline.value(),
            baseline
        ),
    }
}

/// PixelAccurateDepth's rectified RGB stereo camera (gruberto/PixelAccurateDepthBenchmark,
/// `Evaluator.bfl_rgb` and `calib_cam_stereo_left.json`) at 1920×1024.
pub fn pixel_accurate_depth() -> Calibration {
    Calibration {
        focal: 2355.722801,
        baseline: 0.202993,
        doffs: 0.0,
        cx: 988.138054,
        cy: 508.051838,
        source: "PixelAccurateDepth constants (f=2355.722801, B=0.202993 m)".into(),
    }
}

/// Middlebury 2005/2006: f = 3740 px and B = 160 mm at full size, scaled with the image;
/// `doffs` comes from the scene's `dmin.txt` (scaled likewise), else 0.
pub fn middlebury2006(scale_down: f64, dmin: Option<f64>) -> Calibration {
    Calibration {
        focal: 3740.0 / scale_down,
        baseline: 0.160,
        doffs: dmin.unwrap_or(0.0),
        cx: f64::NAN,
        cy: f64::NAN,
        source: format!("Middlebury 2006 constants (f=3740/{scale_down}, B=0.160 m)"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn depth_uses_doffs_and_rejects_nonpositive() {
        let c = Calibration::new(1000.0, 0.2, 30.0, "t");
        assert_eq!(c.depth(70.0), 2.0);
        assert_eq!(c.depth(-30.0), f32::INFINITY);
        assert!((c.disparity(2.0) - 70.0).abs() < 1e-5);
        assert!(Calibration::new(0.0, 0.2, 0.0, "zero").validate().is_err());
        assert!(Calibration::new(10.0, -1.0, 0.0, "neg").validate().is_err());
    }

    #[test]
    fn kitti_2015_style_matrices() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("c.txt");
        std::fs::write(
            &p,
            "P_rect_02: 7.215377e+02 0.000000e+00 6.095593e+02 4.485728e+01 0 7.215377e+02 1.728540e+02 0 0 0 1 0\n\
             P_rect_03: 7.215377e+02 0.000000e+00 6.095593e+02 -3.395242e+02 0 7.215377e+02 1.728540e+02 0 0 0 1 0\n",
        )
        .unwrap();
        let c = read_kitti(&p, KittiCameras::Color).unwrap();
        assert!((c.baseline - (44.85728 + 339.5242) / 721.5377).abs() < 1e-9);
        assert!(
            read_kitti(&p, KittiCameras::Gray)
                .unwrap_err()
                .to_string()
                .contains("no P0")
        );
    }

    #[test]
    fn driving_stereo_baseline_comes_from_t_103() {
        // The half-size calibration of the foggy sequence 2018-10-25-07-37-26 (DrivingStereo):
        // P_rect_103[0,3] = -1091.469 would give 1.09 m; T_103 says 0.545 m.
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("2018-10-25-07-37-26.txt");
        std::fs::write(
            &p,
            "T_103: -5.449150e-01 -1.550000e-04 -2.260000e-03\n\
             P_rect_101: 1.001496e+3 0.000000e+0 4.526664e+2 0.000000e+0 0.000000e+0 1.001496e+3 1.942570e+2 0.000000e+0 0.000000e+0 0.000000e+0 1.000000e+0 0.000000e+0\n\
             P_rect_103: 1.001496e+3 0.000000e+0 4.526664e+2 -1.091469e+3 0.000000e+0 1.001496e+3 1.942570e+2 0.000000e+0 0.000000e+0 0.000000e+0 1.000000e+0 0.000000e+0\n",
        )
        .unwrap();
        let c = read_kitti(&p, KittiCameras::DrivingStereo).unwrap();
        assert_eq!(
            (c.focal, c.baseline, c.cx, c.cy),
            (1001.496, 0.544915, 452.6664, 194.257)
        );
        // f·B = 545.7 px·m: 1 px of disparity at 545.7 m.
        assert!((c.focal * c.baseline - 545.73).abs() < 0.01);
        std::fs::write(
            &p,
            "P_rect_101: 1 0 0 0 0 1 0 0 0 0 1 0\nP_rect_103: 1 0 0 0 0 1 0 0 0 0 1 0\n",
        )
        .unwrap();
        let e = read_kitti(&p, KittiCameras::DrivingStereo)
            .unwrap_err()
            .to_string();
        assert!(e.contains("T_103") && e.contains("2018-10-25"), "{e}");
    }

    #[test]
    fn middlebury_text_round_trips() {
        let mut c = Calibration::new(500.0, 0.1, 0.0, "x");
        c.cx = 100.0;
        c.cy = 50.0;
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("calib.txt");
        std::fs::write(&p, middlebury_text(&c, 200, 100, 64)).unwrap();
        let m = read_middlebury(&p).unwrap();
        let back = m.calib.unwrap();
        assert_eq!(
            (back.focal, back.doffs, back.cx, back.cy),
            (500.0, 0.0, 100.0, 50.0)
        );
        assert!((back.baseline - 0.1).abs() < 1e-12);
        assert_eq!(
            (m.width, m.height, m.ndisp),
            (Some(200), Some(100), Some(64))
        );
    }
}
