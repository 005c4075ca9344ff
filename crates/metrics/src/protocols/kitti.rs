//! The KITTI devkits (`evaluate_scene_flow.cpp` for 2015, `evaluate_stereo.cpp` for 2012).
//!
//! Both read the submission as a uint16 PNG where 0 is invalid (here: NaN, ±inf or negative),
//! interpolate the invalid pixels by `interpolateBackground`, and score the interpolated map;
//! counts "_result" are restricted to pixels the original submission had.

use super::Scored;
use super::partial::{D1Counts, Kitti2015Counts, Partial};
use crate::info::MetricInfo;
use crate::sample::EvalSample;

/// The prediction the devkit scores (interpolated unless the MATLAB demo is emulated, which
/// uses the estimate as is, invalid = 0), and whether each original pixel was valid.
fn submission(s: &EvalSample, interpolate: bool) -> (Vec<f32>, Vec<bool>) {
    let valid: Vec<bool> = s
        .pred
        .data
        .iter()
        .map(|p| p.is_finite() && *p >= 0.0)
        .collect();
    let mut d: Vec<f32> = s
        .pred
        .data
        .iter()
        .zip(&valid)
        .map(|(p, v)| if *v { *p } else { f32::NAN })
        .collect();
    if interpolate {
        imgproc::kitti_interpolate_background(&mut d, s.pred.width, s.pred.height);
    }
    // A map with no valid pixel stays invalid; the devkit would compare against −1.
    for v in d.iter_mut().filter(|v| v.is_nan()) {
        *v = if interpolate { -1.0 } else { 0.0 };
    }
    (d, valid)
}

/// The devkit's counts on one GT map: outliers and pixels per region (over every valid GT
/// pixel and over those the submission had), and the summed |e|.
fn counts_2015(gt: &[f32], est: &[f32], orig_valid: &[bool], fg: Option<&[bool]>) -> D1Counts {
    let mut c = D1Counts::default();
    for i in 0..gt.len() {
        let g = gt[i];
        if !(g.is_finite() && g >= 0.0) {
            continue;
        }
        let e = (g - est[i]).abs();
        let bad = f64::from(u8::from(e > 3.0 && e / g.abs() > 0.05));
        let region = if fg.is_some_and(|f| f[i]) {
            &mut c.fg
        } else {
            &mut c.bg
        };
        for r in [region, &mut c.all] {
            r.err += bad;
            r.n += 1.0;
            if orig_valid[i] {
                r.err_result += bad;
                r.n_result += 1.0;
            }
        }
        c.abs_err_sum += f64::from(e);
        c.n += 1.0;
    }
    c
}

/// D1 all/bg/fg/result and EPE on occ (no suffix), the density, then the same on noc (present
/// when the samples have `disp_noc`).
pub(super) fn declared_2015() -> Vec<MetricInfo> {
    let join = |a: &str, r: &str| {
        if r.is_empty() {
            a.to_string()
        } else {
            format!("{a}_{r}")
        }
    };
    let d1 = |r: &str| {
        vec![
            MetricInfo::d1(r),
            MetricInfo::d1(&join("bg", r)),
            MetricInfo::d1(&join("fg", r)),
            MetricInfo::d1(&join("result", r)),
            MetricInfo::epe(r),
        ]
    };
    let mut m = d1("");
    m.push(MetricInfo::density(""));
    m.extend(d1("noc"));
    m
}

fn d1_metrics(c: &D1Counts, suffix: &str, has_fg: bool) -> Vec<(String, f64)> {
    let rate = |e: f64, n: f64| e / n.max(1.0);
    let nan_unless = |ok: bool, v: f64| if ok { v } else { f64::NAN };
    vec![
        (format!("d1{suffix}"), rate(c.all.err, c.all.n)),
        (
            format!("d1_bg{suffix}"),
            nan_unless(has_fg, rate(c.bg.err, c.bg.n)),
        ),
        (
            format!("d1_fg{suffix}"),
            nan_unless(has_fg, rate(c.fg.err, c.fg.n)),
        ),
        (
            format!("d1_result{suffix}"),
            rate(c.all.err_result, c.all.n_result),
        ),
        (format!("epe{suffix}"), c.abs_err_sum / c.n),
    ]
}

