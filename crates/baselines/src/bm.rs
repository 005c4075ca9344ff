//! Block matching: the simplest reference. SAD of grey values or Hamming of census codes summed
//! over a square window, winner-takes-all, parabola sub-pixel fit, optional uniqueness ratio.

use crate::census::census;
use crate::gray::gray_u8;
use matcher::{MatchError, Matcher, StereoInput};
use rayon::prelude::*;
use stereo_io::DisparityMap;

/// Per-pixel matching cost summed over the window.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BmCost {
    /// Absolute difference of grey values (0…255).
    Sad,
    /// Hamming distance of 5×5 census codes.
    Census,
}

/// Knobs of block matching; the defaults are what `fogbench predict --model bm` uses.
#[derive(Clone, Debug, PartialEq)]
pub struct BmParams {
    /// Disparities searched: 0 … max_disp − 1, in pixels.
    pub max_disp: usize,
    /// Window radius: the window is (2r+1)².
    pub radius: usize,
    /// Which per-pixel cost is summed over the window.
    pub cost: BmCost,
    /// Uniqueness ratio in percent: a pixel is NaN when a cost more than 1 px from the best is
    /// within this margin of it (0 disables).
    pub uniqueness: u32,
}

impl Default for BmParams {
    fn default() -> Self {
        BmParams {
            max_disp: 192,
            radius: 4,
            cost: BmCost::Sad,
            uniqueness: 10,
        }
    }
}

/// The block-matching matcher (`bm`).
#[derive(Clone, Debug, Default)]
pub struct BlockMatching {
    /// Window, disparity range, cost and uniqueness.
    pub params: BmParams,
}

impl BlockMatching {
    /// Left disparities of grey images. Rows are processed in stripes of 32 (with a halo of the
    /// window radius), so memory stays at D × 32 rows of cost planes per thread.
    pub fn match_gray(&self, l: &[u8], r: &[u8], w: usize, h: usize) -> Vec<f32> {
        const STRIPE: usize = 32;
        let p = &self.params;
        let d = p.max_disp.min(w);
        let codes =
            (p.cost == BmCost::Census).then(|| (census(l, w, h, 5, 5), census(r, w, h, 5, 5)));
        let mut out = vec![f32::NAN; w * h];
        out.par_chunks_mut(w * STRIPE)
            .enumerate()
            .for_each(|(si, stripe_out)| {
                let y0 = si * STRIPE;
                let y1 = (y0 + STRIPE).min(h);
                let (h0, h1) = (y0.saturating_sub(p.radius), (y1 + p.radius).min(h));
                let sh = h1 - h0;
                // Box-filtered cost plane of each disparity over the stripe and its halo.
                let planes: Vec<Vec<f32>> = (0..d)
                    .map(|k| {
                        // Outside the right image: the largest possible cost (a huge sentinel would
                        // ruin the box filter's prefix sums).
                        let worst = if codes.is_some() { 24.0 } else { 255.0 };
                        let mut c = vec![worst; w * sh];
                        for y in h0..h1 {
                            for x in k..w {
                                let i = y * w + x;
                                c[(y - h0) * w + x] = match &codes {
                                    Some((cl, cr)) => (cl[i] ^ cr[i - k]).count_ones() as f32,
                                    None => (f32::from(l[i]) - f32::from(r[i - k])).abs(),
                                };
                            }
                        }
                        imgproc::box_mean(&c, w, sh, p.radius)
                    })
                    .collect();
                let mut s = vec![0f32; d];
                for y in y0..y1 {
                    for x in 0..w {
                        let n = d.min(x + 1);
                        let j = (y - h0) * w + x;
                        for k in 0..n {
                            s[k] = planes[k][j];
                        }
                        stripe_out[(y - y0) * w + x] = pick(&s[..n], p.uniqueness);
                    }
                }
            });
        out
    }
}

/// Winner-takes-all with the uniqueness ratio and a parabola fit; NaN if not unique.
fn pick(s: &[f32], uniqueness: u32) -> f32 {
    let n = s.len();
    let mut best = 0;
    for k in 0..n {
        if s[k] < s[best] {
            best = k;
        }
    }
    let unique = uniqueness == 0
        || s.iter().enumerate().all(|(k, &v)| {
            k.abs_diff(best) <= 1 || s[best] * 100.0 <= v * (100 - uniqueness) as f32
        });
    if !unique {
        return f32::NAN;
    }
    if best > 0 && best + 1 < n {
        let (a, b, c) = (s[best - 1], s[best], s[best + 1]);
        let den = a - 2.0 * b + c;
        if den > 0.0 {
            return best as f32 + (a - c) / (2.0 * den);
        }
    }
    best as f32
}

/// Output version of block matching (golden test: crates/models/tests/output_versions.rs); bump
/// it with the hash whenever BM's maps change under the same parameters.
pub const BM_OUTPUT: matcher::OutputVersion = matcher::OutputVersion {
    family: "bm",
    version: 1,
    golden: "5ca827e252218cf31fbe3620beabb7e351719c2e96268ec78237d0590153467a",
    file: file!(),
};

impl Matcher for BlockMatching {
    fn output_versions(&self) -> Vec<matcher::OutputVersion> {
        vec![BM_OUTPUT]
    }

    fn name(&self) -> String {
        // Destructured without `..`: a new parameter does not compile until it is named here.
        let BmParams {
            max_disp,
            radius,
            cost,
            uniqueness,
        } = &self.params;
        format!("bm:cost={cost:?},disp={max_disp},radius={radius},uniq={uniqueness}").to_lowercase()
    }

    fn predict(&self, input: &StereoInput) -> Result<DisparityMap, MatchError> {
        input.check_sizes()?;
        let (w, h) = (input.left.width, input.left.height);
        let mut bm = self.clone();
        if let Some(m) = input.max_disp {
            bm.params.max_disp = bm.params.max_disp.min(m);
        }
        if w <= bm.params.max_disp / 2 {
            return Err(MatchError::TooNarrow {
                width: w,
                max_disp: bm.params.max_disp,
            });
        }
        let d = bm.match_gray(&gray_u8(input.left), &gray_u8(input.right), w, h);
        Ok(DisparityMap::from_vec(w, h, d))
    }
}
