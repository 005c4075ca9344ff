//! Robustness scores over fog severities, in the manner of ImageNet-C's corruption error and
//! RoboDepth's mCE / mRR: from one model's main error `E_s` at each severity `s` (and clean),
//! against a named reference model's. Each score is declared ([`SCORES`]) with its direction
//! and definition, as protocols declare their metrics ([`crate::MetricInfo`]).
//!
//! The functions return None where the score is undefined (no levels, a non-finite error, a
//! zero denominator) rather than a number that would sort as if it meant something.

use crate::info::Better;
use serde::Serialize;

/// One robustness score as the tables and `metrics.csv`-like listings describe it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ScoreInfo {
    /// The key in `scores.csv`: `ce`, `rce`, `rr`, `auvc`, `mce`, `mrce`, `mrr`.
    pub key: &'static str,
    /// The column heading.
    pub name: &'static str,
    /// Which direction is an improvement.
    pub better: Better,
    /// What it is, in one sentence (docs/metrics.md gives the formulas).
    pub definition: &'static str,
}

/// Every robustness score, in the tables' column order.
pub const SCORES: [ScoreInfo; 7] = [
    ScoreInfo {
        key: "ce",
        name: "CE",
        better: Better::Lower,
        definition: "corruption error: the sum over severities of the model's main error over \
                     the reference model's sum (the reference scores 1)",
    },
    ScoreInfo {
        key: "rce",
        name: "rCE",
        better: Better::Lower,
        definition: "relative corruption error: the sum over severities of the model's rise \
                     from its clean error over the reference model's",
    },
    ScoreInfo {
        key: "rr",
        name: "RR",
        better: Better::Higher,
        definition: "relative robustness: clean error over the mean error across severities \
                     (1: fog costs nothing)",
    },
    ScoreInfo {
        key: "auvc",
        name: "AUVC",
        better: Better::Lower,
        definition: "area under the visibility curve: the error integrated over ln V by the \
                     trapezoid rule and divided by the ln V range, a mean error over the \
                     visibilities (physical scale only)",
    },
    ScoreInfo {
        key: "mce",
        name: "mCE",
        better: Better::Lower,
        definition: "mean CE over the datasets",
    },
    ScoreInfo {
        key: "mrce",
        name: "mrCE",
        better: Better::Lower,
        definition: "mean rCE over the datasets",
    },
    ScoreInfo {
        key: "mrr",
        name: "mRR",
        better: Better::Higher,
        definition: "mean RR over the datasets",
    },
];

/// The declaration of score `key`.
pub fn score_info(key: &str) -> Option<&'static ScoreInfo> {
    SCORES.iter().find(|s| s.key == key)
}

fn finite_sum(v: &[f64]) -> Option<f64> {
    (!v.is_empty() && v.iter().all(|x| x.is_finite())).then(|| v.iter().sum())
}

/// CE = Σ_s E_model(s) / Σ_s E_reference(s) over the same levels.
pub fn corruption_error(model: &[f64], reference: &[f64]) -> Option<f64> {
    if model.len() != reference.len() {
        return None;
    }
    let (m, r) = (finite_sum(model)?, finite_sum(reference)?);
    (r > 0.0).then(|| m / r)
}

/// rCE = Σ_s (E_model(s) − E_model(clean)) / Σ_s (E_ref(s) − E_ref(clean)).
pub fn relative_corruption_error(
    model: &[f64],
    model_clean: f64,
    reference: &[f64],
    reference_clean: f64,
) -> Option<f64> {
    if model.len() != reference.len() || !model_clean.is_finite() || !reference_clean.is_finite() {
        return None;
    }
    let m = finite_sum(model)? - model_clean * model.len() as f64;
    let r = finite_sum(reference)? - reference_clean * reference.len() as f64;
    (r > 0.0).then(|| m / r)
}

/// RR = E(clean) / mean_s E(s).
pub fn relative_robustness(clean: f64, foggy: &[f64]) -> Option<f64> {
    let mean = finite_sum(foggy)? / foggy.len() as f64;
    (clean.is_finite() && mean > 0.0).then(|| clean / mean)
}

/// AUVC = (1 / (ln V_max − ln V_min)) ∫ E d(ln V), the trapezoid rule over the points sorted by
/// visibility; needs two distinct visibilities.
pub fn area_under_visibility(visibility: &[f64], error: &[f64]) -> Option<f64> {
    if visibility.len() != error.len() || visibility.len() < 2 {
        return None;
    }
    let mut pts: Vec<(f64, f64)> = visibility
        .iter()
        .zip(error)
        .map(|(&v, &e)| (v.ln(), e))
        .collect();
    if pts.iter().any(|(x, e)| !x.is_finite() || !e.is_finite()) {
        return None;
    }
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let span = pts[pts.len() - 1].0 - pts[0].0;
    if span <= 0.0 {
        return None;
    }
    let area: f64 = pts
        .windows(2)
        .map(|w| (w[1].0 - w[0].0) * (w[0].1 + w[1].1) / 2.0)
        .sum();
    Some(area / span)
}

/// The mean of the values, None if any is missing (a mean over some datasets would rank a model
/// that failed on the hard one above one that did not).
pub fn mean_of(values: &[Option<f64>]) -> Option<f64> {
    let v: Option<Vec<f64>> = values.iter().copied().collect();
    let v = v?;
    finite_sum(&v).map(|s| s / v.len() as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scores_of_a_hand_made_table() {
        // Model errors 2, 4, 6 (clean 1); reference 4, 4, 8 (clean 2).
        let (m, r) = ([2.0, 4.0, 6.0], [4.0, 4.0, 8.0]);
        assert_eq!(corruption_error(&m, &r), Some(12.0 / 16.0));
        assert_eq!(corruption_error(&r, &r), Some(1.0));
        // (12 − 3) / (16 − 6) = 0.9.
        assert_eq!(relative_corruption_error(&m, 1.0, &r, 2.0), Some(0.9));
        // 1 / mean(2, 4, 6) = 0.25.
        assert_eq!(relative_robustness(1.0, &m), Some(0.25));
        assert_eq!(corruption_error(&m, &[0.0; 3]), None);
        assert_eq!(corruption_error(&m, &r[..2]), None);
        assert_eq!(corruption_error(&[f64::NAN, 1.0, 1.0], &r), None);
        assert_eq!(mean_of(&[Some(0.5), Some(1.5)]), Some(1.0));
        assert_eq!(mean_of(&[Some(0.5), None]), None);
    }

    #[test]
    fn the_visibility_area_is_a_mean_over_log_visibility() {
        // Points at V = 10, 100, 1000 (ln-spaced by ln 10) with errors 6, 2, 0: trapezoids
        // (6 + 2)/2 and (2 + 0)/2 over equal widths: mean (4 + 1)/2 = 2.5, in any order.
        let a = area_under_visibility(&[1000.0, 10.0, 100.0], &[0.0, 6.0, 2.0]).unwrap();
        assert!((a - 2.5).abs() < 1e-12, "{a}");
        // A flat curve's area is its level.
        let a = area_under_visibility(&[20.0, 500.0], &[3.0, 3.0]).unwrap();
        assert!((a - 3.0).abs() < 1e-12);
        assert_eq!(area_under_visibility(&[20.0], &[3.0]), None);
        assert_eq!(area_under_visibility(&[20.0, 20.0], &[3.0, 1.0]), None);
        assert!(score_info("mce").is_some_and(|s| s.better == Better::Lower));
        assert!(score_info("rr").is_some_and(|s| s.better == Better::Higher));
    }
}
