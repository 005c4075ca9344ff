//! Dataset layouts: finding every stereo sample under a root folder, with its ground truth,
//! masks and calibration, for each dataset fogbench supports.
//!
//! A layout is named (`--layout kitti2015`) or detected: each layout's detector looks for the
//! folder names its dataset ships and the first that finds samples wins.

pub mod drivingstereo;
mod kitti;
mod middlebury;
mod pairs;
pub mod pixelaccurate;
pub use sceneflow::FLYINGSHAPES_MARKER;
mod sceneflow;
pub mod split;

use crate::calib::{self, Calibration, KittiCameras};
use crate::disparity::{DispFormat, DisparityMap, read_disparity};
use crate::error::{IoError, Result};
use crate::image::{Image, read_gray8, read_image};
use std::path::{Path, PathBuf};

/// The dataset layouts fogbench can enumerate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LayoutKind {
    /// Official SceneFlow trees: `frames_{clean,final}pass/…/left/*.png` + `disparity/…/*.pfm`.
    SceneFlow,
    /// Flattened SceneFlow: `RGB_cleanpass/{left,right}/ID.png`, `disparity/{left,right}/ID.pfm`,
    /// `occlusion/{left,right}/ID.png` (the shared sample and several public repos).
    SceneFlowFlat,
    /// KITTI 2012: `[training/]colored_0/1` (else `image_0/1`) `*_10.png` + `disp_occ`,
    /// `disp_noc`, `calib/`.
    Kitti2012,
    /// KITTI 2015: `[training/]image_2/3/*_10.png` + `disp_occ_0`, `disp_noc_0`, `obj_map`,
    /// `calib_cam_to_cam/`.
    Kitti2015,
    /// MiddEval3 (`trainingQ/Scene/im0.png`, `disp0GT.pfm`) and full 2014 scenes (`disp0.pfm`).
    Middlebury2014,
    /// `Scene/view1.png`, `view5.png`, `disp1.png`, `disp5.png` (8-bit, scaled).
    Middlebury2006,
    /// ETH3D two-view: `two_view_training/scene/im0.png` (+ `two_view_training_gt`).
    Eth3d,
    /// `rgb_left_8bit/{scene}_{day|night}_{weather}_{i}.png` + `intermetric_rgb_left/sceneN.npz`.
    PixelAccurate,
    /// fogbench's generated scenes: the flat SceneFlow layout plus `calib.txt`.
    FlyingShapes,
    /// DrivingStereo train/test: `{train,test}-left-image/[left-image-{half,full}-size/]<seq>/…`.
    DrivingStereo,
    /// DrivingStereo's weather sets: `{foggy,rainy,sunny,cloudy}/left-image-{half,full}-size/…`.
    DrivingStereoWeather,
    /// A plain folder of pairs: `left/NAME.png` and `right/NAME.png`, no ground truth.
    Pairs,
}

impl LayoutKind {
    /// Every layout, in detection order: the first whose detector finds samples wins.
    pub(crate) const ALL: [LayoutKind; 12] = [
        LayoutKind::FlyingShapes,
        LayoutKind::SceneFlowFlat,
        LayoutKind::SceneFlow,
        LayoutKind::Kitti2015,
        LayoutKind::Kitti2012,
        LayoutKind::PixelAccurate,
        LayoutKind::DrivingStereo,
        LayoutKind::DrivingStereoWeather,
        LayoutKind::Eth3d,
        LayoutKind::Middlebury2014,
        LayoutKind::Middlebury2006,
        LayoutKind::Pairs,
    ];

    /// The kebab-case name `--layout` takes and `datasets/layouts.toml` is keyed by.
    pub fn name(self) -> &'static str {
        match self {
            LayoutKind::SceneFlow => "sceneflow",
            LayoutKind::SceneFlowFlat => "sceneflow-flat",
            LayoutKind::Kitti2012 => "kitti2012",
            LayoutKind::Kitti2015 => "kitti2015",
            LayoutKind::Middlebury2014 => "middlebury2014",
            LayoutKind::Middlebury2006 => "middlebury2006",
            LayoutKind::Eth3d => "eth3d",
            LayoutKind::PixelAccurate => "pixelaccurate",
            LayoutKind::FlyingShapes => "flyingshapes",
            LayoutKind::DrivingStereo => "drivingstereo",
            LayoutKind::DrivingStereoWeather => "drivingstereo-weather",
            LayoutKind::Pairs => "pairs",
        }
    }

    /// The layout whose [`LayoutKind::name`] is `s`.
    pub fn parse(s: &str) -> std::result::Result<Self, crate::error::ParseError> {
        LayoutKind::ALL
            .into_iter()
            .find(|l| l.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = LayoutKind::ALL.iter().map(|l| l.name()).collect();
                crate::error::ParseError::UnknownLayout {
                    got: s.to_string(),
                    known: names.join(", "),
                }
            })
    }
}

