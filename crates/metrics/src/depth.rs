//! Depth metrics as PixelAccurateDepthBenchmark computes them (gruberto/PixelAccurateDepthBenchmark,
//! `src/metrics.py`, `src/Evaluator.py`): mask `gt > 0 & pred > 0`, both clipped to
//! [clip_min, clip_max], then RMSE, tRMSE, MAE, tMAE, RMSElog, SRD, ARD·100, SILog·100 and
//! δ1–3·100. SSIM/PSNR are not computed (skimage's `compare_ssim` is gone from current releases).

use rayon::prelude::*;

/// The metric names, in the order of [`DepthMetrics::values`].
pub const NAMES: [&str; 11] = [
    "rmse", "trmse", "mae", "tmae", "rmselog", "srd", "ard", "silog", "delta1", "delta2", "delta3",
];

/// One frame's (or one bin's) depth metrics, in metres where they have a unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DepthMetrics {
    /// Root-mean-square error.
    pub rmse: f64,
    /// RMSE with each squared error capped at 25 m² (5 m).
    pub trmse: f64,
    /// Mean absolute error.
    pub mae: f64,
    /// MAE with each error capped at 5 m.
    pub tmae: f64,
    /// RMS of the log-depth difference.
    pub rmselog: f64,
    /// Squared relative difference, mean of (o − g)²/g.
    pub srd: f64,
    /// Absolute relative difference, ×100.
    pub ard: f64,
    /// Scale-invariant log error, ×100.
    pub silog: f64,
    /// δ < 1.25, 1.25², 1.25³ inlier rates, ×100.
    pub delta: [f64; 3],
    /// Pixel pairs scored (both depths > 0).
    pub pixels: usize,
}

impl DepthMetrics {
    /// The metrics in [`NAMES`] order.
    pub fn values(&self) -> [f64; 11] {
        [
            self.rmse,
            self.trmse,
            self.mae,
            self.tmae,
            self.rmselog,
            self.srd,
            self.ard,
            self.silog,
            self.delta[0],
            self.delta[1],
            self.delta[2],
        ]
    }

    /// The inverse of [`DepthMetrics::values`], with the pixel count it leaves out.
    pub fn from_values(v: [f64; 11], pixels: usize) -> Self {
        DepthMetrics {
            rmse: v[0],
            trmse: v[1],
            mae: v[2],
            tmae: v[3],
            rmselog: v[4],
            srd: v[5],
            ard: v[6],
            silog: v[7],
            delta: [v[8], v[9], v[10]],
            pixels,
        }
    }
}

/// `calc_metrics(output, groundtruth, clip_min, clip_max)` on paired values (any order; only the
/// pairs with both > 0 count). `None` when no pair is left.
pub fn calc_metrics(pred: &[f32], gt: &[f32], clip: (f32, f32)) -> Option<DepthMetrics> {
    let pairs: Vec<(f64, f64)> = pred
        .iter()
        .zip(gt)
        .filter(|(o, g)| **g > 0.0 && **o > 0.0)
        .map(|(&o, &g)| {
            (
                f64::from(o.clamp(clip.0, clip.1)),
                f64::from(g.clamp(clip.0, clip.1)),
            )
        })
        .collect();
    if pairs.is_empty() {
        return None;
    }
    let n = pairs.len() as f64;
    let mean = |f: &dyn Fn(f64, f64) -> f64| pairs.iter().map(|&(o, g)| f(o, g)).sum::<f64>() / n;
    let mse = mean(&|o, g| (o - g) * (o - g));
    let d_mean = mean(&|o, g| o.ln() - g.ln());
    let d2_mean = mean(&|o, g| (o.ln() - g.ln()).powi(2));
    let thr = |t: f64| 100.0 * mean(&|o, g| if (o / g).max(g / o) < t { 1.0 } else { 0.0 });
    Some(DepthMetrics {
        rmse: mse.sqrt(),
        trmse: mean(&|o, g| ((o - g) * (o - g)).min(25.0)).sqrt(),
        mae: mean(&|o, g| (o - g).abs()),
        tmae: mean(&|o, g| (o - g).abs().min(5.0)),
        rmselog: d2_mean.sqrt(),
        srd: mean(&|o, g| (o - g) * (o - g) / g),
        ard: 100.0 * mean(&|o, g| (o - g).abs() / g),
        silog: 100.0 * (d2_mean - d_mean * d_mean).sqrt(),
        delta: [thr(1.25), thr(1.25 * 1.25), thr(1.25f64.powi(3))],
        pixels: pairs.len(),
    })
}

