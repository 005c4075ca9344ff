//! Disparity selection from the aggregated costs of one row: winner-takes-all, uniqueness ratio,
//! sub-pixel parabola fit, and the left–right check against the right view's disparities taken
//! from the same costs (D_R(x_r) = argmin_d S(x_r + d, d)).
//!
//! A pixel's sums are read once: one pass finds the best cost, its first index and, per lane of
//! 16 disparities, the two smallest costs, from which the uniqueness test's "best cost more than
//! one disparity away" follows. The single-pass mode selects each pixel as its sums become final
//! (`select_pixel`, `RightView`), while they are still in L1; the 8-path mode selects whole
//! rows ([`select_row`]). Both give the same disparities.

/// Selection settings for one row of aggregated costs, taken from [`crate::SgmParams`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SelectParams {
    /// OpenCV's uniqueness ratio in percent: a pixel is rejected when some disparity more than
    /// 1 px from the best has S(d)·(100 − ratio) < S_best·100.
    pub uniqueness: u32,
    /// Largest |D_L(x) − D_R(x − D_L(x))| kept; negative disables the check.
    pub lr_max_diff: f32,
    /// Refine the winning disparity with a parabola fit through its neighbours.
    pub subpixel: bool,
    /// Disparities considered (the volume may be padded beyond them).
    pub max_disp: usize,
}

/// Lanes of the one-pass minimum search (disparities d ≡ j mod 16 share lane j).
const L: usize = 16;

/// Takes cost `v` at disparity `idx` into lane `j`: its smallest cost `m1` (first index `i1`)
/// and second smallest `m2` (an equal cost counts: ties are kept).
#[inline(always)]
fn lane_add(m1: &mut [u16; L], m2: &mut [u16; L], i1: &mut [u16; L], j: usize, idx: u16, v: u16) {
    m2[j] = m2[j].min(m1[j].max(v));
    i1[j] = if v < m1[j] { idx } else { i1[j] };
    m1[j] = m1[j].min(v);
}

/// Best disparity of `s` (the first minimum), and whether it passes the uniqueness test, in one
/// pass. The positions the test leaves out (best − 1, best, best + 1) lie in three different
/// lanes, one in each, so a lane's smallest cost away from them is its smallest, or its second
/// smallest when the smallest sits at the left-out position.
#[inline(always)]
fn wta(s: &[u16], uniqueness: u32) -> (usize, bool) {
    let mut m1 = [u16::MAX; L];
    let mut m2 = [u16::MAX; L];
    let mut i1 = [0u16; L];
    let full = s.len() / L;
    for c in 0..full {
        let v: &[u16; L] = s[c * L..c * L + L].try_into().expect("chunk");
        for (j, &v) in v.iter().enumerate() {
            lane_add(&mut m1, &mut m2, &mut i1, j, (c * L + j) as u16, v);
        }
    }
    for (j, &v) in s[full * L..].iter().enumerate() {
        lane_add(&mut m1, &mut m2, &mut i1, j, (full * L + j) as u16, v);
    }
    // The reductions are written lane-wise and branch-free so that they stay vector code (a
    // per-lane `filter` compiles to 16 compare-and-branch steps, which cost more than the pass).
    let bv = m1.iter().copied().min().unwrap_or(u16::MAX);
    let mut first = [u16::MAX; L];
    for ((f, &m), &i) in first.iter_mut().zip(&m1).zip(&i1) {
        *f = if m == bv { i } else { u16::MAX };
    }
    // Some lane holds bv, so this is a real index.
    let best = usize::from(first.iter().copied().min().unwrap_or(0));
    if uniqueness == 0 {
        return (best, true);
    }
    let b16 = best as u16;
    let mut away = [u16::MAX; L];
    for (((a, &m), &n), &i) in away.iter_mut().zip(&m1).zip(&m2).zip(&i1) {
        *a = if i.abs_diff(b16) > 1 { m } else { n };
    }
    let far = away.iter().copied().min().unwrap_or(u16::MAX);
    let unique = far == u16::MAX || u32::from(bv) * 100 <= u32::from(far) * (100 - uniqueness);
    (best, unique)
}

#[inline(always)]
fn parabola(s: &[u16], best: usize) -> f32 {
    if best == 0 || best + 1 >= s.len() {
        return best as f32;
    }
    let (a, b, c) = (
        f32::from(s[best - 1]),
        f32::from(s[best]),
        f32::from(s[best + 1]),
    );
    let den = a - 2.0 * b + c;
    if den <= 0.0 {
        best as f32
    } else {
        best as f32 + (a - c) / (2.0 * den)
    }
}