/// The share of valid GT pixels the submission itself had (before interpolation).
fn density(c: &D1Counts) -> f64 {
    c.all.n_result / c.all.n.max(1.0)
}

fn metrics_2015(k: &Kitti2015Counts) -> Vec<(String, f64)> {
    let mut m = d1_metrics(&k.occ, "", k.has_fg);
    m.push(("density".into(), density(&k.occ)));
    if let Some(n) = &k.noc {
        m.extend(d1_metrics(n, "_noc", k.has_fg));
    }
    m
}

pub fn score_2015(s: &EvalSample, interpolate: bool) -> Scored {
    let (est, orig) = submission(s, interpolate);
    let fg = s.foreground.as_deref();
    let counts = Kitti2015Counts {
        occ: counts_2015(&s.gt.data, &est, &orig, fg),
        noc: s
            .gt_noc
            .as_ref()
            .map(|n| counts_2015(&n.data, &est, &orig, fg)),
        has_fg: fg.is_some(),
    };
    Scored {
        metrics: metrics_2015(&counts),
        valid_pixels: counts.occ.all.n as usize,
        partial: Partial::Kitti2015(counts),
        ..Default::default()
    }
}

/// Counts pooled over all images, then divided once (the devkit's accumulators).
pub fn aggregate_2015(scored: &[Scored]) -> Vec<(String, f64)> {
    match Partial::total(scored.iter().map(|s| &s.partial)) {
        Partial::Kitti2015(k) => metrics_2015(&k),
        _ => vec![],
    }
}

/// Out-Noc and Out-All at 1–5 px, Avg and density, on noc then all.
pub(super) fn declared_2012() -> Vec<MetricInfo> {
    ["noc", "all"]
        .iter()
        .flat_map(|r| {
            let mut m: Vec<MetricInfo> = (1..=5).map(|t| MetricInfo::bad(t as f32, r)).collect();
            m.extend([MetricInfo::epe(r), MetricInfo::density(r)]);
            m
        })
        .collect()
}

/// Out (|e| > τ, τ = 1…5) and Avg (mean |e|) on one GT map, plus density, per image.
fn metrics_2012(gt: &[f32], est: &[f32], orig: &[bool], suffix: &str) -> Vec<(String, f64)> {
    let (mut n, mut n_res, mut sum) = (0f64, 0f64, 0f64);
    let mut out = [0f64; 5];
    for i in 0..gt.len() {
        let g = gt[i];
        if !(g.is_finite() && g >= 0.0) {
            continue;
        }
        let e = (g - est[i]).abs();
        for (k, o) in out.iter_mut().enumerate() {
            if e > (k + 1) as f32 {
                *o += 1.0;
            }
        }
        n += 1.0;
        sum += f64::from(e);
        if orig[i] {
            n_res += 1.0;
        }
    }
    let mut m: Vec<(String, f64)> = out
        .iter()
        .enumerate()
        .map(|(k, o)| (format!("bad{}_{suffix}", k + 1), o / n.max(1.0)))
        .collect();
    m.push((format!("epe_{suffix}"), sum / n.max(1.0)));
    m.push((format!("density_{suffix}"), n_res / n.max(1.0)));
    m
}

pub fn score_2012(s: &EvalSample) -> Scored {
    let (est, orig) = submission(s, true);
    let mut metrics = Vec::new();
    if let Some(noc) = &s.gt_noc {
        metrics.extend(metrics_2012(&noc.data, &est, &orig, "noc"));
    } else {
        // Without disp_noc the Noc columns are not defined.
        for k in 1..=5 {
            metrics.push((format!("bad{k}_noc"), f64::NAN));
        }
        metrics.push(("epe_noc".into(), f64::NAN));
        metrics.push(("density_noc".into(), f64::NAN));
    }
    metrics.extend(metrics_2012(&s.gt.data, &est, &orig, "all"));
    Scored {
        metrics,
        valid_pixels: s
            .gt
            .data
            .iter()
            .filter(|g| g.is_finite() && **g >= 0.0)
            .count(),
        ..Default::default()
    }
}
