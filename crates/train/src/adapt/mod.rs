//! Adaptation without ground truth (`fogbench adapt`): the self-supervised losses a network is
//! fine-tuned with on a user's own stereo pairs, written on tensors so that every network's
//! [`Task`](crate::Task) computes them the same way from its own disparities.
//!
//! - photometric reconstruction of the left view from the right one warped by the predicted
//!   disparity, `α·(1 − SSIM)/2 + (1 − α)·|I − Î|` with α = 0.85 (Monodepth), masked where the
//!   warp leaves the image and where a left-right check finds the pixel occluded;
//! - edge-aware smoothness of the mean-normalised disparity (Monodepth2);
//! - pseudo-labels from a classical matcher where it is confident (the batch's `disp`/`valid`,
//!   filled by [`PseudoLabeler`] when the pool is loaded: ground truth is never read);
//! - fog consistency: the disparity of the fogged pair against the clean pair's, detached;
//! - an anchor: the disparity of the frozen source network on the clean pair.
//!
//! Every term is weighted by a key of [`AdaptConfig`]; a weight of 0 leaves its term out.

use burn::prelude::*;
use burn::tensor::Int;
use burn::tensor::module::avg_pool2d;
use burn::tensor::ops::{AvgPoolOptions, PadMode};
use serde::{Deserialize, Serialize};

mod step;
pub use step::{AdaptPasses, adapt_step, prepare_adaptation};

/// The weights and settings of the adaptation losses (`[adapt]` in a config).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AdaptConfig {
    /// Weight of the photometric reconstruction (default 1).
    pub photometric: f64,
    /// SSIM's share α of the photometric error (default 0.85, Monodepth's).
    pub ssim_alpha: f64,
    /// Weight of the edge-aware smoothness of `d / mean(d)` (default 0.01).
    pub smoothness: f64,
    /// Weight of the L1 to the confident pseudo-labels, per pixel (default 0.05).
    pub pseudo: f64,
    /// Weight of the L1 between the fogged pair's disparity and the clean pair's (default 0.1;
    /// needs a `[fog]` table).
    pub fog: f64,
    /// Weight of the L1 to the frozen source network's disparity on the clean pair (default
    /// 0.02).
    pub anchor: f64,
    /// Mask occlusions by a left-right check (a second, detached pass on the mirrored pair).
    pub lr_check: bool,
    /// Largest left-right disagreement in pixels a pixel keeps (default 1).
    pub lr_threshold: f64,
    /// Weight γ of the sequence: iteration i of N counts γ^(N−1−i) (default 0.9).
    pub gamma: f64,
    /// The matcher whose confident disparities are the pseudo-labels (a `--model` spec,
    /// default `sgm`, whose uniqueness and left-right checks mark the unconfident pixels).
    pub pseudo_model: String,
}

impl Default for AdaptConfig {
    fn default() -> Self {
        AdaptConfig {
            photometric: 1.0,
            ssim_alpha: 0.85,
            smoothness: 0.01,
            pseudo: 0.05,
            fog: 0.1,
            anchor: 0.02,
            lr_check: true,
            lr_threshold: 1.0,
            gamma: 0.9,
            pseudo_model: "sgm".into(),
        }
    }
}

impl AdaptConfig {
    /// The names of the terms, as `log.csv` columns.
    pub const COLUMNS: [&'static str; 6] = [
        "photometric",
        "smoothness",
        "pseudo",
        "fog_consistency",
        "anchor",
        "occluded",
    ];

    /// Weights must be finite and non-negative, α in [0, 1], γ in (0, 1].
    pub fn check(&self) -> Result<(), String> {
        let weights = [
            ("photometric", self.photometric),
            ("smoothness", self.smoothness),
            ("pseudo", self.pseudo),
            ("fog", self.fog),
            ("anchor", self.anchor),
            ("lr_threshold", self.lr_threshold),
        ];
        for (k, w) in weights {
            if !(w.is_finite() && w >= 0.0) {
                return Err(format!("adapt.{k} = {w}: a finite weight ≥ 0"));
            }
        }
        if !(0.0..=1.0).contains(&self.ssim_alpha) {
            return Err(format!("adapt.ssim_alpha = {}: in [0, 1]", self.ssim_alpha));
        }
        if !(self.gamma > 0.0 && self.gamma <= 1.0) {
            return Err(format!("adapt.gamma = {}: in (0, 1]", self.gamma));
        }
        if self.photometric + self.pseudo + self.fog + self.anchor == 0.0 {
            return Err("adapt: every data term has weight 0; nothing would be learnt".into());
        }
        Ok(())
    }
}

