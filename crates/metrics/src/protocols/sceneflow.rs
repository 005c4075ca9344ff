//! Pooled disparity metrics (SceneFlow protocol and `all`), and the first author's DSSMD code.

use super::partial::{DssmdCounts, Partial};
use super::{Scored, TAUS};
use crate::info::MetricInfo;
use crate::pixel::{Accum, accumulate, scored};
use crate::sample::EvalSample;

/// What [`pooled_metrics`] reports.
pub(super) fn pooled_declared() -> Vec<MetricInfo> {
    let mut m = vec![MetricInfo::epe("")];
    m.extend(TAUS.iter().map(|&t| MetricInfo::bad(t, "")));
    m.extend([MetricInfo::d1(""), MetricInfo::rms("")]);
    m
}

fn pooled_metrics(a: &Accum) -> Vec<(String, f64)> {
    let mut m = vec![("epe".to_string(), a.epe())];
    for (i, t) in TAUS.iter().enumerate() {
        m.push((format!("bad{t}"), a.bad_rate(i)));
    }
    m.push(("d1".into(), a.d1_rate()));
    m.push(("rms".into(), a.rms()));
    m
}

/// EPE, bad-1…5, D1 and RMS over the GT pixels `keep` accepts.
pub fn score_pooled(s: &EvalSample, keep: impl Fn(f32) -> bool + Sync) -> Scored {
    let a = accumulate(&s.pred.data, &s.gt.data, &TAUS, |_, g| {
        g.is_finite() && keep(g)
    });
    Scored {
        metrics: pooled_metrics(&a),
        valid_pixels: a.n as usize,
        partial: Partial::Pixels(a),
        ..Default::default()
    }
}

pub fn aggregate_pooled(scored: &[Scored]) -> Vec<(String, f64)> {
    match Partial::total(scored.iter().map(|s| &s.partial)) {
        Partial::Pixels(total) => pooled_metrics(&total),
        _ => pooled_metrics(&Accum::new(TAUS.len())),
    }
}

/// What [`score_dssmd`] and [`aggregate_dssmd`] report.
pub(super) fn dssmd_declared() -> Vec<MetricInfo> {
    vec![
        MetricInfo::epe(""),
        MetricInfo::p1(""),
        MetricInfo::p1("value"),
        MetricInfo::d1(""),
    ]
}

/// The DSSMD validation metrics on one image, as partial sums:
/// `Disparity_EPE_Loss` (0 < gt < max_disp), `P1_metric` (|e| > 1 over all pixels, invalid GT
/// read as 0), `P1_Value` and `D1_metric` (over gt > 0).
pub fn score_dssmd(s: &EvalSample, max_disp: f32) -> Scored {
    let (mut epe_sum, mut epe_n) = (0f64, 0f64);
    let (mut p1_all, mut all) = (0f64, 0f64);
    let (mut p1v, mut d1, mut n_gt) = (0f64, 0f64, 0f64);
    for (&p, &g) in s.pred.data.iter().zip(&s.gt.data) {
        let p = scored(p);
        let g = if g.is_finite() { g } else { 0.0 };
        let e = (p - g).abs();
        all += 1.0;
        if e > 1.0 {
            p1_all += 1.0;
        }
        if g > 0.0 {
            n_gt += 1.0;
            if e > 1.0 {
                p1v += 1.0;
            }
            if e > 3.0 && e / g.abs() > 0.05 {
                d1 += 1.0;
            }
            if g < max_disp {
                epe_sum += f64::from(e);
                epe_n += 1.0;
            }
        }
    }
    const EPS: f64 = 1e-6;
    Scored {
        metrics: vec![
            ("epe".into(), epe_sum / (epe_n + EPS)),
            ("p1".into(), p1_all / all),
            ("p1_value".into(), p1v / (n_gt + EPS)),
            ("d1".into(), d1 / (n_gt + EPS)),
        ],
        partial: Partial::Dssmd(DssmdCounts {
            epe_sum,
            epe_n,
            p1_all,
            all,
            p1_valid: p1v,
            d1,
            n_gt,
        }),
        valid_pixels: epe_n as usize,
        ..Default::default()
    }
}

/// Batches of `batch` images in id order, each pooled as the author's code pools a batch, then
/// averaged with the batch sizes as weights (their `AverageMeter`).
pub fn aggregate_dssmd(scored: &[Scored], batch: usize) -> Vec<(String, f64)> {
    const EPS: f64 = 1e-6;
    let mut acc = [0f64; 4];
    let mut weight = 0f64;
    for chunk in scored.chunks(batch) {
        let Partial::Dssmd(c) = Partial::total(chunk.iter().map(|s| &s.partial)) else {
            continue;
        };
        let vals = [
            c.epe_sum / (c.epe_n + EPS),
            c.p1_all / c.all,
            c.p1_valid / (c.n_gt + EPS),
            c.d1 / (c.n_gt + EPS),
        ];
        for (a, v) in acc.iter_mut().zip(vals) {
            *a += v * chunk.len() as f64;
        }
        weight += chunk.len() as f64;
    }
    ["epe", "p1", "p1_value", "d1"]
        .iter()
        .zip(acc)
        .map(|(k, a)| (k.to_string(), a / weight))
        .collect()
}