/// `Evaluator.pp_depth` for a prediction already in metres: NaN and ±inf become 0, then every
/// zero pixel takes the value of the nearest pixel with depth > 0 (scipy's
/// `NearestNDInterpolator`; ties between equidistant pixels may be broken differently).
pub fn fill_prediction(depth: &mut [f32], w: usize, h: usize) {
    depth
        .par_iter_mut()
        .filter(|v| !v.is_finite())
        .for_each(|v| *v = 0.0);
    if depth.contains(&0.0) {
        let valid: Vec<bool> = depth.iter().map(|&v| v > 0.0).collect();
        let idx = imgproc::nearest_indices(&valid, w, h);
        if let Some(idx) = idx {
            let src = depth.to_vec();
            for (i, v) in depth.iter_mut().enumerate() {
                if *v == 0.0 {
                    *v = src[idx[i] as usize];
                }
            }
        }
    }
}

/// Crops `[top, right, bottom, left]` pixels off a w×h plane.
pub fn crop(v: &[f32], w: usize, h: usize, c: [usize; 4]) -> (Vec<f32>, usize, usize) {
    let [top, right, bottom, left] = c;
    let (cw, ch) = (
        w.saturating_sub(left + right),
        h.saturating_sub(top + bottom),
    );
    let mut out = Vec::with_capacity(cw * ch);
    for y in top..top + ch {
        out.extend_from_slice(&v[y * w + left..y * w + left + cw]);
    }
    (out, cw, ch)
}

/// Which distance-binning the binned table uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Binning {
    /// The benchmark's loop: `digitize(gt) == i` for i = 0..13, i.e. bin 0 is gt < 0.001 (empty
    /// after masking) and bin i is [edge_{i−1}, edge_i); [26, 28) is never evaluated.
    Anchor,
    /// Bins [edge_i, edge_{i+1}) for i = 0..13, covering [0.001, 28).
    Corrected,
}

