//! The 1-D all-pairs correlation volume and its pyramid (RAFT-Stereo's `CorrBlock1D`, the
//! `reg` implementation): every left pixel against every right pixel of the same row, pooled
//! along the right image's x only, sampled linearly around the current match with zero
//! padding outside the row.

use burn::prelude::*;
use burn::tensor::Int;

/// The pyramid: level l is `[B, H, W1, ⌊W2 / 2^l⌋]`.
pub struct CorrPyramid {
    pub(crate) levels: Vec<Tensor<4>>,
    pub(crate) radius: usize,
}

impl CorrPyramid {
    /// `f1, f2: [B, C, H, W]` (left and right matching features) → the pyramid;
    /// `corr[b,h,x1,x2] = Σ_c f1[b,c,h,x1]·f2[b,c,h,x2] / √C`.
    pub fn new(f1: Tensor<4>, f2: Tensor<4>, levels: usize, radius: usize) -> Self {
        let c = f1.dims()[1];
        let a = f1.permute([0, 2, 3, 1]); // [B, H, W1, C]
        let b = f2.permute([0, 2, 1, 3]); // [B, H, C, W2]
        let mut corr = a.matmul(b).div_scalar((c as f64).sqrt());
        let mut out = Vec::with_capacity(levels);
        for l in 0..levels {
            if l > 0 {
                corr = pool_last(corr);
            }
            out.push(corr.clone());
        }
        CorrPyramid {
            levels: out,
            radius,
        }
    }

    /// Channels of a lookup: levels × (2r + 1), level-major, taps −r…r.
    pub fn planes(&self) -> usize {
        self.levels.len() * (2 * self.radius + 1)
    }

    /// `x: [B, H, W1]`, the current match's x in the right view at level 0 (no gradient flows
    /// through it) → `[B, planes, H, W1]`.
    pub fn lookup(&self, x: Tensor<3>) -> Tensor<4> {
        let r = self.radius as i64;
        let taps = 2 * self.radius + 1;
        let device = x.device();
        let x = x.detach();
        let offsets = Tensor::<1, Int>::arange(-r..r + 2, &device).reshape([1, 1, 1, taps + 1]);
        let mut out = Vec::with_capacity(self.levels.len());
        for (l, corr) in self.levels.iter().enumerate() {
            let [b, h, w1, w2] = corr.dims();
            let xl = x.clone().div_scalar((1u64 << l) as f64);
            let x0 = xl.clone().floor();
            // Every tap shares the fractional part: position x + dx with integer dx.
            let frac = (xl - x0.clone()).unsqueeze_dim::<4>(3);
            let idx = x0.int().unsqueeze_dim::<4>(3) + offsets.clone(); // [B,H,W1,taps+1]
            let valid = idx
                .clone()
                .greater_equal_elem(0)
                .bool_and(idx.clone().lower_equal_elem(w2 as i64 - 1))
                .float();
            let g = corr.clone().gather(3, idx.clamp(0, w2 as i64 - 1)) * valid;
            let lo = g.clone().narrow(3, 0, taps);
            let hi = g.narrow(3, 1, taps);
            let v = lo.clone() + (hi - lo) * frac;
            debug_assert_eq!(v.dims(), [b, h, w1, taps]);
            out.push(v);
        }
        Tensor::cat(out, 3).permute([0, 3, 1, 2])
    }
}

/// Average pooling by 2 along the last axis, flooring odd widths (`avg_pool2d([1,2])`).
fn pool_last(t: Tensor<4>) -> Tensor<4> {
    let [b, h, w1, w2] = t.dims();
    let half = w2 / 2;
    t.narrow(3, 0, half * 2)
        .reshape([b, h, w1, half, 2])
        .mean_dim(4)
        .reshape([b, h, w1, half])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t4(v: Vec<f32>, s: [usize; 4]) -> Tensor<4> {
        Tensor::from_data(TensorData::new(v, s), &Device::flex())
    }

    #[test]
    fn volume_pyramid_and_lookup_match_hand_values() {
        // C = 1, one row: f1 = [1, 2], f2 = [1, 2, 3, 4, 5] → corr = f1·f2 (√1 = 1).
        let f1 = t4(vec![1.0, 2.0], [1, 1, 1, 2]);
        let f2 = t4(vec![1.0, 2.0, 3.0, 4.0, 5.0], [1, 1, 1, 5]);
        let p = CorrPyramid::new(f1, f2, 2, 1);
        let l0: Vec<f32> = p.levels[0].clone().into_data().try_to_vec::<f32>().unwrap();
        assert_eq!(l0, vec![1., 2., 3., 4., 5., 2., 4., 6., 8., 10.]);
        let l1: Vec<f32> = p.levels[1].clone().into_data().try_to_vec::<f32>().unwrap();
        assert_eq!(l1, vec![1.5, 3.5, 3.0, 7.0]); // odd width 5 floors to 2
        // Pixel 0 looks at x = 0.25, pixel 1 at x = 3.5.
        let x: Tensor<3> = Tensor::from_data(
            TensorData::new(vec![0.25f32, 3.5], [1, 1, 2]),
            &Device::flex(),
        );
        let v: Vec<f32> = p.lookup(x).into_data().try_to_vec::<f32>().unwrap();
        // Layout [1, 6, 1, 2]: channel-major. Level 0 of pixel 0 samples x ∈ {−0.75, 0.25, 1.25}
        // of [1,2,3,4,5]: −0.75 blends 0 (outside) and 1 with weight 0.25 → 0.25.
        let at = |ch: usize, px: usize| v[ch * 2 + px];
        let close = |a: f32, b: f32| (a - b).abs() < 1e-6;
        assert!(close(at(0, 0), 0.25) && close(at(1, 0), 1.25) && close(at(2, 0), 2.25));
        // Level 1 of pixel 0: x/2 = 0.125 → taps −0.875, 0.125, 1.125 of [1.5, 3.5].
        assert!(close(at(3, 0), 0.125 * 1.5));
        assert!(close(at(4, 0), 1.5 + 0.125 * 2.0));
        assert!(close(at(5, 0), 3.5 * 0.875));
        // Pixel 1 (row [2,4,6,8,10]) at 3.5: taps 2.5, 3.5, 4.5 → 7, 9, 5 (4.5 half outside).
        assert!(close(at(0, 1), 7.0) && close(at(1, 1), 9.0) && close(at(2, 1), 5.0));
    }
}