impl std::fmt::Display for LayoutKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// How an occlusion / validity mask is encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum MaskKind {
    /// Middlebury/ETH3D `mask0nocc.png`: 255 non-occluded, 128 occluded, 0 invalid.
    MiddleburyNocc,
    /// SceneFlow/FlyingShapes occlusion PNG: non-zero = occluded in the other view.
    OccludedNonZero,
}

/// Where a sample's calibration comes from.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub(crate) enum CalibSource {
    KittiFile(PathBuf, #[serde(skip)] KittiCameras),
    MiddleburyFile(PathBuf),
    Known(#[serde(skip)] Calibration),
    Missing(String),
}

/// Ground truth stored as metric depth rather than disparity (PixelAccurateDepth).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct DepthGt {
    /// The `.npz` archive (depth in metres, 0 where unknown).
    pub path: PathBuf,
    /// Array name inside the `.npz`.
    pub array: String,
}

/// One rectified stereo pair and everything known about it.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Sample {
    /// Stable identifier, unique in the dataset; predictions are matched to GT by it.
    pub id: String,
    /// Left image file, the reference view of `disp_left`.
    pub left: PathBuf,
    /// Right image file.
    pub right: PathBuf,
    /// Left-view GT disparity file (all pixels), encoded as the layout says.
    pub disp_left: Option<PathBuf>,
    /// Right-view GT disparity file, same encoding.
    pub disp_right: Option<PathBuf>,
    /// KITTI's non-occluded GT (`disp_noc`), when `disp_left` is the all-pixels map.
    pub disp_left_noc: Option<PathBuf>,
    #[serde(skip)]
    pub(crate) disp_format: DispFormat,
    pub(crate) mask_left: Option<(PathBuf, MaskKind)>,
    pub(crate) mask_right: Option<(PathBuf, MaskKind)>,
    /// KITTI 2015 `obj_map` (non-zero = foreground object).
    pub obj_map: Option<PathBuf>,
    /// Metric depth GT, for datasets that ship depth instead of disparity.
    pub depth_gt: Option<DepthGt>,
    pub(crate) calib: CalibSource,
}

impl Sample {
    fn new(id: String, left: PathBuf, right: PathBuf, calib: CalibSource) -> Self {
        Sample {
            id,
            left,
            right,
            disp_left: None,
            disp_right: None,
            disp_left_noc: None,
            disp_format: DispFormat::Pfm,
            mask_left: None,
            mask_right: None,
            obj_map: None,
            depth_gt: None,
            calib,
        }
    }

    /// Decodes [`Sample::left`].
    pub fn read_left(&self) -> Result<Image> {
        read_image(&self.left)
    }

    /// Decodes [`Sample::right`].
    pub fn read_right(&self) -> Result<Image> {
        read_image(&self.right)
    }

    /// Reads both views (in parallel) and checks that they have the same size.
    pub fn read_pair(&self) -> Result<(Image, Image)> {
        let (l, r) = rayon::join(|| self.read_left(), || self.read_right());
        let (l, r) = (l?, r?);
        check_same_size(
            &self.id,
            "left image",
            (l.width, l.height),
            "right image",
            (r.width, r.height),
        )?;
        Ok((l, r))
    }

    fn read_disp(
        &self,
        p: &Option<PathBuf>,
        size: Option<(usize, usize)>,
    ) -> Result<Option<DisparityMap>> {
        let Some(p) = p else { return Ok(None) };
        let d = read_disparity(p, Some(self.disp_format))?;
        d.ensure_any_valid(p)?;
        if let Some(s) = size {
            check_same_size(
                &self.id,
                "image",
                s,
                &p.display().to_string(),
                (d.width, d.height),
            )?;
        }
        Ok(Some(d))
    }

    /// The left-view GT disparity (all pixels), checked against `size` if given.
    pub fn read_disp_left(&self, size: Option<(usize, usize)>) -> Result<Option<DisparityMap>> {
        if let (None, Some(gt)) = (&self.disp_left, &self.depth_gt) {
            return self.depth_gt_as_disparity(gt, size).map(Some);
        }
        self.read_disp(&self.disp_left, size)
    }

    /// The right-view GT disparity, checked against `size` if given.
    pub fn read_disp_right(&self, size: Option<(usize, usize)>) -> Result<Option<DisparityMap>> {
        self.read_disp(&self.disp_right, size)
    }

    /// KITTI's non-occluded left GT, checked against `size` if given.
    pub fn read_disp_left_noc(&self, size: Option<(usize, usize)>) -> Result<Option<DisparityMap>> {
        self.read_disp(&self.disp_left_noc, size)
    }