/// Confident disparities of a pair from a classical matcher: finite where confident, NaN or
/// infinite elsewhere. Implemented outside this crate (the registry wraps any matcher), so the
/// loop names no model.
pub trait PseudoLabeler: Send + Sync {
    /// What labels (its spec and parameters): part of the run's config hash.
    fn identity(&self) -> String;
    /// The left view's confident disparity, the size of `left`.
    fn label(
        &self,
        left: &stereo_io::Image,
        right: &stereo_io::Image,
    ) -> Result<stereo_io::DisparityMap, Box<dyn std::error::Error + Send + Sync>>;
}

/// The right view sampled at `x − d(x)` along each row, linearly (differentiable with respect
/// to `disp`), and where the sample falls inside the image.
/// `right: [B, C, H, W]`, `disp: [B, 1, H, W]` → `([B, C, H, W], [B, 1, H, W] of 0/1)`.
pub fn warp_right_to_left(right: Tensor<4>, disp: Tensor<4>) -> (Tensor<4>, Tensor<4>) {
    let [b, c, h, w] = right.dims();
    let device = right.device();
    let xs = Tensor::<1, Int>::arange(0..w as i64, &device)
        .float()
        .reshape([1, 1, 1, w]);
    let pos = xs.expand([b, 1, h, w]) - disp; // [B,1,H,W]
    let x0 = pos.clone().detach().floor();
    let frac = (pos.clone() - x0.clone()).expand([b, c, h, w]);
    let i0 = x0.int();
    let last = w as i64 - 1;
    let idx0 = i0.clone().clamp(0, last).expand([b, c, h, w]);
    let idx1 = i0.add_scalar(1).clamp(0, last).expand([b, c, h, w]);
    let v0 = right.clone().gather(3, idx0);
    let v1 = right.gather(3, idx1);
    let warped = v0.clone() + (v1 - v0) * frac;
    let p = pos.detach();
    let inside = p
        .clone()
        .greater_equal_elem(0.0)
        .bool_and(p.lower_equal_elem(last as f64))
        .float();
    (warped, inside)
}

/// 3×3 mean with reflected borders, as Monodepth's SSIM takes it.
fn mean3(x: Tensor<4>) -> Tensor<4> {
    avg_pool2d(
        x.pad((1, 1, 1, 1), PadMode::Reflect),
        AvgPoolOptions::new([3, 3]).with_stride([1, 1]),
    )
}

/// `(1 − SSIM(a, b)) / 2` per pixel and channel over 3×3 windows, in [0, 1].
/// `a, b: [B, C, H, W]` in [0, 1] → `[B, C, H, W]`.
pub fn dssim(a: Tensor<4>, b: Tensor<4>) -> Tensor<4> {
    const C1: f64 = 0.01 * 0.01;
    const C2: f64 = 0.03 * 0.03;
    let mu_a = mean3(a.clone());
    let mu_b = mean3(b.clone());
    let var_a = mean3(a.clone() * a.clone()) - mu_a.clone() * mu_a.clone();
    let var_b = mean3(b.clone() * b.clone()) - mu_b.clone() * mu_b.clone();
    let cov = mean3(a * b) - mu_a.clone() * mu_b.clone();
    let num = (mu_a.clone() * mu_b.clone() * 2.0 + C1) * (cov * 2.0 + C2);
    let den = (mu_a.clone() * mu_a + mu_b.clone() * mu_b + C1) * (var_a + var_b + C2);
    ((num / den).neg() + 1.0).div_scalar(2.0).clamp(0.0, 1.0)
}

/// Monodepth's photometric error per pixel, averaged over channels.
/// `a, b: [B, C, H, W]` in [0, 1] → `[B, 1, H, W]`.
pub fn photometric_error(a: Tensor<4>, b: Tensor<4>, alpha: f64) -> Tensor<4> {
    let l1 = (a.clone() - b.clone()).abs().mean_dim(1);
    let s = dssim(a, b).mean_dim(1);
    s * alpha + l1 * (1.0 - alpha)
}

/// 1 where the left disparity and the right view's, read back at `x − d(x)`, agree within
/// `threshold` pixels. `left, right: [B, 1, H, W]` (the right view's disparity in its own
/// frame) → `[B, 1, H, W]` of 0/1, detached.
pub fn left_right_consistent(left: Tensor<4>, right: Tensor<4>, threshold: f64) -> Tensor<4> {
    let left = left.detach();
    let (back, inside) = warp_right_to_left(right.detach(), left.clone());
    (left - back)
        .abs()
        .lower_equal_elem(threshold)
        .float()
        .mul(inside)
}

