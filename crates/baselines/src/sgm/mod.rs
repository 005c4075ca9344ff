//! Semi-global matching (Hirschmüller, TPAMI 2008) on census or AD-census costs.
//!
//! `paths = 5` (the default) or `3`: the single pass of [`single_pass`] (both horizontal
//! directions and the downward paths, row by row in stripes), a few MB whatever the size.
//!
//! `paths = 8` or `4`: cost volume (u8) → aggregation along 8 or 4 paths in two parallel sweeps
//! (u16). The u8 cost volume (W·H·D bytes) and two u16 partial sums (2 × 2·W·H·D bytes) are
//! 5·W·H·D bytes in all: 447 MB for 1242×375×192 (a KITTI frame at 192 disparities). The
//! buffers are kept by the calling thread and reused by its next call of the same or smaller
//! size.
//!
//! Both then select alike: winner-takes-all with uniqueness ratio and parabola sub-pixel fit →
//! left–right check → speckle filter → 3×3 median. Invalid pixels are NaN.

pub mod aggregate;
pub mod cost;
#[cfg(test)]
mod reference;
pub mod select;
pub mod single_pass;

use crate::gray::gray_u8;
use crate::postproc::{filter_speckles, median3};
use aggregate::{Penalties, aggregate_select};
use cost::{CostKind, cost_volume_into};
use matcher::{MatchError, Matcher, StereoInput};
use select::SelectParams;
use stereo_io::DisparityMap;

/// Every knob of SGM, with the defaults `fogbench predict --model sgm` uses.
#[derive(Clone, Debug, PartialEq)]
pub struct SgmParams {
    /// Disparities searched: 0 … max_disp − 1.
    pub max_disp: usize,
    /// 5 (the default: both horizontal directions, top-down and the two downward diagonals) or
    /// 3 (without the diagonals) in one pass, row by row; 8 (all directions) or 4 (horizontal
    /// and vertical) in two sweeps over a stored volume.
    pub paths: usize,
    /// Census window (width, height) in pixels; odd, at most 65 pixels in all.
    pub census: (usize, usize),
    /// Matching cost the volume is built from.
    pub cost: CostKind,
    /// P1: penalty for a ±1 px disparity change along a path.
    pub p1: u16,
    /// P2: penalty for larger disparity jumps.
    pub p2: u16,
    /// Divide P2 by the intensity difference along the path (Hirschmüller's adaptive P2).
    pub adaptive_p2: bool,
    /// Uniqueness ratio in percent (0 disables).
    pub uniqueness: u32,
    /// Left–right consistency tolerance in pixels (negative disables).
    pub lr_max_diff: f32,
    /// Refine the winning disparity with a parabola fit through its neighbours.
    pub subpixel: bool,
    /// Speckle filter: largest region removed (0 disables) and its disparity tolerance.
    pub speckle_size: usize,
    /// Largest disparity difference in pixels within one speckle region.
    pub speckle_range: f32,
    /// Apply a 3×3 median to the final disparities.
    pub median: bool,
}

impl Default for SgmParams {
    fn default() -> Self {
        SgmParams {
            max_disp: 192,
            // OpenCV SGBM's default directions in one pass: a few MB at any size. The two-sweep
            // `paths = 8` is up to about 1.6 D1 points better and needs 5·W·H·D bytes
            // (docs/baselines.md).
            paths: 5,
            census: (7, 7),
            cost: CostKind::Census,
            // Tuned on the four shipped samples (docs/baselines.md); Hirschmüller's
            // intensity-adaptive P2 is available as `adaptive=1`.
            p1: 6,
            p2: 40,
            adaptive_p2: false,
            uniqueness: 5,
            lr_max_diff: 1.0,
            subpixel: true,
            speckle_size: 100,
            speckle_range: 2.0,
            median: true,
        }
    }
}

/// The SGM matcher.
#[derive(Clone, Debug, Default)]
pub struct Sgm {
    /// Window, costs, penalties and post-processing.
    pub params: SgmParams,
}

impl Sgm {
    /// Builds the matcher from its parameters (unchecked: the `models` registry validates them).
    pub fn new(params: SgmParams) -> Self {
        Sgm { params }
    }