/// Disparities pixel `x` can search: its match must lie inside the right image.
#[inline(always)]
pub(super) fn searchable(x: usize, d: usize, p: SelectParams) -> usize {
    p.max_disp.min(d).min(x + 1)
}

/// One pixel's disparity from its sums `s` (its searchable disparities only): NaN when the
/// uniqueness test rejects it.
#[inline(always)]
pub(super) fn select_pixel(s: &[u16], p: SelectParams) -> f32 {
    let (best, unique) = wta(s, p.uniqueness);
    if !unique {
        f32::NAN
    } else if p.subpixel {
        parabola(s, best)
    } else {
        best as f32
    }
}

/// The right view's best cost and disparity for every x_r of one row, built from the left
/// view's sums: S(x, k) is a candidate of x_r = x − k. Stored mirrored (x_r at w − 1 − x_r), so
/// pixel x's candidates k = 0…n − 1 sit at w − 1 − x + k: a plain element-wise, branch-free
/// (vectorised) loop over its sums.
#[derive(Debug, Default)]
pub(super) struct RightView {
    cost: Vec<u16>,
    disp: Vec<u16>,
}

impl RightView {
    /// Empties the view for a row of width `w`.
    pub(super) fn reset(&mut self, w: usize) {
        self.cost.clear();
        self.cost.resize(w, u16::MAX);
        self.disp.clear();
        self.disp.resize(w, 0);
    }

    /// Offers pixel `x`'s sums `s` as candidates. Pixels may come in either order; the smallest
    /// disparity wins a tie either way: visited upwards (`ASCENDING`) an x_r meets its
    /// candidates in increasing k and keeps the first (strict <), downwards in decreasing k and
    /// keeps the last (≤).
    #[inline(always)]
    pub(super) fn offer<const ASCENDING: bool>(&mut self, s: &[u16], x: usize) {
        let m = self.cost.len() - 1 - x;
        let n = s.len();
        let (bc, bd) = (&mut self.cost[m..m + n], &mut self.disp[m..m + n]);
        for (k, ((c, dd), &v)) in bc.iter_mut().zip(bd.iter_mut()).zip(s).enumerate() {
            let better = if ASCENDING { v < *c } else { v <= *c };
            *c = if better { v } else { *c };
            *dd = if better { k as u16 } else { *dd };
        }
    }

    /// Rejects (NaN) every left disparity in `out` that the right view does not confirm within
    /// `p.lr_max_diff`.
    pub(super) fn check(&self, out: &mut [f32], p: SelectParams) {
        let w = self.disp.len();
        for (x, l) in out.iter_mut().enumerate().take(w) {
            if l.is_nan() {
                continue;
            }
            let xr = x as f32 - l.round();
            if xr < 0.0
                || (f32::from(self.disp[w - 1 - xr as usize]) - l.round()).abs() > p.lr_max_diff
            {
                *l = f32::NAN;
            }
        }
    }
}

/// [`select_pixel`], with the sums offered to the right view when the left–right check is on
/// (pixels visited right to left, as the single-pass mode's last path visits them).
#[inline(always)]
pub(super) fn select_descending(
    s: &[u16],
    x: usize,
    p: SelectParams,
    right: &mut RightView,
) -> f32 {
    if p.lr_max_diff >= 0.0 {
        right.offer::<false>(s, x);
    }
    select_pixel(s, p)
}

/// Selects one row: `row` holds W×D summed costs; writes W disparities (NaN where rejected).
pub fn select_row(row: &[u16], w: usize, d: usize, p: SelectParams, out: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        return unsafe { select_row_avx2(row, w, d, p, out) };
    }
    select_row_impl(row, w, d, p, out);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn select_row_avx2(row: &[u16], w: usize, d: usize, p: SelectParams, out: &mut [f32]) {
    select_row_impl(row, w, d, p, out);
}

