//! Named evaluation protocols: the masks, thresholds, treatment of invalid predictions and
//! aggregation of each source, documented in `docs/metrics.md` with that source.

mod depth_protocols;
mod drivingstereo;
mod kitti;
mod middlebury;
pub mod partial;
mod raft;
mod sceneflow;

use crate::depth::Binning;
use crate::error::{MetricsError, Result};
use crate::info::MetricInfo;
use crate::report::EvalReport;
use crate::sample::EvalSample;
pub use partial::Partial;
use rayon::prelude::*;
use stereo_io::LayoutKind;

/// Which of RAFT-Stereo's `evaluate_stereo.py` validators.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RaftSet {
    /// `validate_kitti`: D1-like |e| > 3 over gt > 0, pooled.
    Kitti,
    /// `validate_things`: |e| > 1 over |gt| < 192, pooled.
    Things,
    /// `validate_middlebury`: |e| > 2 over finite GT, per image.
    Middlebury,
    /// `validate_eth3d`: |e| > 1 over gt < 512, per image.
    Eth3d,
}

/// An evaluation protocol: which pixels count, how invalid predictions are read, which
/// thresholds apply and how samples aggregate. [`Protocol::NAMES`] lists them by name.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Protocol {
    /// 0 < gt < 192; EPE, bad-τ (P1 = bad1, 3px = bad3), D1; pooled over pixels.
    SceneFlow,
    /// Magicboomliu/DSSMD `utils/metric.py` as its validation loop uses it.
    Dssmd {
        /// KITTI's max disparity (320) instead of SceneFlow's (192) for the EPE mask.
        kitti: bool,
        /// Images per validation batch: pooled within a batch, batches averaged.
        batch: usize,
    },
    /// KITTI 2015 devkit: D1 bg/fg/all on occ and noc, counts pooled over images; the C++
    /// devkit interpolates missing predictions first, the MATLAB demo does not.
    Kitti2015 {
        /// Fill invalid predictions by the devkit's background interpolation (the C++
        /// devkit) rather than reading them as 0 (the MATLAB demo).
        interpolate: bool,
    },
    /// KITTI 2012 devkit: Out-Noc/Out-All at 1–5 px, Avg-Noc/Avg-All, averaged per image.
    Kitti2012,
    /// MiddEval3: bad-2.0 and avgerr on nonocc and all, per image, averaged.
    Middlebury,
    /// ETH3D two-view: bad-1, bad-2, avgerr on nonocc, per image, averaged.
    Eth3d,
    /// RAFT-Stereo's evaluation script.
    RaftStereo(RaftSet),
    /// PixelAccurateDepth: per-frame (None) or distance-binned means.
    PixelAccurate(Option<Binning>),
    /// Depth metrics from disparity with the samples' calibration (no fill, no crop).
    Depth,
    /// Every disparity metric over all valid GT (optionally below a max disparity), pooled.
    All {
        /// Ground truth at or above this disparity is left out (`all:max=D`).
        max_disp: Option<f32>,
    },
    /// DrivingStereo: EPE, D1, bad-1/2/3 over 0 < gt < 192, pooled and per image.
    DrivingStereo,
}

/// One scored sample: display metrics for the per-sample table, and what aggregation needs.
#[derive(Clone, Debug, Default)]
pub struct Scored {
    /// The sample's id.
    pub id: String,
    /// The sample's own metrics, under keys the protocol declares.
    pub metrics: Vec<(String, f64)>,
    /// What the protocol's aggregate pools of this sample.
    pub partial: Partial,
    /// Ground-truth pixels the protocol scored in this sample.
    pub valid_pixels: usize,
}

pub(crate) const TAUS: [f32; 5] = [1.0, 2.0, 3.0, 4.0, 5.0];

impl Protocol {
    /// Every name [`Protocol::parse`] accepts without a parameter.
    pub const NAMES: [&'static str; 19] = [
        "sceneflow",
        "dssmd",
        "dssmd-kitti",
        "kitti2015",
        "kitti2015-matlab",
        "kitti2012",
        "middlebury",
        "eth3d",
        "raft-stereo",
        "raft-stereo:kitti",
        "raft-stereo:things",
        "raft-stereo:middlebury",
        "raft-stereo:eth3d",
        "pixelaccurate",
        "pixelaccurate-binned",
        "pixelaccurate-binned-anchor",
        "depth",
        "all",
        "drivingstereo",
    ];

