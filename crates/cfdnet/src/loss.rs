//! The training losses: the sequence loss over the iterations' disparities, L1 feature
//! distillation and the triplet contrastive loss (paper Eqs. 4–8).

use burn::prelude::*;
use serde::{Deserialize, Serialize};

/// How the iterations' disparities are weighted.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum SequenceWeights {
    /// The paper: w_i = γ^(N−1−i), last iteration weight 1 (γ = 0.95).
    Plain {
        /// The decay per iteration back from the last.
        gamma: f64,
    },
    /// RAFT-Stereo's code: γ_adj = γ^(15/(N−1)), w_i = γ_adj^(N−1−i) (γ = 0.9).
    RaftAdjusted {
        /// The decay before its adjustment to the number of predictions.
        gamma: f64,
    },
}

impl Default for SequenceWeights {
    fn default() -> Self {
        SequenceWeights::Plain { gamma: 0.95 }
    }
}

impl SequenceWeights {
    /// The weight of each of `n` predictions, first iteration first.
    pub fn weights(&self, n: usize) -> Vec<f64> {
        let g = match *self {
            SequenceWeights::Plain { gamma } => gamma,
            SequenceWeights::RaftAdjusted { gamma } if n > 1 => gamma.powf(15.0 / (n as f64 - 1.0)),
            SequenceWeights::RaftAdjusted { gamma } => gamma,
        };
        (0..n).map(|i| g.powi((n - 1 - i) as i32)).collect()
    }
}

/// Σ_i w_i · mean over valid pixels of |d̂_i − d_gt|. `preds`: `[B, 1, H, W]` each; `gt`:
/// `[B, 1, H, W]` (any value where invalid); `valid`: 1 where the ground truth counts, 0
/// elsewhere (already restricted to `gt < max_disp` by the caller when wanted).
pub fn sequence_loss(
    preds: &[Tensor<4>],
    gt: &Tensor<4>,
    valid: &Tensor<4>,
    weights: SequenceWeights,
) -> Tensor<1> {
    let w = weights.weights(preds.len());
    let count = valid.clone().sum().clamp_min(1.0);
    let mut total: Option<Tensor<1>> = None;
    for (p, wi) in preds.iter().zip(w) {
        let term = ((p.clone() - gt.clone()).abs() * valid.clone()).sum() / count.clone();
        let term = term.mul_scalar(wi);
        total = Some(match total {
            Some(t) => t + term,
            None => term,
        });
    }
    total.unwrap_or_else(|| Tensor::zeros([1], &gt.device()))
}

/// Mean absolute difference between the (frozen) teacher's features and the student's.
pub fn distillation_loss(teacher: &Tensor<4>, student: &Tensor<4>) -> Tensor<1> {
    (teacher.clone().detach() - student.clone()).abs().mean()
}

/// Features normalised to unit length along the channels, `[B, C, H, W]`.
pub fn channel_normalize(f: Tensor<4>) -> Tensor<4> {
    let norm = f.clone().square().sum_dim(1).sqrt().clamp_min(1e-12);
    f / norm
}

/// D(F1, F2) = (1/C)·Σ_c ‖F1ⁿ_c − F2ⁿ_c‖², averaged over pixels: one value per sample, `[B]`.
pub fn feature_distance(f1: Tensor<4>, f2: Tensor<4>) -> Tensor<1> {
    let [b, c, h, w] = f1.dims();
    let d = (channel_normalize(f1) - channel_normalize(f2)).square();
    d.reshape([b, c * h * w])
        .sum_dim(1)
        .reshape([b])
        .div_scalar((c * h * w) as f64)
}

/// L_cont = mean over samples of max(D(anchor, positive) − D(anchor, negative) + m, 0):
/// anchor F̃_fog, positive F̃_clean, negative F_fog (before the converter).
pub fn triplet_loss(
    anchor: Tensor<4>,
    positive: Tensor<4>,
    negative: Tensor<4>,
    margin: f64,
) -> Tensor<1> {
    let pos = feature_distance(anchor.clone(), positive);
    let neg = feature_distance(anchor, negative);
    (pos - neg).add_scalar(margin).clamp_min(0.0).mean()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(v: Vec<f32>, s: [usize; 4]) -> Tensor<4> {
        Tensor::from_data(TensorData::new(v, s), &Device::flex())
    }

    fn scalar(x: Tensor<1>) -> f32 {
        x.into_scalar()
    }

    #[test]
    fn sequence_weights_follow_the_paper_and_raft() {
        let w = SequenceWeights::Plain { gamma: 0.95 }.weights(12);
        assert_eq!(w[11], 1.0);
        assert!((w[0] - 0.95f64.powi(11)).abs() < 1e-12);
        let r = SequenceWeights::RaftAdjusted { gamma: 0.9 }.weights(12);
        let g = 0.9f64.powf(15.0 / 11.0); // 0.86617
        assert!((g - 0.86617).abs() < 1e-5 && (r[10] - g).abs() < 1e-12);
        assert_eq!(
            SequenceWeights::RaftAdjusted { gamma: 0.9 }.weights(16)[14],
            0.9
        );
    }

    #[test]
    fn sequence_loss_by_hand() {
        // gt = [1, 2, 3, 9]; the last pixel is invalid.
        let gt = t(vec![1.0, 2.0, 3.0, 9.0], [1, 1, 1, 4]);
        let valid = t(vec![1.0, 1.0, 1.0, 0.0], [1, 1, 1, 4]);
        let p1 = t(vec![2.0, 2.0, 3.0, 0.0], [1, 1, 1, 4]); // mean |e| over valid = 1/3
        let p2 = t(vec![1.0, 4.0, 0.0, 0.0], [1, 1, 1, 4]); // (0 + 2 + 3)/3 = 5/3
        let l = sequence_loss(
            &[p1, p2],
            &gt,
            &valid,
            SequenceWeights::Plain { gamma: 0.5 },
        );
        assert!((scalar(l) - (0.5 / 3.0 + 5.0 / 3.0)).abs() < 1e-6);
    }

    #[test]
    fn distillation_is_the_mean_absolute_difference() {
        let a = t(vec![1.0, 2.0, 3.0, 4.0], [1, 2, 1, 2]);
        let b = t(vec![1.5, 2.0, 1.0, 4.0], [1, 2, 1, 2]);
        assert!((scalar(distillation_loss(&a, &b)) - 2.5 / 4.0).abs() < 1e-6);
    }

    #[test]
    fn triplet_with_known_distances_and_margin() {
        // One pixel, C = 2. anchor (1,0); positive (0,1): normalised difference (1,−1) → D =
        // (1 + 1)/2 = 1; negative (2,0) normalises to the anchor → D = 0.
        let a = t(vec![1.0, 0.0], [1, 2, 1, 1]);
        let p = t(vec![0.0, 1.0], [1, 2, 1, 1]);
        let n = t(vec![2.0, 0.0], [1, 2, 1, 1]);
        assert!((scalar(feature_distance(a.clone(), p.clone())) - 1.0).abs() < 1e-6);
        // 1 − 0 + m
        assert!((scalar(triplet_loss(a.clone(), p.clone(), n.clone(), 1.0)) - 2.0).abs() < 1e-6);
        // Swap roles: D(a, n) − D(a, p) + 0.5 = −0.5 → hinge at 0.
        assert_eq!(
            scalar(triplet_loss(a.clone(), n.clone(), p.clone(), 0.5)),
            0.0
        );
        // Margin case: −1 + 1.5 = 0.5.
        assert!((scalar(triplet_loss(a, n, p, 1.5)) - 0.5).abs() < 1e-6);
    }
}
