//! PixelAccurateDepthBenchmark (Gruber et al., 3DV 2019): `rgb_left_8bit/ID.png`,
//! `rgb_right_8bit/ID.png`, one static depth GT per scene in `intermetric_rgb_left/sceneN.npz`
//! (`arr_0`, metres, 0 = unknown). Ids are `{scene}_{day|night}_{weather}_{i}`, weather being
//! `clear`, `fog{V}` (visibility V m, 20…100) or `rain{R}`.

use super::{CalibSource, DepthGt, Sample, has_ext, list_dir, stem};
use crate::calib;
use crate::error::Result;
use std::path::Path;

/// The parts of a PixelAccurateDepth sample id.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PixelAccurateId {
    /// `sceneN`, which also names the scene's depth GT file.
    pub scene: String,
    /// `day` or `night`, as the id spells it.
    pub daytime: String,
    /// `clear`, `fog{V}` or `rain{R}`.
    pub weather: String,
    /// The id's trailing number.
    pub index: u32,
}

impl PixelAccurateId {
    /// Splits an id into its four `_`-separated parts; `None` unless there are four and the
    /// last is a number.
    pub fn parse(id: &str) -> Option<Self> {
        let parts: Vec<&str> = id.split('_').collect();
        let [scene, daytime, weather, index] = parts.as_slice() else {
            return None;
        };
        Some(PixelAccurateId {
            scene: scene.to_string(),
            daytime: daytime.to_string(),
            weather: weather.to_string(),
            index: index.parse().ok()?,
        })
    }

    /// Visibility in metres for `fog{V}` samples.
    pub fn fog_visibility(&self) -> Option<f64> {
        self.weather.strip_prefix("fog")?.parse().ok()
    }
}

pub(crate) fn samples(root: &Path) -> Result<Vec<Sample>> {
    let left_dir = root.join("rgb_left_8bit");
    let right_dir = root.join("rgb_right_8bit");
    if !left_dir.is_dir() || !right_dir.is_dir() {
        return Ok(vec![]);
    }
    let mut out = Vec::new();
    for left in list_dir(&left_dir) {
        if !has_ext(&left, &["png"]) {
            continue;
        }
        let id = stem(&left);
        let right = right_dir.join(left.file_name().expect("listed file has a name"));
        if !right.is_file() {
            continue;
        }
        let mut s = Sample::new(
            id.clone(),
            left,
            right,
            CalibSource::Known(calib::pixel_accurate_depth()),
        );
        if let Some(pid) = PixelAccurateId::parse(&id) {
            let gt = root
                .join("intermetric_rgb_left")
                .join(format!("{}.npz", pid.scene));
            if gt.is_file() {
                s.depth_gt = Some(DepthGt {
                    path: gt,
                    array: "arr_0".into(),
                });
            }
        }
        out.push(s);
    }
    Ok(out)
}
