//! Per-pixel disparity errors over a mask, accumulated in one pass.

/// The prediction as a protocol scores it: NaN and ±inf become 0 (an invalid prediction is a
/// prediction of zero disparity, so it counts as an error wherever the GT is not tiny).
pub fn scored(p: f32) -> f32 {
    if p.is_finite() { p } else { 0.0 }
}

/// Sums over the pixels of one image where a mask holds.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Accum {
    /// Pixels accumulated.
    pub n: f64,
    /// Sum of |pred − gt|, pixels.
    pub sum_abs: f64,
    /// Sum of (pred − gt)², pixels².
    pub sum_sq: f64,
    /// Counts of |err| > τ for each threshold of the accumulator's list.
    pub bad: Vec<f64>,
    /// Counts of KITTI 2015 outliers: |err| > 3 and |err| > 5 % of |gt|.
    pub d1: f64,
}

impl Accum {
    /// Empty sums with `thresholds` bad-τ counters.
    pub fn new(thresholds: usize) -> Self {
        Accum {
            bad: vec![0.0; thresholds],
            ..Default::default()
        }
    }

    /// Adds one pixel against `thresholds`; `pred` is taken as given, so pass it through
    /// [`scored`] first, as [`accumulate`] does.
    #[inline]
    pub fn add(&mut self, pred: f32, gt: f32, thresholds: &[f32]) {
        let e = (pred - gt).abs();
        self.n += 1.0;
        self.sum_abs += f64::from(e);
        self.sum_sq += f64::from(e) * f64::from(e);
        for (b, &t) in self.bad.iter_mut().zip(thresholds) {
            if e > t {
                *b += 1.0;
            }
        }
        // The devkit's exact test, division included (rounding at the 5 % boundary matters).
        if e > 3.0 && e / gt.abs() > 0.05 {
            self.d1 += 1.0;
        }
    }

    /// Adds another image's sums (same thresholds), as pooled protocols do.
    pub fn merge(&mut self, o: &Accum) {
        self.n += o.n;
        self.sum_abs += o.sum_abs;
        self.sum_sq += o.sum_sq;
        for (a, b) in self.bad.iter_mut().zip(&o.bad) {
            *a += b;
        }
        self.d1 += o.d1;
    }

    /// Mean absolute error (EPE); NaN when empty.
    pub fn epe(&self) -> f64 {
        self.sum_abs / self.n
    }

    /// Root-mean-square error, pixels (NaN over no pixel).
    pub fn rms(&self) -> f64 {
        (self.sum_sq / self.n).sqrt()
    }

    /// Share of pixels over the `i`-th threshold, in [0, 1].
    pub fn bad_rate(&self, i: usize) -> f64 {
        self.bad[i] / self.n
    }

    /// Share of KITTI 2015 outliers, in [0, 1].
    pub fn d1_rate(&self) -> f64 {
        self.d1 / self.n
    }
}

/// Accumulates `pred` against `gt` over pixels where `keep(i, gt_i)` holds, in one pass split
/// into parallel chunks. The result does not depend on the thread count: chunks are fixed and
/// merged in order. At most 8 thresholds.
pub fn accumulate(
    pred: &[f32],
    gt: &[f32],
    thresholds: &[f32],
    keep: impl Fn(usize, f32) -> bool + Sync,
) -> Accum {
    use rayon::prelude::*;
    const CHUNK: usize = 1 << 15;
    assert!(thresholds.len() <= 8, "at most 8 thresholds");
    let parts: Vec<Accum> = pred
        .par_chunks(CHUNK)
        .zip(gt.par_chunks(CHUNK))
        .enumerate()
        .map(|(c, (pc, gc))| {
            // Integer counters and an f64 sum per chunk; `Accum::add` semantics, fewer
            // conversions in the loop.
            let (mut n, mut d1) = (0u64, 0u64);
            let mut bad = [0u64; 8];
            let (mut sum_abs, mut sum_sq) = (0f64, 0f64);
            let nt = thresholds.len();
            for (j, (&p, &g)) in pc.iter().zip(gc).enumerate() {
                if !keep(c * CHUNK + j, g) {
                    continue;
                }
                let e = (scored(p) - g).abs();
                n += 1;
                let ed = f64::from(e);
                sum_abs += ed;
                sum_sq += ed * ed;
                for (b, &t) in bad.iter_mut().zip(&thresholds[..nt]) {
                    *b += u64::from(e > t);
                }
                d1 += u64::from(e > 3.0 && e / g.abs() > 0.05);
            }
            let mut a = Accum::new(thresholds.len());
            a.n = n as f64;
            a.sum_abs = sum_abs;
            a.sum_sq = sum_sq;
            a.d1 = d1 as f64;
            for (dst, src) in a.bad.iter_mut().zip(&bad) {
                *dst = *src as f64;
            }
            a
        })
        .collect();
    let mut a = Accum::new(thresholds.len());
    for p in &parts {
        a.merge(p);
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_derived_map() {
        // errors 0.5, 1.5, 4, 10 (gt 100: 10 % > 5 %), NaN prediction on gt 2 → error 2.
        let gt = [1.0, 2.0, 10.0, 100.0, 2.0, f32::NAN];
        let pred = [1.5, 0.5, 14.0, 110.0, f32::NAN, 3.0];
        let a = accumulate(&pred, &gt, &[1.0, 3.0], |_, g| g.is_finite());
        assert_eq!(a.n, 5.0);
        assert!((a.epe() - (0.5 + 1.5 + 4.0 + 10.0 + 2.0) / 5.0).abs() < 1e-12);
        assert_eq!(a.bad, vec![4.0, 2.0]);
        assert_eq!(a.d1, 2.0, "4 px on 10 (40 %) and 10 px on 100 (10 %)");
        let r = (0.25f64 + 2.25 + 16.0 + 100.0 + 4.0) / 5.0;
        assert!((a.rms() - r.sqrt()).abs() < 1e-12);
        // 3.0 exactly is not an outlier (strict >).
        let b = accumulate(&[13.0], &[10.0], &[3.0], |_, _| true);
        assert_eq!((b.bad[0], b.d1), (0.0, 0.0));
    }
}
