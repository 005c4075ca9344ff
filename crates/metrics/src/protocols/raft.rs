//! princeton-vl/RAFT-Stereo `evaluate_stereo.py`: EPE is the per-image mean, averaged over
//! images; the outlier rate (only |e| > τ) is pooled over all valid
//! pixels for KITTI (τ = 3) and FlyingThings (τ = 1, |gt| < 192), and averaged per image for
//! Middlebury (τ = 2, every finite GT pixel: its nocc mask has no effect) and ETH3D (τ = 1,
//! gt < 512).
//!
//! Its KITTI printout calls the > 3 px rate "D1"; it has no 5 % term, so it is reported here as
//! `bad3`, not under the KITTI devkit's `d1` key (which names the devkit's metric in every
//! table).

use super::partial::Partial;
use super::{RaftSet, Scored};
use crate::info::MetricInfo;
use crate::pixel::accumulate;
use crate::sample::EvalSample;

fn rule(set: RaftSet) -> (f32, &'static str, fn(f32) -> bool) {
    match set {
        RaftSet::Kitti => (3.0, "bad3", |g| g > 0.0),
        RaftSet::Things => (1.0, "bad1", |g| g.abs() < 192.0),
        RaftSet::Middlebury => (2.0, "bad2", |g| g > -1000.0),
        RaftSet::Eth3d => (1.0, "bad1", |g| g < 512.0),
    }
}

/// EPE and the validator's outlier rate (`bad1`, `bad2` or `bad3` after its threshold).
pub(super) fn declared(set: RaftSet) -> Vec<MetricInfo> {
    let (tau, _, _) = rule(set);
    vec![MetricInfo::epe(""), MetricInfo::bad(tau, "")]
}

pub fn score(s: &EvalSample, set: RaftSet) -> Scored {
    let (tau, key, valid) = rule(set);
    let a = accumulate(&s.pred.data, &s.gt.data, &[tau], |_, g| {
        g.is_finite() && valid(g)
    });
    Scored {
        metrics: vec![("epe".into(), a.epe()), (key.into(), a.bad_rate(0))],
        valid_pixels: a.n as usize,
        partial: Partial::Pixels(a),
        ..Default::default()
    }
}

pub fn aggregate(scored: &[Scored], set: RaftSet) -> Vec<(String, f64)> {
    let (_, key, _) = rule(set);
    let epe = scored.iter().map(|s| s.metrics[0].1).sum::<f64>() / scored.len() as f64;
    let out = match set {
        RaftSet::Kitti | RaftSet::Things => {
            match Partial::total(scored.iter().map(|s| &s.partial)) {
                Partial::Pixels(a) => a.bad[0] / a.n,
                _ => f64::NAN,
            }
        }
        RaftSet::Middlebury | RaftSet::Eth3d => {
            scored.iter().map(|s| s.metrics[1].1).sum::<f64>() / scored.len() as f64
        }
    };
    vec![("epe".into(), epe), (key.into(), out)]
}
