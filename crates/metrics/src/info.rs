//! What a metric key means to whoever shows it: its label, unit, scale and whether higher is
//! better. Each protocol declares the metrics it reports ([`crate::Protocol::metrics`]) with the
//! constructors here, next to the code that computes them; tables, CSV, figures and the Python
//! API read those declarations instead of parsing names.

use serde::Serialize;

/// What a metric's number measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Unit {
    /// Disparity error in pixels (EPE, avgerr, RMS).
    Pixels,
    /// Depth error in metres, or the data's scene unit (RMSE, MAE, their truncated forms).
    Metres,
    /// A share of the evaluated pixels (bad-τ, D1, P1, δ, density): shown in percent.
    Rate,
    /// Relative or log errors (log RMSE, ARD, SILog), and SRD, which is strictly in metres.
    Ratio,
}

/// Which direction of a metric is an improvement.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Better {
    /// Errors and outlier rates.
    Lower,
    /// Inlier rates (δ) and densities.
    Higher,
}

/// One metric as a protocol declares it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MetricInfo {
    /// The key in reports, JSON and CSV: `epe`, `bad3_noc`, `d1_fg`, `delta1`, …
    pub key: String,
    /// `EPE noc`, `bad3 noc`, `δ3`: the name without its unit.
    pub name: String,
    /// What the value measures.
    pub unit: Unit,
    /// Which direction is an improvement.
    pub better: Better,
    /// Whether the protocol stores the value ×100 already (PixelAccurateDepth's δ, ARD,
    /// SILog); other rates are stored as fractions in [0, 1].
    pub stored_percent: bool,
}

/// `key` and `name` with a region suffix (`noc`, `all`, `bg`, `img`, …) appended to both.
fn with_region(key: &str, name: &str, region: &str) -> (String, String) {
    if region.is_empty() {
        (key.to_string(), name.to_string())
    } else {
        (
            format!("{key}_{region}"),
            format!("{name} {}", region.replace('_', " ")),
        )
    }
}

impl MetricInfo {
    fn new(key: &str, name: &str, region: &str, unit: Unit, better: Better) -> Self {
        let (key, name) = with_region(key, name, region);
        MetricInfo {
            key,
            name,
            unit,
            better,
            stored_percent: false,
        }
    }

    /// Mean absolute disparity error over the region (`EPE`; Middlebury's `avgerr` is
    /// [`MetricInfo::avgerr`]).
    pub(crate) fn epe(region: &str) -> Self {
        Self::new("epe", "EPE", region, Unit::Pixels, Better::Lower)
    }

    /// MiddEval3's and ETH3D's name for the mean absolute disparity error.
    pub(crate) fn avgerr(region: &str) -> Self {
        Self::new("avgerr", "avgerr", region, Unit::Pixels, Better::Lower)
    }

    /// Root-mean-square disparity error.
    pub(crate) fn rms(region: &str) -> Self {
        Self::new("rms", "RMS", region, Unit::Pixels, Better::Lower)
    }

    /// Share of pixels with |e| > `tau` px.
    pub(crate) fn bad(tau: f32, region: &str) -> Self {
        Self::new(
            &format!("bad{tau}"),
            &format!("bad{tau}"),
            region,
            Unit::Rate,
            Better::Lower,
        )
    }

    /// KITTI's outlier rate: |e| > 3 px and > 5 % of the ground truth (RAFT-Stereo's KITTI
    /// `d1` is |e| > 3 px alone).
    pub(crate) fn d1(region: &str) -> Self {
        Self::new("d1", "D1", region, Unit::Rate, Better::Lower)
    }

    /// The DSSMD code's P1: share of pixels with |e| > 1 px (`p1`, or `p1_value` over valid GT).
    pub(crate) fn p1(region: &str) -> Self {
        Self::new("p1", "P1", region, Unit::Rate, Better::Lower)
    }

    /// Share of valid ground-truth pixels the submission itself predicted (KITTI devkits).
    pub(crate) fn density(region: &str) -> Self {
        Self::new("density", "density", region, Unit::Rate, Better::Higher)
    }

    /// A depth metric of PixelAccurateDepth's `calc_metrics`, by its key there (errors in
    /// metres, relative errors as ratios, δ inlier rates).
    pub(crate) fn depth(key: &str) -> Self {
        let (name, unit, better) = match key {
            "rmse" | "mae" => (key.to_uppercase(), Unit::Metres, Better::Lower),
            // The truncated forms keep their lower-case names, as the tables always printed them.
            "trmse" | "tmae" => (key.to_string(), Unit::Metres, Better::Lower),
            "rmselog" | "srd" | "ard" | "silog" => (key.to_uppercase(), Unit::Ratio, Better::Lower),
            _ => match key.strip_prefix("delta") {
                Some(n) => (format!("δ{n}"), Unit::Rate, Better::Higher),
                None => (key.to_string(), Unit::Ratio, Better::Lower),
            },
        };
        Self::new(key, &name, "", unit, better)
    }

    /// The same metric, stored ×100 by its protocol.
    pub(crate) fn stored_percent(mut self) -> Self {
        self.stored_percent = true;
        self
    }

    /// A key no protocol declares (a column read from elsewhere): shown under its own name, as
    /// a unitless value where lower is better.
    pub fn undeclared(key: &str) -> Self {
        Self::new(key, key, "", Unit::Ratio, Better::Lower)
    }

    /// What `key` means wherever a protocol reports it, for readers that hold a key but no
    /// report (a table's column header). Protocols agree on every key they share except whether
    /// it is stored ×100; that is left false here, so ask a report for its values' scale.
    pub fn lookup(key: &str) -> Option<Self> {
        crate::protocols::every_metric()
            .iter()
            .find(|m| m.key == key)
            .map(|m| MetricInfo {
                stored_percent: false,
                ..m.clone()
            })
    }

    /// The column label: the name, with `(%)` for rates.
    pub fn label(&self) -> String {
        match self.unit {
            Unit::Rate => format!("{} (%)", self.name),
            _ => self.name.clone(),
        }
    }

    /// The factor from the stored value to the shown one: rates in percent, once.
    pub fn scale(&self) -> f64 {
        if self.unit == Unit::Rate && !self.stored_percent {
            100.0
        } else {
            1.0
        }
    }

    /// Decimals a table shows: 2 for percentages, 3 for the rest.
    pub fn decimals(&self) -> usize {
        if self.unit == Unit::Rate { 2 } else { 3 }
    }

    /// Whether a larger value is the better one.
    pub fn higher_is_better(&self) -> bool {
        self.better == Better::Higher
    }

    /// `↑` or `↓`, as table headers mark the direction.
    pub fn arrow(&self) -> &'static str {
        match self.better {
            Better::Higher => "↑",
            Better::Lower => "↓",
        }
    }
}