    /// Disparity of the left view from grey images (w×h).
    pub fn match_gray(&self, l: &[u8], r: &[u8], w: usize, h: usize) -> Vec<f32> {
        let p = &self.params;
        // The kernels work on 16 disparities at a time: pad the range, the padding costs the
        // maximum and selection never looks at it.
        let d_real = p.max_disp;
        let d = d_real.div_ceil(aggregate::LANES) * aggregate::LANES;
        let pen = Penalties {
            p1: p.p1,
            p2: p.p2.max(p.p1 + 1),
            adaptive_p2: p.adaptive_p2,
        };
        let sel = SelectParams {
            uniqueness: p.uniqueness,
            lr_max_diff: p.lr_max_diff,
            subpixel: p.subpixel,
            max_disp: d_real,
        };
        let mut disp = if p.paths == 3 || p.paths == 5 {
            single_pass::single_pass_select(
                l,
                r,
                (w, h),
                (d, d_real),
                p.cost,
                p.census,
                pen,
                p.paths == 5,
                sel,
            )
        } else {
            self.two_sweeps(l, r, (w, h), (d, d_real), pen, sel)
        };
        filter_speckles(&mut disp, w, h, p.speckle_size, p.speckle_range);
        if p.median { median3(&disp, w, h) } else { disp }
    }

    /// The 8- or 4-path aggregation over a stored cost volume.
    fn two_sweeps(
        &self,
        l: &[u8],
        r: &[u8],
        (w, h): (usize, usize),
        (d, d_real): (usize, usize),
        pen: Penalties,
        sel: SelectParams,
    ) -> Vec<f32> {
        let p = &self.params;
        // The cost volume is reused between calls on this thread (see `aggregate_select`).
        thread_local! {
            static COST: std::cell::RefCell<Vec<u8>> = const { std::cell::RefCell::new(Vec::new()) };
        }
        let mut cost = COST.with(|c| std::mem::take(&mut *c.borrow_mut()));
        if cost.len() < w * h * d {
            cost.resize(w * h * d, 0);
        }
        cost_volume_into(
            l,
            r,
            w,
            h,
            d,
            d_real,
            p.cost,
            p.census,
            &mut cost[..w * h * d],
        );
        let disp = aggregate_select(&cost[..w * h * d], l, w, h, d, pen, p.paths == 4, sel);
        COST.with(|c| *c.borrow_mut() = cost);
        disp
    }
}

/// Output version of SGM (golden test: crates/models/tests/output_versions.rs); bump it with the
/// hash whenever SGM's maps change under the same parameters.
pub const SGM_OUTPUT: matcher::OutputVersion = matcher::OutputVersion {
    family: "sgm",
    version: 1,
    golden: "3fc9fb3b9744069c225d2b330757df4c4c4464c1c12b602ebd5978f5cbf6b131",
    file: file!(),
};

impl Matcher for Sgm {
    fn output_versions(&self) -> Vec<matcher::OutputVersion> {
        vec![SGM_OUTPUT]
    }

    /// Every parameter as `key=value` (AD-census with its two λ): the cache identity of the
    /// predictions, so two settings that can give different maps never share a name.
    fn name(&self) -> String {
        // Destructured without `..`: a new parameter does not compile until it is named here.
        let SgmParams {
            max_disp,
            paths,
            census,
            cost,
            p1,
            p2,
            adaptive_p2,
            uniqueness,
            lr_max_diff,
            subpixel,
            speckle_size,
            speckle_range,
            median,
        } = &self.params;
        let cost = match cost {
            CostKind::Census => "census".to_string(),
            CostKind::AdCensus {
                lambda_census,
                lambda_ad,
            } => format!("adcensus({lambda_census},{lambda_ad})"),
        };
        format!(
            "sgm:adaptive={},cost={cost},disp={max_disp},lr={lr_max_diff},median={},p1={p1},p2={p2},paths={paths},speckle={speckle_size},speckle_range={speckle_range},subpixel={},uniq={uniqueness},window={}x{}",
            u8::from(*adaptive_p2),
            u8::from(*median),
            u8::from(*subpixel),
            census.0,
            census.1
        )
    }

    fn predict(&self, input: &StereoInput) -> Result<DisparityMap, MatchError> {
        input.check_sizes()?;
        let (w, h) = (input.left.width, input.left.height);
        let mut p = self.params.clone();
        if let Some(m) = input.max_disp {
            p.max_disp = p.max_disp.min(m);
        }
        if w <= p.max_disp / 2 || p.max_disp < 2 {
            return Err(MatchError::TooNarrow {
                width: w,
                max_disp: p.max_disp,
            });
        }
        p.max_disp = p.max_disp.min(w);
        let sgm = Sgm::new(p);
        let disp = sgm.match_gray(&gray_u8(input.left), &gray_u8(input.right), w, h);
        Ok(DisparityMap::from_vec(w, h, disp))
    }
}