    /// Metric depth GT (PixelAccurateDepth), 0 where unknown.
    pub fn read_depth_gt(&self) -> Result<Option<(usize, usize, Vec<f32>)>> {
        let Some(gt) = &self.depth_gt else {
            return Ok(None);
        };
        let n = crate::formats::npy::read_npz(&gt.path, &gt.array)?;
        Ok(Some((n.width, n.height, n.data)))
    }

    fn depth_gt_as_disparity(
        &self,
        gt: &DepthGt,
        size: Option<(usize, usize)>,
    ) -> Result<DisparityMap> {
        let n = crate::formats::npy::read_npz(&gt.path, &gt.array)?;
        if let Some(s) = size {
            check_same_size(
                &self.id,
                "image",
                s,
                &gt.path.display().to_string(),
                (n.width, n.height),
            )?;
        }
        let c = self.calibration()?;
        let data = n
            .data
            .iter()
            .map(|&z| {
                if z > 0.0 && z.is_finite() {
                    c.disparity(z)
                } else {
                    f32::NAN
                }
            })
            .collect();
        let d = DisparityMap::from_vec(n.width, n.height, data);
        d.ensure_any_valid(&gt.path)?;
        Ok(d)
    }

    /// Non-occluded mask of the left view (true = visible in both views and valid), if known.
    pub fn read_noc_mask_left(&self) -> Result<Option<Vec<bool>>> {
        read_mask(&self.mask_left)
    }

    /// Non-occluded mask of the right view (true = visible in both views and valid), if known.
    pub fn read_noc_mask_right(&self) -> Result<Option<Vec<bool>>> {
        read_mask(&self.mask_right)
    }

    /// Middlebury-style masks of the left view: (non-occluded, all-valid). For SceneFlow-style
    /// occlusion maps "all" is every pixel.
    pub fn read_masks_left(&self) -> Result<Option<(Vec<bool>, Vec<bool>)>> {
        let Some((p, kind)) = &self.mask_left else {
            return Ok(None);
        };
        let (_, _, v) = read_gray8(p)?;
        Ok(Some(match kind {
            MaskKind::MiddleburyNocc => (
                v.iter().map(|&b| b == 255).collect(),
                v.iter().map(|&b| b != 0).collect(),
            ),
            MaskKind::OccludedNonZero => (v.iter().map(|&b| b == 0).collect(), vec![true; v.len()]),
        }))
    }

    /// Foreground mask from `obj_map` (true = foreground object).
    pub fn read_foreground(&self) -> Result<Option<Vec<bool>>> {
        let Some(p) = &self.obj_map else {
            return Ok(None);
        };
        let (_, _, v) = read_gray8(p)?;
        Ok(Some(v.into_iter().map(|b| b != 0).collect()))
    }

    /// Whether the sample's calibration comes from a file of its own (KITTI, Middlebury), as
    /// opposed to none or a value the layout knows.
    pub fn has_calibration_file(&self) -> bool {
        matches!(
            self.calib,
            CalibSource::KittiFile(..) | CalibSource::MiddleburyFile(_)
        )
    }

    /// The calibration, validated; an error names the sample if none is known.
    pub fn calibration(&self) -> Result<Calibration> {
        let c = match &self.calib {
            CalibSource::KittiFile(p, cams) => calib::read_kitti(p, *cams)?,
            CalibSource::MiddleburyFile(p) => calib::read_middlebury(p)?
                .calib
                .expect("read_middlebury returns a calibration"),
            CalibSource::Known(c) => c.clone(),
            CalibSource::Missing(why) => {
                return Err(IoError::Calibration {
                    path: self.left.clone(),
                    reason: format!(
                        "sample {}: no calibration ({why}); pass --focal and --baseline",
                        self.id
                    ),
                });
            }
        };
        c.validate()?;
        Ok(c)
    }
}

fn read_mask(m: &Option<(PathBuf, MaskKind)>) -> Result<Option<Vec<bool>>> {
    let Some((p, kind)) = m else { return Ok(None) };
    let (_, _, v) = read_gray8(p)?;
    Ok(Some(match kind {
        MaskKind::MiddleburyNocc => v.into_iter().map(|b| b == 255).collect(),
        MaskKind::OccludedNonZero => v.into_iter().map(|b| b == 0).collect(),
    }))
}

/// Fails with a size-mismatch error naming the sample and both files.
pub fn check_same_size(
    what: &str,
    a_name: &str,
    a: (usize, usize),
    b_name: &str,
    b: (usize, usize),
) -> Result<()> {
    if a != b {
        return Err(IoError::SizeMismatch {
            what: what.to_string(),
            a_name: a_name.to_string(),
            a_w: a.0,
            a_h: a.1,
            b_name: b_name.to_string(),
            b_w: b.0,
            b_h: b.1,
        });
    }
    Ok(())
}

