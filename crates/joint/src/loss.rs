//! SDNet's (and SSMDNet's) loss as the DSSMD code's `BMVC2018_Loss` computes it: smooth-L1 disparity at each
//! scale (weights 0.6, 0.8, 1, 1 from 1/8 to 1/1) against the ground truth subsampled to that
//! scale (nearest, as `F.interpolate` does) and divided by it, over the supervised pixels; L1 on
//! the transmission and on the airlight; and L1 between the input and its re-hazing
//! `t·J + (1 − t)·A` (clamped to 0…1) from the estimates and the clean view. All terms weigh 1
//! by default; the DSSMD trainer weighs the disparity term 2 (`disparity = 2.0`).

use crate::model::{JointOutput, SCALES};
use burn::prelude::*;
use burn::tensor::Slice;
use serde::{Deserialize, Serialize};

/// `[loss]` of a joint network's training config.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LossConfig {
    /// Weights of the disparity scales 1/8, 1/4, 1/2, 1/1.
    #[serde(default = "default_scales")]
    pub scales: [f32; 4],
    /// Weight of the disparity term, the scales' weighted sum (the DSSMD trainer: 2).
    #[serde(default = "one")]
    pub disparity: f32,
    /// Weight of the L1 transmission term.
    #[serde(default = "one")]
    pub transmission: f32,
    /// Weight of the L1 airlight term.
    #[serde(default = "one")]
    pub airlight: f32,
    /// Weight of the L1 term between the foggy view and its re-hazing.
    #[serde(default = "one")]
    pub rehaze: f32,
    /// Ground truth at or above this is not supervised (the DSSMD code: 192).
    #[serde(default = "default_max_disp")]
    pub max_disp: f32,
}

fn default_scales() -> [f32; 4] {
    [0.6, 0.8, 1.0, 1.0]
}
fn one() -> f32 {
    1.0
}
fn default_max_disp() -> f32 {
    192.0
}

impl Default for LossConfig {
    fn default() -> Self {
        LossConfig {
            scales: default_scales(),
            disparity: 1.0,
            transmission: 1.0,
            airlight: 1.0,
            rehaze: 1.0,
            max_disp: default_max_disp(),
        }
    }
}

/// The ground truth of a batch.
#[derive(Clone, Debug)]
pub(crate) struct Targets {
    /// `[B, 1, H, W]` left disparity (pixels) and its 0/1 supervision mask.
    pub disp: Tensor<4>,
    pub valid: Tensor<4>,
    /// `[B, 1, H, W]` left transmission.
    pub transmission: Tensor<4>,
    /// `[B, 3]` airlight.
    pub airlight: Tensor<2>,
    /// `[B, 3, H, W]` clean and foggy left views, 0…1.
    pub clean: Tensor<4>,
    pub foggy: Tensor<4>,
}

/// The weighted terms and their sum.
#[derive(Clone, Debug)]
pub(crate) struct Loss {
    pub total: Tensor<1>,
    pub disparity: Tensor<1>,
    pub transmission: Tensor<1>,
    pub airlight: Tensor<1>,
    pub rehaze: Tensor<1>,
}

/// Smooth-L1 (β = 1) averaged over the pixels where `mask` is 1.
pub fn masked_smooth_l1(pred: Tensor<4>, gt: Tensor<4>, mask: Tensor<4>) -> Tensor<1> {
    let a = (pred - gt).abs();
    let q = a.clone().clamp_max(1.0);
    let l = q.clone() * q.clone() * 0.5 + (a - q);
    (l * mask.clone()).sum() / mask.sum().clamp_min(1.0)
}

/// Every `s`-th pixel from the first (nearest downsampling by an integer factor).
pub fn subsample(x: Tensor<4>, s: usize) -> Tensor<4> {
    if s == 1 {
        return x;
    }
    let all = Slice::new(0, None, 1);
    let step = Slice::new(0, None, s as isize);
    x.slice([all, all, step, step])
}