#[inline(always)]
fn select_row_impl(row: &[u16], w: usize, d: usize, p: SelectParams, out: &mut [f32]) {
    let sums = |x: usize| &row[x * d..x * d + searchable(x, d, p)];
    for (x, o) in out.iter_mut().enumerate().take(w) {
        *o = select_pixel(sums(x), p);
    }
    if p.lr_max_diff < 0.0 {
        return;
    }
    let mut right = RightView::default();
    right.reset(w);
    for x in 0..w {
        right.offer::<true>(sums(x), x);
    }
    right.check(out, p);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wta_uniqueness_and_parabola() {
        let s = [10, 4, 6, 9, 5];
        let (b, u) = wta(&s, 10);
        assert_eq!(b, 1);
        // The best far cost is 5 (d = 4): 4·100 = 400 ≤ 5·90 = 450 → unique.
        assert!(u);
        assert!(!wta(&s, 25).1, "400 > 5·75 = 375");
        // Parabola through (0,10), (1,4), (2,6): vertex at 1 + (10−6)/(2·8) = 1.25.
        assert!((parabola(&s, 1) - 1.25).abs() < 1e-6);
        assert_eq!(parabola(&s, 0), 0.0);
    }

    #[test]
    fn left_right_check_rejects_inconsistent_pixels() {
        // w = 3, d = 2. Pixel 2 prefers d = 1 (→ x_r = 1); pixel 1 prefers d = 0 (→ x_r = 1).
        // x_r = 1 collects S(1, 0) = 5 and S(2, 1) = 1: its best is d = 1, so pixel 1 (d = 0)
        // fails the check and pixel 2 passes.
        let row = [0, 9, 5, 9, 9, 1];
        let mut out = [0f32; 3];
        select_row(
            &row,
            3,
            2,
            SelectParams {
                uniqueness: 0,
                lr_max_diff: 0.0,
                subpixel: false,
                max_disp: 2,
            },
            &mut out,
        );
        assert_eq!(out[2], 1.0);
        assert!(out[1].is_nan());
        assert_eq!(out[0], 0.0);
    }

    /// The test as it reads: the first minimum, then the smallest cost more than one
    /// disparity away from it.
    fn wta_direct(s: &[u16], uniqueness: u32) -> (usize, bool) {
        let bv = s.iter().copied().min().unwrap_or(u16::MAX);
        let best = s.iter().position(|&v| v == bv).unwrap_or(0);
        let far = (0..s.len())
            .filter(|&i| i.abs_diff(best) > 1)
            .map(|i| s[i])
            .min()
            .unwrap_or(u16::MAX);
        let unique = uniqueness == 0
            || far == u16::MAX
            || u32::from(bv) * 100 <= u32::from(far) * (100 - uniqueness);
        (best, unique)
    }

    /// Costs in a narrow range, so that ties (within and across lanes) are common.
    fn costs(n: usize, seed: u64, range: u64) -> Vec<u16> {
        let mut st = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (0..n)
            .map(|_| {
                st = st
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (100 + (st >> 33) % range) as u16
            })
            .collect()
    }

    #[test]
    fn one_pass_wta_equals_the_direct_test() {
        for n in [1, 2, 3, 15, 16, 17, 31, 32, 33, 47, 64, 70, 192] {
            for seed in 0..40 {
                for range in [3, 12, 400] {
                    let s = costs(n, seed, range);
                    for u in [0, 5, 10, 25] {
                        assert_eq!(wta(&s, u), wta_direct(&s, u), "n {n} seed {seed} {s:?}");
                    }
                }
            }
        }
        // The best at a lane's start and end, its neighbours in the lanes beside it.
        let mut s = vec![500u16; 48];
        s[16] = 100;
        s[15] = 101;
        s[17] = 101;
        s[40] = 105;
        assert_eq!(wta(&s, 5), wta_direct(&s, 5));
        // The far cost is 105 (d = 40), not the 101s beside the best: 100·100 > 105·95 but
        // 100·100 ≤ 105·96.
        assert_eq!(wta(&s, 5), (16, false));
        assert_eq!(wta(&s, 4), (16, true));
    }

    #[test]
    fn right_view_is_the_same_visited_either_way() {
        let (w, d) = (40, 16);
        let p = SelectParams {
            uniqueness: 0,
            lr_max_diff: 1.0,
            subpixel: false,
            max_disp: d,
        };
        for seed in 0..20 {
            let row = costs(w * d, seed, 4);
            let sums = |x: usize| &row[x * d..x * d + searchable(x, d, p)];
            let (mut up, mut down) = (RightView::default(), RightView::default());
            up.reset(w);
            down.reset(w);
            for x in 0..w {
                up.offer::<true>(sums(x), x);
            }
            for x in (0..w).rev() {
                down.offer::<false>(sums(x), x);
            }
            assert_eq!(
                (&up.cost, &up.disp),
                (&down.cost, &down.disp),
                "seed {seed}"
            );
        }
    }
}