/// All samples of one dataset under `root`, sorted by id.
#[derive(Clone, Debug)]
pub struct Dataset {
    /// The layout named, or the one detected.
    pub layout: LayoutKind,
    /// The folder given to [`discover`].
    pub root: PathBuf,
    /// Sorted by id, ids unique; a split may have dropped some.
    pub samples: Vec<Sample>,
}

impl Dataset {
    /// The path of `file` relative to the dataset root (for mirroring the layout elsewhere).
    pub fn relative<'a>(&self, file: &'a Path) -> &'a Path {
        file.strip_prefix(&self.root).unwrap_or(file)
    }

    /// Keeps only the samples whose id is in `ids` (in the dataset's order).
    pub fn retain_ids(&mut self, ids: &std::collections::BTreeSet<String>) {
        self.samples.retain(|s| ids.contains(&s.id));
    }
}

/// Options that change how a layout is read.
#[derive(Clone, Debug, Default)]
pub struct LayoutOptions {
    /// SceneFlow pass to read (`clean` or `final`); default: cleanpass when both exist.
    pub pass: Option<String>,
    /// SceneFlow baseline convention.
    pub sceneflow_baseline: Option<calib::SceneFlowBaseline>,
}

/// Enumerates the samples under `root` with the named layout, or the first layout that finds
/// any. An empty or unrecognised root is an error naming it.
pub fn discover(root: &Path, layout: Option<LayoutKind>, opts: &LayoutOptions) -> Result<Dataset> {
    if !root.is_dir() {
        return Err(IoError::Dataset {
            root: root.to_path_buf(),
            reason: "not a directory".into(),
        });
    }
    let try_one = |l: LayoutKind| -> Result<Vec<Sample>> {
        match l {
            LayoutKind::SceneFlow => sceneflow::official(root, opts),
            LayoutKind::SceneFlowFlat => sceneflow::flat(root, opts, false),
            LayoutKind::FlyingShapes => sceneflow::flat(root, opts, true),
            LayoutKind::Kitti2012 => kitti::kitti2012(root),
            LayoutKind::Kitti2015 => kitti::kitti2015(root),
            LayoutKind::Middlebury2014 => middlebury::middlebury2014(root),
            LayoutKind::Middlebury2006 => middlebury::middlebury2006(root),
            LayoutKind::Eth3d => middlebury::eth3d(root),
            LayoutKind::PixelAccurate => pixelaccurate::samples(root),
            LayoutKind::DrivingStereo => drivingstereo::train_test(root),
            LayoutKind::DrivingStereoWeather => drivingstereo::weather(root),
            LayoutKind::Pairs => pairs::samples(root),
        }
    };
    let finish = |layout: LayoutKind, mut samples: Vec<Sample>| -> Result<Dataset> {
        samples.sort_by(|a, b| a.id.cmp(&b.id));
        if let Some(w) = samples.windows(2).find(|w| w[0].id == w[1].id) {
            return Err(IoError::Dataset {
                root: root.to_path_buf(),
                reason: format!(
                    "two samples share the id {:?} ({} and {})",
                    w[0].id,
                    w[0].left.display(),
                    w[1].left.display()
                ),
            });
        }
        Ok(Dataset {
            layout,
            root: root.to_path_buf(),
            samples,
        })
    };
    match layout {
        Some(l) => {
            let samples = try_one(l)?;
            if samples.is_empty() {
                return Err(IoError::Dataset {
                    root: root.to_path_buf(),
                    reason: format!(
                        "no {l} samples found (see docs/datasets.md for the expected folders)"
                    ),
                });
            }
            finish(l, samples)
        }
        None => {
            for l in LayoutKind::ALL {
                let samples = try_one(l)?;
                if !samples.is_empty() {
                    return finish(l, samples);
                }
            }
            Err(IoError::Dataset {
                root: root.to_path_buf(),
                reason: "empty or unrecognised dataset root: no supported layout found \
                         (name one with --layout; see docs/datasets.md)"
                    .into(),
            })
        }
    }
}

/// Sorted entries of a directory (missing directory → empty).
pub(crate) fn list_dir(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|rd| rd.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    v.sort();
    v
}

pub(crate) fn has_ext(p: &Path, exts: &[&str]) -> bool {
    p.extension()
        .is_some_and(|e| exts.iter().any(|x| e.eq_ignore_ascii_case(x)))
}

pub(crate) fn stem(p: &Path) -> String {
    p.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// The first existing file among `base.ext` for the given extensions.
pub(crate) fn with_any_ext(base: &Path, exts: &[&str]) -> Option<PathBuf> {
    exts.iter()
        .map(|e| base.with_extension(e))
        .find(|p| p.is_file())
}
