//! Disparity selection from the aggregated costs of one row: winner-takes-all, uniqueness ratio,
//! sub-pixel parabola fit, and the left–right check against the right view's disparities taken
//! from the same costs (D_R(x_r) = argmin_d S(x_r + d, d)).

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

/// Best disparity of `s` (the first minimum), and whether it passes the uniqueness test.
#[inline(always)]
fn wta(s: &[u16], uniqueness: u32) -> (usize, bool) {
    let bv = s.iter().copied().min().unwrap_or(u16::MAX);
    // First index holding the minimum: chunk-wise so the comparisons vectorise.
    let chunk = s.chunks(16).position(|c| c.contains(&bv)).unwrap_or(0);
    let best = chunk * 16 + s[chunk * 16..].iter().position(|&v| v == bv).unwrap_or(0);
    if uniqueness == 0 {
        return (best, true);
    }
    // The smallest cost more than one disparity away from the best.
    let lo = s[..best.saturating_sub(1)]
        .iter()
        .copied()
        .min()
        .unwrap_or(u16::MAX);
    let hi = s
        .get(best + 2..)
        .map_or(u16::MAX, |r| r.iter().copied().min().unwrap_or(u16::MAX));
    let far = lo.min(hi);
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
    for x in 0..w {
        // Only disparities whose match lies inside the right image.
        let n = p.max_disp.min(d).min(x + 1);
        let s = &row[x * d..x * d + n];
        let (best, unique) = wta(s, p.uniqueness);
        out[x] = if !unique {
            f32::NAN
        } else if p.subpixel {
            parabola(s, best)
        } else {
            best as f32
        };
    }
    if p.lr_max_diff < 0.0 {
        return;
    }
    // Right view: S(x, k) is a candidate of x_r = x − k. Scanning x upwards meets each x_r's
    // candidates in increasing k, so a strict < keeps the smallest disparity on ties. The best
    // costs are stored mirrored (x_r at w − 1 − x_r), so pixel x's candidates k = 0…n − 1 sit
    // at w − 1 − x + k: a plain element-wise, branch-free (vectorised) loop over s.
    let mut best_cost = vec![u16::MAX; w];
    let mut best_d = vec![0u16; w];
    for x in 0..w {
        let n = p.max_disp.min(d).min(x + 1);
        let s = &row[x * d..x * d + n];
        let m = w - 1 - x;
        let (bc, bd) = (&mut best_cost[m..m + n], &mut best_d[m..m + n]);
        for (k, ((c, dd), &v)) in bc.iter_mut().zip(bd.iter_mut()).zip(s).enumerate() {
            let better = v < *c;
            *c = if better { v } else { *c };
            *dd = if better { k as u16 } else { *dd };
        }
    }
    best_d.reverse();
    for (x, l) in out.iter_mut().enumerate().take(w) {
        if l.is_nan() {
            continue;
        }
        let xr = x as f32 - l.round();
        if xr < 0.0 || (f32::from(best_d[xr as usize]) - l.round()).abs() > p.lr_max_diff {
            *l = f32::NAN;
        }
    }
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
}