pub(crate) fn loss(out: &JointOutput, t: &Targets, cfg: &LossConfig) -> Loss {
    let mut disparity: Option<Tensor<1>> = None;
    for ((pred, s), w) in out.disparities.iter().zip(SCALES).zip(cfg.scales) {
        let gt = subsample(t.disp.clone(), s) / s as f32;
        let mask = subsample(t.valid.clone(), s);
        let term = masked_smooth_l1(pred.clone(), gt, mask) * w;
        disparity = Some(match disparity {
            Some(d) => d + term,
            None => term,
        });
    }
    let disparity = disparity.expect("the joint networks predict four scales");
    let transmission = (out.transmission.clone() - t.transmission.clone())
        .abs()
        .mean();
    let a = out.airlight.clone();
    let airlight = (a.clone() - t.airlight.clone()).abs().mean();
    let [b, _] = a.dims();
    let a4 = a.reshape([b, 1, 1, 1]);
    let tr = out.transmission.clone();
    let rehazed = (t.clean.clone() * tr.clone() + a4 * (tr.neg() + 1.0)).clamp(0.0, 1.0);
    let rehaze = (rehazed - t.foggy.clone()).abs().mean();
    let total = disparity.clone() * cfg.disparity
        + transmission.clone() * cfg.transmission
        + airlight.clone() * cfg.airlight
        + rehaze.clone() * cfg.rehaze;
    Loss {
        total,
        disparity,
        transmission,
        airlight,
        rehaze,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn full(dev: &Device, shape: [usize; 4], v: f32) -> Tensor<4> {
        Tensor::full(shape, v, dev)
    }

    fn scalar(t: Tensor<1>) -> f32 {
        t.into_scalar()
    }

    #[test]
    fn the_loss_of_constant_maps_is_the_hand_computed_sum() {
        let dev = Device::flex();
        let out = JointOutput {
            // Ground truth 8 px: 1, 2, 4 and 8 at the four scales.
            disparities: vec![
                full(&dev, [1, 1, 1, 1], 1.5), // error 0.5 → 0.125
                full(&dev, [1, 1, 2, 2], 2.0), // 0
                full(&dev, [1, 1, 4, 4], 7.0), // error 3 → 2.5
                full(&dev, [1, 1, 8, 8], 8.0), // 0
            ],
            transmission: full(&dev, [1, 1, 8, 8], 0.5),
            airlight: Tensor::full([1, 1], 0.8, &dev),
        };
        let t = Targets {
            disp: full(&dev, [1, 1, 8, 8], 8.0),
            valid: full(&dev, [1, 1, 8, 8], 1.0),
            transmission: full(&dev, [1, 1, 8, 8], 0.25),
            airlight: Tensor::from_data(TensorData::new(vec![0.9f32, 0.9, 0.6], [1, 3]), &dev),
            clean: full(&dev, [1, 3, 8, 8], 0.5),
            foggy: full(&dev, [1, 3, 8, 8], 0.6),
        };
        let l = loss(&out, &t, &LossConfig::default());
        let close = |a: f32, b: f32| assert!((a - b).abs() < 1e-5, "{a} vs {b}");
        close(scalar(l.disparity.clone()), 0.6 * 0.125 + 2.5);
        close(scalar(l.transmission.clone()), 0.25);
        // |0.8 − 0.9|, |0.8 − 0.9|, |0.8 − 0.6|
        close(scalar(l.airlight.clone()), 0.4 / 3.0);
        // 0.5·0.5 + 0.8·0.5 = 0.65 against 0.6
        close(scalar(l.rehaze.clone()), 0.05);
        close(scalar(l.total), 2.575 + 0.25 + 0.4 / 3.0 + 0.05);
        let dssmd = LossConfig {
            disparity: 2.0,
            ..Default::default()
        };
        close(
            scalar(super::loss(&out, &t, &dssmd).total),
            2.0 * 2.575 + 0.25 + 0.4 / 3.0 + 0.05,
        );
    }

    #[test]
    fn unsupervised_pixels_do_not_count_and_subsampling_takes_every_sth_pixel() {
        let dev = Device::flex();
        // A 1×4 row: errors 0.5 (supervised), 10 (not), 2 (supervised), 0 (supervised).
        let row = |v: Vec<f32>| Tensor::<4>::from_data(TensorData::new(v, [1, 1, 1, 4]), &dev);
        let l = masked_smooth_l1(
            row(vec![0.5, 10.0, 2.0, 0.0]),
            row(vec![0.0; 4]),
            row(vec![1.0, 0.0, 1.0, 1.0]),
        );
        close_to(scalar(l), (0.125 + 1.5 + 0.0) / 3.0);
        let x = Tensor::<4>::from_data(
            TensorData::new((0..16).map(|v| v as f32).collect::<Vec<_>>(), [1, 1, 4, 4]),
            &dev,
        );
        let s: Vec<f32> = subsample(x, 2).into_data().try_to_vec::<f32>().unwrap();
        assert_eq!(s, [0.0, 2.0, 8.0, 10.0]);
    }

    fn close_to(a: f32, b: f32) {
        assert!((a - b).abs() < 1e-6, "{a} vs {b}");
    }
}
