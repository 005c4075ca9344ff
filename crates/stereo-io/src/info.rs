//! A dataset's summary for `fogbench info`: layout, counts, sizes and ground-truth statistics.

use crate::error::Result;
use crate::layout::Dataset;
use rayon::prelude::*;

/// What `fogbench info` reports (`--json` keys are these field names).
#[derive(Clone, Debug, serde::Serialize)]
pub struct DatasetInfo {
    /// Layout name, as `--layout` takes it.
    pub layout: String,
    /// Dataset root folder, as displayed.
    pub root: String,
    /// Number of samples, after any split.
    pub samples: usize,
    /// Width of the first sample's left image in pixels (0 without samples).
    pub width: usize,
    /// Height of the first sample's left image in pixels (0 without samples).
    pub height: usize,
    /// Every distinct image size, as `WxH`.
    pub sizes: Vec<String>,
    /// Samples with left GT disparity, or depth GT that converts to it.
    pub with_disp_left: usize,
    /// Samples with right-view GT disparity.
    pub with_disp_right: usize,
    /// Samples with KITTI's non-occluded GT.
    pub with_disp_noc: usize,
    /// Samples with a left-view occlusion mask.
    pub with_masks: usize,
    /// Samples with a KITTI 2015 foreground `obj_map`.
    pub with_obj_map: usize,
    /// Samples with metric depth GT (PixelAccurateDepth).
    pub with_depth_gt: usize,
    /// Samples whose calibration reads and validates.
    pub with_calibration: usize,
    /// Samples that have a calibration file which does not read or validate (garbage, out of
    /// range), as opposed to having none.
    pub bad_calibration: usize,
    /// The first such file's error, for the message.
    pub first_calibration_error: Option<String>,
    /// Smallest valid left GT disparity over all samples, in pixels; `None` without GT.
    pub disp_min: Option<f32>,
    /// Largest valid left GT disparity over all samples, in pixels; `None` without GT.
    pub disp_max: Option<f32>,
    /// Valid share of all left GT pixels (fraction 0–1); `None` without GT.
    pub valid_fraction: Option<f64>,
}

struct GtStats {
    min: f32,
    max: f32,
    valid: usize,
    total: usize,
}

/// Reads every sample's image header and left GT (in parallel) and summarises them.
pub fn summarize(ds: &Dataset, progress: &(dyn Fn() + Sync)) -> Result<DatasetInfo> {
    let per: Vec<((usize, usize), Option<GtStats>)> = ds
        .samples
        .par_iter()
        .map(|s| {
            let (w, h) = image::image_dimensions(&s.left)
                .map(|(w, h)| (w as usize, h as usize))
                .map_err(|e| crate::IoError::ImageDecode {
                    path: s.left.clone(),
                    source: e,
                })?;
            let stats = s.read_disp_left(Some((w, h)))?.map(|d| {
                let (min, max) = d.range().unwrap_or((f32::INFINITY, f32::NEG_INFINITY));
                GtStats {
                    min,
                    max,
                    valid: d.data.iter().filter(|v| v.is_finite()).count(),
                    total: d.data.len(),
                }
            });
            progress();
            Ok(((w, h), stats))
        })
        .collect::<Result<_>>()?;
    let mut sizes: Vec<String> = per.iter().map(|((w, h), _)| format!("{w}x{h}")).collect();
    sizes.dedup();
    sizes.sort();
    sizes.dedup();
    let gts: Vec<&GtStats> = per.iter().filter_map(|(_, g)| g.as_ref()).collect();
    let (valid, total) = gts
        .iter()
        .fold((0, 0), |a, g| (a.0 + g.valid, a.1 + g.total));
    let min = gts.iter().map(|g| g.min).fold(f32::INFINITY, f32::min);
    let max = gts.iter().map(|g| g.max).fold(f32::NEG_INFINITY, f32::max);
    let count = |f: &dyn Fn(&crate::Sample) -> bool| ds.samples.iter().filter(|s| f(s)).count();
    // A sample with a calibration file that does not read is not one "without calibration":
    // the two are counted apart, so that garbage is not reported as missing.
    let calib_errors: Vec<String> = ds
        .samples
        .iter()
        .filter(|s| s.has_calibration_file())
        .filter_map(|s| s.calibration().err().map(|e| e.to_string()))
        .collect();
    Ok(DatasetInfo {
        layout: ds.layout.name().to_string(),
        root: ds.root.display().to_string(),
        samples: ds.samples.len(),
        width: per.first().map_or(0, |p| p.0.0),
        height: per.first().map_or(0, |p| p.0.1),
        sizes,
        with_disp_left: count(&|s| s.disp_left.is_some() || s.depth_gt.is_some()),
        with_disp_right: count(&|s| s.disp_right.is_some()),
        with_disp_noc: count(&|s| s.disp_left_noc.is_some()),
        with_masks: count(&|s| s.mask_left.is_some()),
        with_obj_map: count(&|s| s.obj_map.is_some()),
        with_depth_gt: count(&|s| s.depth_gt.is_some()),
        with_calibration: count(&|s| s.calibration().is_ok()),
        bad_calibration: calib_errors.len(),
        first_calibration_error: calib_errors.into_iter().next(),
        disp_min: min.is_finite().then_some(min),
        disp_max: max.is_finite().then_some(max),
        valid_fraction: (total > 0).then(|| valid as f64 / total as f64),
    })
}
