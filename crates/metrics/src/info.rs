//! What a metric key means to whoever shows it: its label, unit, scale and whether higher is
//! better. The keys are this crate's (every protocol names its metrics from one grammar:
//! `epe`, `bad3_noc`, `d1_fg`, `delta1`, …), so this is the one place that reads them; tables,
//! CSV, figures and the Python API ask here instead of parsing names themselves.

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
    /// A ratio without unit (SRD, log RMSE, ARD, SILog).
    Ratio,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Better {
    Lower,
    Higher,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MetricInfo {
    pub key: String,
    /// `EPE noc`, `bad3 noc`, `δ3`: the name without its unit.
    pub name: String,
    pub unit: Unit,
    pub better: Better,
    /// Whether the protocol stores the value ×100 already (PixelAccurateDepth's δ, ARD,
    /// SILog); other rates are stored as fractions in [0, 1].
    pub stored_percent: bool,
}

/// Metric names written in capitals.
const UPPER: [&str; 10] = [
    "epe", "rmse", "mae", "srd", "ard", "silog", "d1", "p1", "rms", "rmselog",
];

impl MetricInfo {
    /// The meaning of `key` in a report whose protocol stores `percent_keys` ×100.
    pub fn of<S: AsRef<str>>(key: &str, percent_keys: &[S]) -> Self {
        let (head, tail) = key.split_once('_').unwrap_or((key, ""));
        let starts = |p: &[&str]| p.iter().any(|p| head.starts_with(p));
        let unit = if starts(&["bad", "d1", "p1", "density", "delta"]) {
            Unit::Rate
        } else if starts(&["epe", "avgerr", "rms"]) && !starts(&["rmse"]) {
            Unit::Pixels
        } else if starts(&["rmse", "mae", "tmae", "trmse"]) && head != "rmselog" {
            Unit::Metres
        } else {
            Unit::Ratio
        };
        let mut name = if let Some(n) = head.strip_prefix("delta") {
            format!("δ{n}")
        } else if UPPER.contains(&head) {
            head.to_uppercase()
        } else {
            head.to_string()
        };
        if !tail.is_empty() {
            name.push(' ');
            name.push_str(&tail.replace('_', " "));
        }
        MetricInfo {
            key: key.to_string(),
            name,
            unit,
            better: if starts(&["delta", "density"]) {
                Better::Higher
            } else {
                Better::Lower
            },
            stored_percent: percent_keys.iter().any(|k| k.as_ref() == key),
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    fn info(key: &str) -> MetricInfo {
        MetricInfo::of::<&str>(key, &[])
    }

    #[test]
    fn keys_of_every_protocol_get_their_meaning() {
        assert_eq!(info("epe").label(), "EPE");
        assert_eq!(info("p1").label(), "P1 (%)");
        assert_eq!(info("bad3_noc").label(), "bad3 noc (%)");
        assert_eq!(info("epe_noc").label(), "EPE noc");
        assert_eq!(info("delta3").label(), "δ3 (%)");
        assert_eq!(info("avgerr_nonocc").unit, Unit::Pixels);
        assert_eq!(info("rms").unit, Unit::Pixels);
        assert_eq!(info("rmse").unit, Unit::Metres);
        assert_eq!(info("trmse").unit, Unit::Metres);
        assert_eq!(info("rmselog").unit, Unit::Ratio);
        assert_eq!(info("srd").unit, Unit::Ratio);
        assert_eq!(info("d1_fg").unit, Unit::Rate);
        assert!(info("delta1").higher_is_better() && info("density_noc").higher_is_better());
        assert!(!info("rmse").higher_is_better() && !info("bad2").higher_is_better());
        assert_eq!((info("d1").scale(), info("d1").decimals()), (100.0, 2));
        assert_eq!((info("epe").scale(), info("epe").decimals()), (1.0, 3));
        // δ stored ×100 by PixelAccurateDepth is shown as it is.
        let d = MetricInfo::of("delta1", &["delta1".to_string()]);
        assert!(d.stored_percent && d.scale() == 1.0 && d.label() == "δ1 (%)");
    }
}
