//! FoggyStereo's fog volume: each disparity candidate `d_i` is a depth `Z_i = f·b / d_i`, at
//! which the estimated fog is taken off the left image, `R_i = (I − L∞·(1 − T_i)) / T_i` with
//! `T_i = e^(−β·Z_i)`, or in log form `ln|I − L∞| + β·Z_i` (= `ln|J − L∞|` at the true depth).
//! The renders of every candidate, in RGB and grey, stacked along disparity: "the rendered image
//! is clearest near the true depth". Built at 1/4 resolution from the 4×4-averaged image, as the
//! cost volume it is fused with.

use crate::config::Render;
use burn::prelude::*;

/// `|I − L∞|` is kept above this before its logarithm.
pub const LOG_FLOOR: f32 = 1e-3;

/// `[B, 3, H, W] → [B, 4, H, W]`: the RGB image and its grey (channel mean).
pub fn with_grey(x: Tensor<4>) -> Tensor<4> {
    Tensor::cat(vec![x.clone(), x.mean_dim(1)], 1)
}

/// The render of `x` under airlight `a` at optical depth `tau` (all broadcast to one shape).
pub fn render<const N: usize>(
    x: Tensor<N>,
    a: Tensor<N>,
    tau: Tensor<N>,
    kind: Render,
) -> Tensor<N> {
    match kind {
        Render::Log => (x - a).abs().clamp_min(LOG_FLOOR).log() + tau,
        Render::Linear => (x - a.clone()) * tau.exp() + a,
    }
}

/// The full-resolution disparity of candidate `i` at 1/`scale`: `scale·i`, and 1 px for `i = 0`
/// (infinitely far: its optical depth is clamped anyway).
pub fn candidate_disparity(i: usize, scale: usize) -> f32 {
    (scale * i).max(1) as f32
}

/// `β·f·b` `[B, 1]` → `[B, D]` optical depths `min(β·f·b / d_i, max)` of the candidates.
pub fn optical_depths(beta: Tensor<2>, candidates: usize, scale: usize, max: f32) -> Tensor<2> {
    let inv: Vec<f32> = (0..candidates)
        .map(|i| 1.0 / candidate_disparity(i, scale))
        .collect();
    let inv = Tensor::<2>::from_data(TensorData::new(inv, [1, candidates]), &beta.device());
    let [b, _] = beta.dims();
    (beta.expand([b, candidates]) * inv.expand([b, candidates])).clamp_max(max)
}

/// Foggy `[B, 3, H, W]` left view, `β·f·b` and airlight `[B, 1]` → `[B, D, 4, H/s, W/s]`.
pub fn fog_volume(
    left: Tensor<4>,
    beta: Tensor<2>,
    airlight: Tensor<2>,
    candidates: usize,
    scale: usize,
    kind: Render,
    max_optical_depth: f32,
) -> Tensor<5> {
    let [b, c, h, w] = left.dims();
    let (h4, w4) = (h / scale, w / scale);
    // The s×s average of each block: the view at the volume's resolution.
    let small = left
        .reshape([b, c, h4, scale, w4, scale])
        .mean_dim(5)
        .mean_dim(3)
        .reshape([b, c, h4, w4]);
    let shape = [b, candidates, 4, h4, w4];
    let x = with_grey(small).unsqueeze_dim::<5>(1).expand(shape);
    let a = airlight.reshape([b, 1, 1, 1, 1]).expand(shape);
    let tau = optical_depths(beta, candidates, scale, max_optical_depth)
        .reshape([b, candidates, 1, 1, 1])
        .expand(shape);
    render(x, a, tau, kind)
}

/// The left view's transmission `e^(−min(β·f·b / d, max))` `[B, 1, H, W]` of a disparity map.
pub fn transmission(disparity: Tensor<4>, beta: Tensor<2>, max_optical_depth: f32) -> Tensor<4> {
    let [b, _, h, w] = disparity.dims();
    let beta = beta.reshape([b, 1, 1, 1]).expand([b, 1, h, w]);
    (beta / disparity.clamp_min(1.0))
        .clamp_max(max_optical_depth)
        .neg()
        .exp()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_log_render_at_the_true_depth_is_the_clean_images_log() {
        let dev = Device::flex();
        // J = 0.2, L∞ = 0.9, β·f·b = 12, d = 8 → τ = 1.5, I = J·T + L∞·(1 − T).
        let (j, a, tau) = (0.2f32, 0.9f32, 1.5f32);
        let t = (-tau).exp();
        let i = j * t + a * (1.0 - t);
        let one = |v: f32| Tensor::<2>::full([1, 1], v, &dev);
        let r: f32 = render(one(i), one(a), one(tau), Render::Log).into_scalar();
        assert!((r - (a - j).ln()).abs() < 1e-5, "{r}");
        let r: f32 = render(one(i), one(a), one(tau), Render::Linear).into_scalar();
        assert!((r - j).abs() < 1e-5, "{r}");
        let d = optical_depths(one(12.0), 4, 4, 5.0);
        let got: Vec<f32> = d.into_data().try_to_vec().unwrap();
        // Candidates 1 px (clamped to 5), 4, 8 and 12 px.
        assert_eq!(got, [5.0, 3.0, 1.5, 1.0]);
    }

    #[test]
    fn the_fog_volume_renders_the_block_mean_at_every_candidate() {
        let dev = Device::flex();
        // A 4×4 image, one block: channel means 0.5, 0.2, 0.2 → grey 0.3.
        let mut px = vec![0.5f32; 16];
        px.extend([0.2f32; 32]);
        let left = Tensor::<4>::from_data(TensorData::new(px, [1, 3, 4, 4]), &dev);
        let v = fog_volume(
            left,
            Tensor::full([1, 1], 8.0, &dev),
            Tensor::full([1, 1], 0.9, &dev),
            2,
            4,
            Render::Log,
            5.0,
        );
        assert_eq!(v.dims(), [1, 2, 4, 1, 1]);
        let got: Vec<f32> = v.into_data().try_to_vec().unwrap();
        // Candidate 0: τ = min(8/1, 5) = 5; candidate 1 (4 px): τ = 2.
        let want: Vec<f32> = [5.0f32, 2.0]
            .iter()
            .flat_map(|tau| [0.4f32, 0.7, 0.7, 0.6].map(|r: f32| r.ln() + tau))
            .collect();
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).abs() < 1e-5, "{got:?} vs {want:?}");
        }
    }
}