    /// The error for a name no protocol has.
    fn unknown_name(s: &str) -> MetricsError {
        MetricsError::UnknownProtocol {
            name: s.to_string(),
            known: &Protocol::NAMES,
        }
    }

    /// Parses a protocol name; `raft-stereo` picks the validator of `layout`; `dssmd:batch=N`
    /// and `all:max=D` take a parameter.
    pub fn parse(s: &str, layout: Option<LayoutKind>) -> Result<Self> {
        let (name, param) = match s.split_once(':') {
            Some((n, p)) if n != "raft-stereo" => (n, Some(p)),
            _ => (s, None),
        };
        let num = |key: &str| -> Result<Option<f64>> {
            match param {
                None => Ok(None),
                Some(p) => {
                    let v = p
                        .strip_prefix(&format!("{key}="))
                        .and_then(|v| v.parse::<f64>().ok())
                        .filter(|v| *v > 0.0)
                        .ok_or_else(|| Self::unknown_name(s))?;
                    Ok(Some(v))
                }
            }
        };
        Ok(match name {
            "sceneflow" => Protocol::SceneFlow,
            "dssmd" | "dssmd-kitti" => Protocol::Dssmd {
                kitti: name == "dssmd-kitti",
                batch: num("batch")?.map_or(1, |v| v as usize).max(1),
            },
            "kitti2015" => Protocol::Kitti2015 { interpolate: true },
            "kitti2015-matlab" => Protocol::Kitti2015 { interpolate: false },
            "kitti2012" => Protocol::Kitti2012,
            "middlebury" => Protocol::Middlebury,
            "eth3d" => Protocol::Eth3d,
            "raft-stereo" => Protocol::RaftStereo(match layout {
                Some(LayoutKind::Kitti2012 | LayoutKind::Kitti2015) => RaftSet::Kitti,
                Some(LayoutKind::Middlebury2014 | LayoutKind::Middlebury2006) => {
                    RaftSet::Middlebury
                }
                Some(LayoutKind::Eth3d) => RaftSet::Eth3d,
                _ => RaftSet::Things,
            }),
            "raft-stereo:kitti" => Protocol::RaftStereo(RaftSet::Kitti),
            "raft-stereo:things" => Protocol::RaftStereo(RaftSet::Things),
            "raft-stereo:middlebury" => Protocol::RaftStereo(RaftSet::Middlebury),
            "raft-stereo:eth3d" => Protocol::RaftStereo(RaftSet::Eth3d),
            "pixelaccurate" => Protocol::PixelAccurate(None),
            "pixelaccurate-binned" => Protocol::PixelAccurate(Some(Binning::Corrected)),
            "pixelaccurate-binned-anchor" => Protocol::PixelAccurate(Some(Binning::Anchor)),
            "depth" => Protocol::Depth,
            "drivingstereo" => Protocol::DrivingStereo,
            "all" => Protocol::All {
                max_disp: num("max")?.map(|v| v as f32),
            },
            _ => return Err(Self::unknown_name(s)),
        })
    }

    /// The name that parses back to this protocol, parameters included.
    pub fn name(&self) -> String {
        match self {
            Protocol::SceneFlow => "sceneflow".into(),
            Protocol::Dssmd { kitti, batch } => {
                let base = if *kitti { "dssmd-kitti" } else { "dssmd" };
                if *batch == 1 {
                    base.into()
                } else {
                    format!("{base}:batch={batch}")
                }
            }
            Protocol::Kitti2015 { interpolate: true } => "kitti2015".into(),
            Protocol::Kitti2015 { interpolate: false } => "kitti2015-matlab".into(),
            Protocol::Kitti2012 => "kitti2012".into(),
            Protocol::Middlebury => "middlebury".into(),
            Protocol::Eth3d => "eth3d".into(),
            Protocol::RaftStereo(s) => format!("raft-stereo:{}", format!("{s:?}").to_lowercase()),
            Protocol::PixelAccurate(None) => "pixelaccurate".into(),
            Protocol::PixelAccurate(Some(Binning::Corrected)) => "pixelaccurate-binned".into(),
            Protocol::PixelAccurate(Some(Binning::Anchor)) => "pixelaccurate-binned-anchor".into(),
            Protocol::Depth => "depth".into(),
            Protocol::DrivingStereo => "drivingstereo".into(),
            Protocol::All { max_disp: None } => "all".into(),
            Protocol::All { max_disp: Some(m) } => format!("all:max={m}"),
        }
    }

