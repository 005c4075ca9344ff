//! DrivingStereo as its papers report it: EPE, D1 (|e| > 3 px and > 5 %) and bad-1/2/3 over
//! the valid ground truth (0 < d < 192, 0 meaning no LiDAR return), each both ways: pooled over
//! every pixel of the set (`epe`, `d1`, `bad1`…, as the KITTI devkits count) and averaged per
//! image (`epe_img`, `d1_img`, `bad1_img`…, as OpenStereo's evaluator averages its batches of
//! one). The two differ when images have very different numbers of valid pixels, which
//! DrivingStereo's LiDAR maps do.

use super::partial::Partial;
use super::{Scored, TAUS};
use crate::info::MetricInfo;
use crate::pixel::{Accum, accumulate};
use crate::sample::EvalSample;

/// OpenStereo's `max_disp` for DrivingStereo.
pub const MAX_DISP: f32 = 192.0;

/// Pooled (no suffix) and per-image (`img`) EPE, D1 and bad-1/2/3.
pub(super) fn declared() -> Vec<MetricInfo> {
    ["", "img"]
        .iter()
        .flat_map(|r| {
            let mut m = vec![MetricInfo::epe(r), MetricInfo::d1(r)];
            m.extend(TAUS.iter().take(3).map(|&t| MetricInfo::bad(t, r)));
            m
        })
        .collect()
}

fn metrics(a: &Accum, suffix: &str) -> Vec<(String, f64)> {
    let mut m = vec![(format!("epe{suffix}"), a.epe())];
    m.push((format!("d1{suffix}"), a.d1_rate()));
    for (i, t) in TAUS.iter().enumerate().take(3) {
        m.push((format!("bad{t}{suffix}"), a.bad_rate(i)));
    }
    m
}

pub fn score(s: &EvalSample) -> Scored {
    let a = accumulate(&s.pred.data, &s.gt.data, &TAUS, |_, g| {
        g.is_finite() && g > 0.0 && g < MAX_DISP
    });
    Scored {
        metrics: metrics(&a, ""),
        valid_pixels: a.n as usize,
        partial: Partial::Pixels(a),
        ..Default::default()
    }
}

pub fn aggregate(scored: &[Scored]) -> Vec<(String, f64)> {
    let total = match Partial::total(scored.iter().map(|s| &s.partial)) {
        Partial::Pixels(a) => a,
        _ => Accum::new(TAUS.len()),
    };
    let mut out = metrics(&total, "");
    // Images without a valid pixel have no per-image score.
    let per: Vec<&Scored> = scored.iter().filter(|s| s.valid_pixels > 0).collect();
    for (k, (name, _)) in metrics(&total, "_img").into_iter().enumerate() {
        let mean = per.iter().map(|s| s.metrics[k].1).sum::<f64>() / per.len().max(1) as f64;
        out.push((name, if per.is_empty() { f64::NAN } else { mean }));
    }
    out
}
