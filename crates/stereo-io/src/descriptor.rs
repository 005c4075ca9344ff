//! Per-dataset defaults from `datasets/layouts.toml` (embedded at build time): camera height
//! and pitch for height fog, the disparity range, the default metric protocol and fog preset.

use crate::layout::LayoutKind;
use std::collections::BTreeMap;

const TOML: &str = include_str!("../../../datasets/layouts.toml");

/// One layout's table in `datasets/layouts.toml`; a key the table lacks is `None`.
#[derive(Clone, Debug, Default, PartialEq, serde::Deserialize)]
pub struct Descriptor {
    /// A short human-readable name of the dataset (`KITTI Stereo 2015`).
    pub description: String,
    /// Largest disparity in pixels, bounding matching and the metrics' masks.
    pub max_disp: Option<usize>,
    /// Camera height above the ground in scene units (metres for KITTI), for height fog.
    pub camera_height: Option<f64>,
    /// Camera pitch in degrees, positive looking down.
    pub pitch: Option<f64>,
    /// Metric protocol `fogbench eval` and `fogbench bench` use unless told otherwise.
    pub protocol: Option<String>,
    /// Fog preset of the paper's protocol for this dataset.
    pub preset: Option<String>,
}

/// The descriptor of `layout` (every layout has one; a test checks it).
pub fn for_layout(layout: LayoutKind) -> Descriptor {
    let all: BTreeMap<String, Descriptor> =
        toml::from_str(TOML).expect("datasets/layouts.toml parses");
    all.get(layout.name()).cloned().unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_layout_is_described() {
        let all: BTreeMap<String, Descriptor> = toml::from_str(TOML).unwrap();
        for l in LayoutKind::ALL {
            let d = all.get(l.name()).unwrap_or_else(|| panic!("{l} missing"));
            assert!(!d.description.is_empty() && d.max_disp.is_some() && d.protocol.is_some());
        }
        assert_eq!(for_layout(LayoutKind::Kitti2015).camera_height, Some(1.65));
    }
}