    /// Every metric the protocol reports, in report order, as its module declares them. A
    /// region the data lacks (KITTI 2015's noc without `disp_noc`) is declared but absent.
    pub fn metrics(&self) -> Vec<MetricInfo> {
        match self {
            Protocol::SceneFlow | Protocol::All { .. } => sceneflow::pooled_declared(),
            Protocol::Dssmd { .. } => sceneflow::dssmd_declared(),
            Protocol::Kitti2015 { .. } => kitti::declared_2015(),
            Protocol::Kitti2012 => kitti::declared_2012(),
            Protocol::Middlebury => middlebury::middlebury_declared(),
            Protocol::Eth3d => middlebury::eth3d_declared(),
            Protocol::RaftStereo(set) => raft::declared(*set),
            Protocol::PixelAccurate(_) | Protocol::Depth => depth_protocols::declared(),
            Protocol::DrivingStereo => drivingstereo::declared(),
        }
    }

    /// Scores one sample.
    pub fn score(&self, s: &EvalSample) -> Result<Scored> {
        if (s.pred.width, s.pred.height) != (s.gt.width, s.gt.height) {
            return Err(MetricsError::WrongSize {
                id: s.id.clone(),
                path: "prediction".into(),
                pw: s.pred.width,
                ph: s.pred.height,
                gw: s.gt.width,
                gh: s.gt.height,
            });
        }
        let mut sc = match self {
            Protocol::SceneFlow => sceneflow::score_pooled(s, |g| g > 0.0 && g < 192.0),
            Protocol::All { max_disp } => {
                let m = max_disp.unwrap_or(f32::INFINITY);
                sceneflow::score_pooled(s, move |g| g > 0.0 && g < m)
            }
            Protocol::Dssmd { kitti, .. } => {
                sceneflow::score_dssmd(s, if *kitti { 320.0 } else { 192.0 })
            }
            Protocol::Kitti2015 { interpolate } => kitti::score_2015(s, *interpolate),
            Protocol::Kitti2012 => kitti::score_2012(s),
            Protocol::Middlebury => middlebury::score_middlebury(s),
            Protocol::Eth3d => middlebury::score_eth3d(s),
            Protocol::RaftStereo(set) => raft::score(s, *set),
            Protocol::PixelAccurate(b) => depth_protocols::score_pixelaccurate(s, *b)?,
            Protocol::Depth => depth_protocols::score_depth(s)?,
            Protocol::DrivingStereo => drivingstereo::score(s),
        };
        sc.id = s.id.clone();
        Ok(sc)
    }

    /// Aggregates scored samples (in id order) into the summary.
    pub fn aggregate(&self, scored: &[Scored]) -> Vec<(String, f64)> {
        match self {
            Protocol::SceneFlow | Protocol::All { .. } => sceneflow::aggregate_pooled(scored),
            Protocol::Dssmd { batch, .. } => sceneflow::aggregate_dssmd(scored, *batch),
            Protocol::Kitti2015 { .. } => kitti::aggregate_2015(scored),
            Protocol::Kitti2012 | Protocol::Middlebury | Protocol::Eth3d => mean_of_metrics(scored),
            Protocol::RaftStereo(set) => raft::aggregate(scored, *set),
            Protocol::PixelAccurate(_) | Protocol::Depth => mean_of_metrics(scored),
            Protocol::DrivingStereo => drivingstereo::aggregate(scored),
        }
    }
}

/// Every metric any protocol declares, once per key (protocols that share a key agree on its
/// meaning; see the test).
pub(crate) fn every_metric() -> &'static [MetricInfo] {
    static ALL: std::sync::OnceLock<Vec<MetricInfo>> = std::sync::OnceLock::new();
    ALL.get_or_init(|| {
        let mut all: Vec<MetricInfo> = Vec::new();
        for name in Protocol::NAMES {
            let p = Protocol::parse(name, None).expect("every listed name parses");
            for m in p.metrics() {
                if !all.iter().any(|a| a.key == m.key) {
                    all.push(m);
                }
            }
        }
        all
    })
}