/// `Σ x·m / max(Σ m, 1)`: the mean of `x` over the pixels `m` keeps. `x, m: [B, 1, H, W]`.
pub fn masked_mean(x: Tensor<4>, mask: Tensor<4>) -> Tensor<1> {
    let n = mask.clone().sum().clamp_min(1.0);
    (x * mask).sum() / n
}

/// Edge-aware smoothness of `disp / mean(disp)` (Monodepth2): first differences along x and y,
/// each weighted by `exp(−|∂I|)` of the image's channel mean.
/// `disp: [B, 1, H, W]`, `image: [B, C, H, W]` in [0, 1] → `[1]`.
pub fn edge_aware_smoothness(disp: Tensor<4>, image: Tensor<4>) -> Tensor<1> {
    let [_, _, h, w] = disp.dims();
    let mean = disp.clone().mean_dim(2).mean_dim(3).clamp_min(1e-3);
    let d = disp.clone() / mean.expand(disp.dims());
    let gray = image.mean_dim(1);
    let dx = |t: Tensor<4>| t.clone().narrow(3, 1, w - 1) - t.narrow(3, 0, w - 1);
    let dy = |t: Tensor<4>| t.clone().narrow(2, 1, h - 1) - t.narrow(2, 0, h - 1);
    let wx = dx(gray.clone()).abs().neg().exp();
    let wy = dy(gray).abs().neg().exp();
    (dx(d.clone()).abs() * wx).mean() + (dy(d).abs() * wy).mean()
}

/// What one adaptation step's losses are computed from; every disparity `[B, 1, H, W]` in
/// pixels at the batch's size.
pub struct AdaptInputs {
    /// The clean left and right views, `[B, 3, H, W]` in 0–255.
    pub left: Tensor<4>,
    /// See `left`.
    pub right: Tensor<4>,
    /// The network's disparities on the clean pair, one per iteration (the last is its answer).
    pub clean: Vec<Tensor<4>>,
    /// The right view's disparity from the mirrored pair, for the left-right check.
    pub right_disp: Option<Tensor<4>>,
    /// The network's disparities on the fogged pair, for fog consistency.
    pub fog: Option<Vec<Tensor<4>>>,
    /// The frozen source network's disparity on the clean pair, for the anchor.
    pub source: Option<Tensor<4>>,
    /// Pseudo-labels and where they are confident, `[B, 1, H, W]` each.
    pub pseudo: Option<(Tensor<4>, Tensor<4>)>,
}

