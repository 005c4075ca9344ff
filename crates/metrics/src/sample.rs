//! One prediction with everything its ground truth comes with.

use stereo_io::{Calibration, DisparityMap};

/// A prediction and its ground truth. Disparities are NaN where invalid.
#[derive(Clone, Debug)]
pub struct EvalSample {
    /// The sample's id in its dataset (`000046_10`, `TEST/A/0000/0006`).
    pub id: String,
    /// The prediction: left-view disparity in pixels, or depth in metres when `pred_is_depth`.
    pub pred: DisparityMap,
    /// All-pixels ground truth (KITTI `disp_occ`, Middlebury `disp0GT`, SceneFlow, …).
    pub gt: DisparityMap,
    /// Non-occluded ground truth (KITTI `disp_noc`).
    pub gt_noc: Option<DisparityMap>,
    /// Non-occluded mask (true = visible in both views), from Middlebury/ETH3D `mask0nocc.png`
    /// (255) or SceneFlow occlusion maps.
    pub noc_mask: Option<Vec<bool>>,
    /// Middlebury/ETH3D "all" mask (mask value ≠ 0); None means every GT pixel counts.
    pub all_mask: Option<Vec<bool>>,
    /// KITTI 2015 `obj_map` (true = foreground).
    pub foreground: Option<Vec<bool>>,
    /// Focal length, baseline and offset, for the protocols that score depth.
    pub calib: Option<Calibration>,
    /// Metric depth GT (PixelAccurateDepth), 0 where unknown.
    pub depth_gt: Option<Vec<f32>>,
    /// The prediction already is metric depth (a PixelAccurateDepth `.npz` submission).
    pub pred_is_depth: bool,
}

impl EvalSample {
    /// A prediction and its all-pixels ground truth, with nothing else.
    pub fn new(id: impl Into<String>, pred: DisparityMap, gt: DisparityMap) -> Self {
        EvalSample {
            id: id.into(),
            pred,
            gt,
            gt_noc: None,
            noc_mask: None,
            all_mask: None,
            foreground: None,
            calib: None,
            depth_gt: None,
            pred_is_depth: false,
        }
    }

    /// Ground-truth width, pixels.
    pub fn width(&self) -> usize {
        self.gt.width
    }

    /// Ground-truth height, pixels.
    pub fn height(&self) -> usize {
        self.gt.height
    }
}