/// The per-image mean of every per-sample metric (NaN entries skipped per metric).
pub(crate) fn mean_of_metrics(scored: &[Scored]) -> Vec<(String, f64)> {
    let Some(first) = scored.first() else {
        return vec![];
    };
    first
        .metrics
        .iter()
        .enumerate()
        .map(|(k, (name, _))| {
            let vals: Vec<f64> = scored
                .iter()
                .map(|s| s.metrics[k].1)
                .filter(|v| !v.is_nan())
                .collect();
            let m = if vals.is_empty() {
                f64::NAN
            } else {
                vals.iter().sum::<f64>() / vals.len() as f64
            };
            (name.clone(), m)
        })
        .collect()
}

/// Scores every id (loading each with `load`, in parallel) and aggregates. `load` returns
/// `Ok(None)` for a sample to skip as missing (only when missing predictions are allowed).
pub fn evaluate(
    protocol: &Protocol,
    ids: &[String],
    load: &(dyn Fn(&str) -> Result<Option<EvalSample>> + Sync),
    progress: &(dyn Fn() + Sync),
) -> Result<EvalReport> {
    if ids.is_empty() {
        return Err(MetricsError::Empty("no samples".into()));
    }
    let results: Vec<Result<Option<Scored>>> = ids
        .par_iter()
        .map(|id| {
            let r = load(id).and_then(|s| s.map(|s| protocol.score(&s)).transpose());
            progress();
            r
        })
        .collect();
    let mut acc = Accumulator::new(*protocol);
    for (id, r) in ids.iter().zip(results) {
        match r? {
            Some(s) => acc.push(s),
            None => acc.skip(id.clone()),
        }
    }
    acc.report()
}

/// Samples scored one at a time and aggregated as [`evaluate`] does, for a validation loop
/// that holds one frame at a time but wants a pooled protocol's numbers (KITTI's D1 pools
/// pixel counts over the images, not their per-image rates).
#[derive(Clone, Debug)]
pub struct Accumulator {
    protocol: Protocol,
    scored: Vec<Scored>,
    missing: Vec<String>,
}

impl Accumulator {
    /// No samples yet.
    pub fn new(protocol: Protocol) -> Self {
        Accumulator {
            protocol,
            scored: Vec::new(),
            missing: Vec::new(),
        }
    }

    /// The protocol samples are scored under.
    pub fn protocol(&self) -> &Protocol {
        &self.protocol
    }

    /// Scores `s` and keeps what aggregation needs (counts and sums, not pixels); returns its
    /// own metrics.
    pub fn add(&mut self, s: &EvalSample) -> Result<&Scored> {
        let scored = self.protocol.score(s)?;
        self.scored.push(scored);
        Ok(self.scored.last().expect("just pushed"))
    }

    /// Adds a sample scored elsewhere (in parallel) under the same protocol.
    pub fn push(&mut self, scored: Scored) {
        self.scored.push(scored);
    }

    /// Records a sample without a prediction.
    pub fn skip(&mut self, id: String) {
        self.missing.push(id);
    }

    /// Samples scored so far.
    pub fn len(&self) -> usize {
        self.scored.len()
    }

    /// Whether no sample was scored yet.
    pub fn is_empty(&self) -> bool {
        self.scored.is_empty()
    }

    /// The aggregate over every sample added so far.
    pub fn report(&self) -> Result<EvalReport> {
        if self.scored.is_empty() {
            return Err(MetricsError::Empty(if self.missing.is_empty() {
                "no samples".into()
            } else {
                format!("all {} predictions are missing", self.missing.len())
            }));
        }
        let valid: usize = self.scored.iter().map(|s| s.valid_pixels).sum();
        if valid == 0 {
            // Every error rate would read 0 % over nothing.
            return Err(MetricsError::Empty(format!(
                "protocol {} leaves 0 valid ground-truth pixels in {} sample(s)",
                self.protocol.name(),
                self.scored.len()
            )));
        }
        Ok(EvalReport {
            protocol: self.protocol.name(),
            valid_pixels: valid,
            summary: self.protocol.aggregate(&self.scored),
            per_sample: self.scored.clone(),
            missing: self.missing.clone(),
            info: self.protocol.metrics(),
        })
    }
}