/// Metrics per GT-distance bin (`linspace(clip_min, clip_max, nb_bins + 1)`) and their mean over
/// the bins that could be evaluated. A bin with fewer than 7 pixels counts as NaN, as in the
/// benchmark (its `compare_ssim` raises on them and the whole row becomes NaN).
pub fn binned_metrics(
    pred: &[f32],
    gt: &[f32],
    clip: (f32, f32),
    nb_bins: usize,
    binning: Binning,
) -> (Vec<Option<DepthMetrics>>, [f64; 11]) {
    let edges: Vec<f64> = (0..=nb_bins)
        .map(|i| {
            f64::from(clip.0) + (f64::from(clip.1) - f64::from(clip.0)) * i as f64 / nb_bins as f64
        })
        .collect();
    // numpy.digitize: index i with edges[i-1] <= x < edges[i]; 0 below, len above.
    let digitize = |g: f32| -> usize { edges.partition_point(|&e| e <= f64::from(g)) };
    let wanted = |k: usize| match binning {
        Binning::Anchor => k,
        Binning::Corrected => k + 1,
    };
    let bins: Vec<Option<DepthMetrics>> = (0..nb_bins)
        .map(|k| {
            let (p, g): (Vec<f32>, Vec<f32>) = pred
                .iter()
                .zip(gt)
                .filter(|(_, g)| digitize(**g) == wanted(k))
                .map(|(&p, &g)| (p, g))
                .unzip();
            calc_metrics(&p, &g, clip).filter(|m| m.pixels >= 7 && p.len() >= 7)
        })
        .collect();
    let mut mean = [f64::NAN; 11];
    for (j, m) in mean.iter_mut().enumerate() {
        let vals: Vec<f64> = bins
            .iter()
            .flatten()
            .map(|b| b.values()[j])
            .filter(|v| !v.is_nan())
            .collect();
        if !vals.is_empty() {
            *m = vals.iter().sum::<f64>() / vals.len() as f64;
        }
    }
    (bins, mean)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metrics_by_hand() {
        // pred 2, 3 vs gt 1, 4 (plus an invalid gt and a non-positive prediction).
        let m = calc_metrics(&[2.0, 3.0, 5.0, -1.0], &[1.0, 4.0, 0.0, 2.0], (0.001, 28.0)).unwrap();
        assert_eq!(m.pixels, 2);
        assert!((m.rmse - 1.0).abs() < 1e-12);
        assert!((m.mae - 1.0).abs() < 1e-12);
        assert!((m.srd - (1.0 / 1.0 + 1.0 / 4.0) / 2.0).abs() < 1e-12);
        assert!((m.ard - 100.0 * (1.0 + 0.25) / 2.0).abs() < 1e-9);
        let d = [2f64.ln(), (0.75f64).ln()];
        let si = ((d[0] * d[0] + d[1] * d[1]) / 2.0 - ((d[0] + d[1]) / 2.0).powi(2)).sqrt() * 100.0;
        assert!((m.silog - si).abs() < 1e-9);
        // ratios 2 and 4/3: δ1 (1.25) none, δ2 (1.5625) one, δ3 (1.953) one.
        assert_eq!(m.delta, [0.0, 50.0, 50.0]);
        // Clipping happens after masking: 40 m becomes 28 m.
        let c = calc_metrics(&[40.0], &[28.0], (0.001, 28.0)).unwrap();
        assert_eq!(c.rmse, 0.0);
        // tRMSE / tMAE truncate at 5 m.
        let t = calc_metrics(&[20.0], &[5.0], (0.001, 28.0)).unwrap();
        assert_eq!((t.trmse, t.tmae, t.mae), (5.0, 5.0, 15.0));
    }

    #[test]
    fn binning_variants_differ_by_one_bin() {
        // GT at 1 m (bin [0.001, 2.0)) and at 27 m (bin [26, 28)); 10 pixels each.
        let gt: Vec<f32> = (0..20).map(|i| if i < 10 { 1.0 } else { 27.0 }).collect();
        let pred: Vec<f32> = gt.iter().map(|g| g + 1.0).collect();
        let (anchor, am) = binned_metrics(&pred, &gt, (0.001, 28.0), 14, Binning::Anchor);
        let (fixed, fm) = binned_metrics(&pred, &gt, (0.001, 28.0), 14, Binning::Corrected);
        // Anchor: bin 1 holds [0.001, 2) → the 1 m pixels; [26, 28) is never looked at.
        assert!(anchor[0].is_none() && anchor[1].is_some() && anchor.iter().flatten().count() == 1);
        assert!(fixed[0].is_some() && fixed[13].is_some() && fixed.iter().flatten().count() == 2);
        assert!((am[2] - 1.0).abs() < 1e-12);
        // Corrected: the 27 m bin is clipped to 28 → error 1 too; the mean MAE is 1.
        assert!((fm[2] - 1.0).abs() < 1e-12);
        // ARD differs: 100 at 1 m, 100/27 at 27 m.
        assert!(
            (am[6] - 100.0).abs() < 1e-9 && (fm[6] - (100.0 + 100.0 / 27.0) / 2.0).abs() < 1e-9
        );
        // Fewer than 7 pixels in a bin: NaN, as in the benchmark.
        let (few, _) = binned_metrics(&pred[..5], &gt[..5], (0.001, 28.0), 14, Binning::Corrected);
        assert!(few.iter().all(std::option::Option::is_none));
    }

    #[test]
    fn prediction_fill_and_crop() {
        let mut d = vec![f32::NAN, 2.0, f32::INFINITY, 0.0, -1.0, 3.0];
        fill_prediction(&mut d, 3, 2);
        assert_eq!(d[0], 2.0);
        assert_eq!(
            d[2], 2.0,
            "nearest of (2,0): (1,0) and (2,1) tie; the smaller column wins"
        );
        assert_eq!(d[4], -1.0, "negative depths are neither sources nor filled");
        let (c, w, h) = crop(&[1., 2., 3., 4., 5., 6., 7., 8., 9.], 3, 3, [1, 1, 0, 0]);
        assert_eq!((c, w, h), (vec![4., 5., 7., 8.], 2, 2));
    }
}