/// The adaptation terms (before their weights, `None` where a term is off) and the weighted
/// total that is back-propagated.
pub struct AdaptTerms {
    /// In the order of [`AdaptConfig::COLUMNS`]; `occluded` is the share of pixels the masks
    /// removed from the photometric term.
    pub values: Vec<(&'static str, Option<f32>)>,
    /// Σ weight·term, `[1]`.
    pub total: Tensor<1>,
}

/// Σᵢ γ^(N−1−i)·f(predᵢ) over a sequence of predictions.
fn sequence(preds: &[Tensor<4>], gamma: f64, f: &dyn Fn(Tensor<4>) -> Tensor<1>) -> Tensor<1> {
    let n = preds.len();
    let mut total: Option<Tensor<1>> = None;
    for (i, p) in preds.iter().enumerate() {
        let t = f(p.clone()).mul_scalar(gamma.powi((n - 1 - i) as i32));
        total = Some(match total {
            Some(s) => s + t,
            None => t,
        });
    }
    total.expect("at least one prediction")
}

/// The adaptation losses of one batch.
pub fn adapt_losses(cfg: &AdaptConfig, x: &AdaptInputs) -> AdaptTerms {
    let device = x.left.device();
    let left = x.left.clone().div_scalar(255.0);
    let right = x.right.clone().div_scalar(255.0);
    let last = x.clean.last().expect("a prediction").clone();
    let mut total = Tensor::<1>::zeros([1], &device);
    let mut values: Vec<(&'static str, Option<f32>)> =
        AdaptConfig::COLUMNS.iter().map(|c| (*c, None)).collect();

    if cfg.photometric > 0.0 {
        let occlusion = match (&x.right_disp, cfg.lr_check) {
            (Some(r), true) => Some(left_right_consistent(
                last.clone(),
                r.clone(),
                cfg.lr_threshold,
            )),
            _ => None,
        };
        let mut kept = None;
        let term = sequence(&x.clean, cfg.gamma, &|d| {
            let (warped, inside) = warp_right_to_left(right.clone(), d);
            let mask = match &occlusion {
                Some(m) => inside * m.clone(),
                None => inside,
            };
            let err = photometric_error(left.clone(), warped, cfg.ssim_alpha);
            masked_mean(err, mask)
        });
        if let Some(m) = &occlusion {
            let (_, inside) = warp_right_to_left(right.clone(), last.clone().detach());
            kept = Some((inside * m.clone()).mean());
        }
        values[0].1 = Some(term.clone().into_scalar());
        if let Some(k) = kept {
            values[5].1 = Some(1.0 - k.into_scalar::<f32>());
        }
        total = total + term.mul_scalar(cfg.photometric);
    }
    if cfg.smoothness > 0.0 {
        let term = edge_aware_smoothness(last.clone(), left.clone());
        values[1].1 = Some(term.clone().into_scalar());
        total = total + term.mul_scalar(cfg.smoothness);
    }
    if let (true, Some((labels, valid))) = (cfg.pseudo > 0.0, &x.pseudo) {
        let term = sequence(&x.clean, cfg.gamma, &|d| {
            masked_mean((d - labels.clone()).abs(), valid.clone())
        });
        values[2].1 = Some(term.clone().into_scalar());
        total = total + term.mul_scalar(cfg.pseudo);
    }
    if let (true, Some(fog)) = (cfg.fog > 0.0, &x.fog) {
        let target = last.clone().detach();
        let term = sequence(fog, cfg.gamma, &|d| (d - target.clone()).abs().mean());
        values[3].1 = Some(term.clone().into_scalar());
        total = total + term.mul_scalar(cfg.fog);
    }
    if let (true, Some(src)) = (cfg.anchor > 0.0, &x.source) {
        let term = (last - src.clone().detach()).abs().mean();
        values[4].1 = Some(term.clone().into_scalar());
        total = total + term.mul_scalar(cfg.anchor);
    }
    AdaptTerms { values, total }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t4(v: Vec<f32>, s: [usize; 4]) -> Tensor<4> {
        Tensor::from_data(TensorData::new(v, s), &Device::flex())
    }

    fn host(t: Tensor<4>) -> Vec<f32> {
        t.into_data().try_to_vec::<f32>().unwrap()
    }

    #[test]
    fn warping_by_the_true_disparity_rebuilds_the_left_view() {
        // One row: right = [0, 10, 20, 30, 40]; left(x) = right(x − 1.5) where inside.
        let right = t4(vec![0.0, 10.0, 20.0, 30.0, 40.0], [1, 1, 1, 5]);
        let disp = t4(vec![1.5; 5], [1, 1, 1, 5]);
        let (w, inside) = warp_right_to_left(right, disp);
        let w = host(w);
        // x = 2 → 0.5 → 5; x = 3 → 15; x = 4 → 25; x = 0, 1 fall outside.
        assert_eq!(host(inside), vec![0.0, 0.0, 1.0, 1.0, 1.0]);
        for (got, want) in w[2..].iter().zip([5.0, 15.0, 25.0]) {
            assert!((got - want).abs() < 1e-5, "{got} vs {want}");
        }
    }

    #[test]
    fn the_warp_is_differentiable_in_the_disparity() {
        // d/dd of right(x − d) = −slope: the row rises by 10 per pixel, so −10 at every
        // interior pixel.
        let dev = Device::flex().autodiff();
        let right = Tensor::<4>::from_data(
            TensorData::new(vec![0.0f32, 10.0, 20.0, 30.0, 40.0], [1, 1, 1, 5]),
            &dev,
        );
        let disp = Tensor::<4>::from_data(TensorData::new(vec![1.25f32; 5], [1, 1, 1, 5]), &dev)
            .require_grad();
        let (w, inside) = warp_right_to_left(right, disp.clone());
        let g = (w * inside).sum().backward();
        let grad = host(disp.grad(&g).unwrap());
        assert_eq!(grad[..2], [0.0, 0.0]);
        for v in &grad[2..] {
            assert!((v + 10.0).abs() < 1e-4, "{grad:?}");
        }
    }

    #[test]
    fn dssim_is_zero_for_equal_images_and_grows_with_difference() {
        let a: Vec<f32> = (0..48).map(|i| ((i * 7) % 11) as f32 / 11.0).collect();
        let b: Vec<f32> = a.iter().map(|v| 1.0 - v).collect();
        let same = host(dssim(
            t4(a.clone(), [1, 1, 6, 8]),
            t4(a.clone(), [1, 1, 6, 8]),
        ));
        assert!(same.iter().all(|v| v.abs() < 1e-5), "{same:?}");
        let inv = host(dssim(t4(a, [1, 1, 6, 8]), t4(b, [1, 1, 6, 8])));
        // An inverted texture is anti-correlated: SSIM < 0, so (1 − SSIM)/2 > 1/2.
        let mean = inv.iter().sum::<f32>() / inv.len() as f32;
        assert!(mean > 0.5 && mean <= 1.0, "{mean}");
    }

    #[test]
    fn left_right_check_keeps_consistent_pixels_and_drops_others() {
        // Constant disparity 1 in both views: consistent wherever x − 1 is inside.
        let l = t4(vec![1.0; 4], [1, 1, 1, 4]);
        let r = t4(vec![1.0; 4], [1, 1, 1, 4]);
        assert_eq!(
            host(left_right_consistent(l.clone(), r, 0.5)),
            vec![0.0, 1.0, 1.0, 1.0]
        );
        // The right view says 3 at x = 1 and 2: left pixels 2 and 3 (which read there) fail.
        let r = t4(vec![1.0, 3.0, 3.0, 1.0], [1, 1, 1, 4]);
        assert_eq!(
            host(left_right_consistent(l, r, 0.5)),
            vec![0.0, 1.0, 0.0, 0.0]
        );
    }

    #[test]
    fn smoothness_ignores_scale_and_edges_of_the_image() {
        let img = t4(vec![0.5; 12], [1, 1, 3, 4]);
        let flat = t4(vec![7.0; 12], [1, 1, 3, 4]);
        assert!(
            edge_aware_smoothness(flat, img.clone())
                .into_scalar::<f32>()
                .abs()
                < 1e-6
        );
        // A ramp 1, 2, 3, 4 along x, mean 2.5: |Δ(d/mean)| = 0.4 on 9 of 9 x-differences, no
        // y-difference; weight exp(0) = 1 on a flat image.
        let ramp: Vec<f32> = (0..12).map(|i| (i % 4 + 1) as f32).collect();
        let s = edge_aware_smoothness(t4(ramp.clone(), [1, 1, 3, 4]), img).into_scalar::<f32>();
        assert!((s - 0.4).abs() < 1e-5, "{s}");
        let doubled: Vec<f32> = ramp.iter().map(|v| 2.0 * v).collect();
        let img = t4(vec![0.5; 12], [1, 1, 3, 4]);
        let s2 = edge_aware_smoothness(t4(doubled, [1, 1, 3, 4]), img).into_scalar::<f32>();
        assert!((s - s2).abs() < 1e-6, "scale-free: {s} vs {s2}");
    }

    #[test]
    fn the_photometric_term_is_lowest_at_the_true_disparity() {
        // A textured row pair with true disparity 2: the loss at 2 beats 1 and 3.
        let (h, w) = (8, 24);
        let tex = |x: f32, y: f32| 127.0 + 100.0 * ((0.9 * x).sin() * (0.5 * y + 0.3 * x).cos());
        let mut l = Vec::new();
        let mut r = Vec::new();
        for c in 0..3 {
            for y in 0..h {
                for x in 0..w {
                    let (xf, yf) = (x as f32, y as f32 + c as f32);
                    l.push(tex(xf - 2.0, yf));
                    r.push(tex(xf, yf));
                }
            }
        }
        let cfg = AdaptConfig {
            smoothness: 0.0,
            lr_check: false,
            ..AdaptConfig::default()
        };
        let loss = |d: f32| {
            let x = AdaptInputs {
                left: t4(l.clone(), [1, 3, h, w]),
                right: t4(r.clone(), [1, 3, h, w]),
                clean: vec![t4(vec![d; h * w], [1, 1, h, w])],
                right_disp: None,
                fog: None,
                source: None,
                pseudo: None,
            };
            adapt_losses(&cfg, &x).total.into_scalar::<f32>()
        };
        let (a, b, c) = (loss(1.0), loss(2.0), loss(3.0));
        // Not 0 at the truth: SSIM windows at the first valid columns reach the two columns
        // the warp leaves (clamped values).
        assert!(b < 0.02 && 10.0 * b < a && 10.0 * b < c, "{a} {b} {c}");
    }

    #[test]
    fn configs_out_of_range_are_refused() {
        assert!(AdaptConfig::default().check().is_ok());
        let bad = |c: AdaptConfig| c.check().unwrap_err();
        assert!(
            bad(AdaptConfig {
                pseudo: -1.0,
                ..Default::default()
            })
            .contains("adapt.pseudo")
        );
        assert!(
            bad(AdaptConfig {
                gamma: 0.0,
                ..Default::default()
            })
            .contains("gamma")
        );
        assert!(
            bad(AdaptConfig {
                photometric: 0.0,
                pseudo: 0.0,
                fog: 0.0,
                anchor: 0.0,
                ..Default::default()
            })
            .contains("nothing")
        );
    }
}
