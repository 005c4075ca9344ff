//! Depth protocols: PixelAccurateDepth's full pipeline, and plain depth metrics from disparity.

use super::Scored;
use crate::depth::{Binning, NAMES, binned_metrics, calc_metrics, crop, fill_prediction};
use crate::error::{MetricsError, Result};
use crate::info::MetricInfo;
use crate::sample::EvalSample;

/// PixelAccurateDepth's evaluation crop: top, right, bottom, left (`Evaluator.crops['rgb_left']`).
pub const CROP: [usize; 4] = [270, 20, 20, 170];
pub const CLIP: (f32, f32) = (0.001, 28.0);
pub const BINS: usize = 14;

fn needs(s: &EvalSample, protocol: &str, what: &str) -> MetricsError {
    MetricsError::Needs {
        id: s.id.clone(),
        protocol: protocol.into(),
        what: what.into(),
    }
}

/// The prediction in metres: as given, or `f·B / d` (d = 0 → inf, as `disparity2depth`).
fn pred_depth(s: &EvalSample, protocol: &str) -> Result<Vec<f32>> {
    if s.pred_is_depth {
        return Ok(s.pred.data.clone());
    }
    let c = s.calib.as_ref().ok_or_else(|| {
        needs(
            s,
            protocol,
            "a calibration (f, B) to turn disparity into depth",
        )
    })?;
    let fb = (c.focal * c.baseline) as f32;
    let doffs = c.doffs as f32;
    Ok(s.pred
        .data
        .iter()
        .map(|&d| {
            if d + doffs == 0.0 {
                f32::INFINITY
            } else {
                fb / (d + doffs)
            }
        })
        .collect())
}

/// PixelAccurateDepth's eleven metrics; its code stores ARD, SILog and δ ×100.
pub(super) fn declared() -> Vec<MetricInfo> {
    NAMES
        .iter()
        .map(|k| {
            let m = MetricInfo::depth(k);
            if matches!(*k, "ard" | "silog") || k.starts_with("delta") {
                m.stored_percent()
            } else {
                m
            }
        })
        .collect()
}

fn metrics_row(v: [f64; 11]) -> Vec<(String, f64)> {
    NAMES
        .iter()
        .zip(v)
        .map(|(k, v)| (k.to_string(), v))
        .collect()
}

pub fn score_pixelaccurate(s: &EvalSample, binning: Option<Binning>) -> Result<Scored> {
    let name = "pixelaccurate";
    let gt = s.depth_gt.as_ref().ok_or_else(|| {
        needs(
            s,
            name,
            "metric depth ground truth (intermetric_rgb_left/*.npz)",
        )
    })?;
    let (w, h) = (s.width(), s.height());
    let mut pred = pred_depth(s, name)?;
    fill_prediction(&mut pred, w, h);
    let (pc, _, _) = crop(&pred, w, h, CROP);
    let (gc, _, _) = crop(gt, w, h, CROP);
    let (row, pixels) = match binning {
        None => match calc_metrics(&pc, &gc, CLIP) {
            Some(m) => (m.values(), m.pixels),
            None => ([f64::NAN; 11], 0),
        },
        Some(b) => {
            let (bins, mean) = binned_metrics(&pc, &gc, CLIP, BINS, b);
            (mean, bins.iter().flatten().map(|m| m.pixels).sum())
        }
    };
    Ok(Scored {
        metrics: metrics_row(row),
        valid_pixels: pixels,
        ..Default::default()
    })
}

/// Depth metrics of `f·B/(d + doffs)` for prediction and GT over valid GT, no fill, no crop,
/// clipped to [0.001, ∞).
pub fn score_depth(s: &EvalSample) -> Result<Scored> {
    let pred = pred_depth(s, "depth")?;
    let c = s
        .calib
        .as_ref()
        .ok_or_else(|| needs(s, "depth", "a calibration"))?;
    let fb = (c.focal * c.baseline) as f32;
    let doffs = c.doffs as f32;
    let gt: Vec<f32> =
        s.gt.data
            .iter()
            .map(|&d| {
                if d.is_finite() && d + doffs > 0.0 {
                    fb / (d + doffs)
                } else {
                    0.0
                }
            })
            .collect();
    let pred: Vec<f32> = pred
        .into_iter()
        .map(|z| if z.is_finite() { z } else { 0.0 })
        .collect();
    let m = calc_metrics(&pred, &gt, (0.001, f32::MAX));
    Ok(Scored {
        metrics: metrics_row(m.map_or([f64::NAN; 11], |m| m.values())),
        valid_pixels: m.map_or(0, |m| m.pixels),
        ..Default::default()
    })
}
