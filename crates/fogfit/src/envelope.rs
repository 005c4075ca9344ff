//! The airlight and β from the foggy image alone where no pixel is opaque (no sky): the
//! distribution of the foggy values against distance.
//!
//! Within a thin slice of distance the transmission T is one number, so the scattering model
//! maps the scene's colours affinely: every quantile of the foggy values in the slice is
//! `Q_I(z) = A + (Q_J − A)·T(z)`. Where the scene's colour distribution does not change with
//! distance (Q_J the same in every slice), each quantile curve is the same exponential
//! towards A, and all of them meet at A as T → 0: the spread between the curves fixes β
//! (it falls as T), and where they converge fixes A, without seeing an opaque pixel.
//!
//! The fit: pixels in equal-count distance bins, five quantiles per channel per bin; for a
//! trial β, per channel the airlight A ∈ [0, 1] and the quantiles' `Q_J = A + D ∈ [0, 1]` by
//! least squares (convex in A, so a golden-section search with D in closed form), and β
//! minimising the summed residual (log-spaced grid, then golden section).

use crate::estimate::{BETA_RANGE, GRID, grid};

/// Quantile levels of the foggy values in each bin.
const LEVELS: [f64; 5] = [0.1, 0.3, 0.5, 0.7, 0.9];
/// Distance bins at most, and the fewest pixels a bin holds.
const BINS: usize = 16;
const MIN_PER_BIN: usize = 24;

/// Per bin: its median distance and the quantiles `[channel][level]`.
pub(crate) struct Bins {
    z: Vec<f64>,
    q: Vec<Vec<[f64; LEVELS.len()]>>,
}

fn quantile(sorted: &[f64], p: f64) -> f64 {
    let x = (sorted.len() - 1) as f64 * p;
    let (i, f) = (x.floor() as usize, x - x.floor());
    let j = (i + 1).min(sorted.len() - 1);
    sorted[i] + (sorted[j] - sorted[i]) * f
}

/// Bins of the pixels `idx` (finite distances `z`, values `i` with `c` channels); `None` when
/// there are too few pixels for 6 bins.
pub(crate) fn bins(z: &[f64], i: &[f64], c: usize, idx: &[usize]) -> Option<Bins> {
    let mut order: Vec<usize> = idx.iter().copied().filter(|&p| z[p].is_finite()).collect();
    let nb = (order.len() / MIN_PER_BIN).min(BINS);
    if nb < 6 {
        return None;
    }
    order.sort_by(|&a, &b| z[a].total_cmp(&z[b]).then(a.cmp(&b)));
    let mut out = Bins {
        z: Vec::with_capacity(nb),
        q: vec![Vec::with_capacity(nb); c],
    };
    for b in 0..nb {
        let part = &order[b * order.len() / nb..(b + 1) * order.len() / nb];
        let mut zs: Vec<f64> = part.iter().map(|&p| z[p]).collect();
        zs.sort_by(f64::total_cmp);
        out.z.push(quantile(&zs, 0.5));
        for (k, qk) in out.q.iter_mut().enumerate() {
            let mut v: Vec<f64> = part.iter().map(|&p| i[p * c + k]).collect();
            v.sort_by(f64::total_cmp);
            qk.push(LEVELS.map(|l| quantile(&v, l)));
        }
    }
    Some(out)
}

/// For transmissions `t` (one per bin) and one channel's quantiles, the residual at airlight
/// `a`: each level's `D` is the least-squares slope through `a`, kept within `[−a, 1 − a]`.
fn residual_at(t: &[f64], q: &[[f64; LEVELS.len()]], a: f64, levels: &[usize]) -> f64 {
    let tt: f64 = t.iter().map(|v| v * v).sum();
    let mut r = 0.0;
    for &l in levels {
        let tq: f64 = t.iter().zip(q).map(|(tb, qb)| tb * (qb[l] - a)).sum();
        let d = if tt > 0.0 { tq / tt } else { 0.0 }.clamp(-a, 1.0 - a);
        r += t
            .iter()
            .zip(q)
            .map(|(tb, qb)| (qb[l] - a - d * tb).powi(2))
            .sum::<f64>();
    }
    r
}

/// Golden-section minimum of a unimodal `f` on [lo, hi] after `steps` steps (each shrinks the
/// bracket by 0.618: 30 steps to 5e-7 of it, 60 to 3e-13): the bracket's middle and f there.
pub(crate) fn golden(mut lo: f64, mut hi: f64, steps: usize, f: impl Fn(f64) -> f64) -> (f64, f64) {
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let (mut x1, mut x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..steps {
        if f1 < f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - g * (hi - lo);
            f1 = f(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + g * (hi - lo);
            f2 = f(x2);
        }
    }
    let x = (lo + hi) / 2.0;
    (x, f(x))
}

/// The airlight per channel and the summed residual at β, over the quantile `levels`.
fn airlight_at(b: &Bins, beta: f64, levels: &[usize]) -> (Vec<f64>, f64) {
    let t: Vec<f64> = b.z.iter().map(|z| (-beta * z).exp()).collect();
    let mut total = 0.0;
    let a =
        b.q.iter()
            .map(|q| {
                let (a, r) = golden(0.0, 1.0, 60, |a| residual_at(&t, q, a, levels));
                total += r;
                a
            })
            .collect();
    (a, total)
}

/// Every quantile level, the dark ones and the bright ones: fits on the two halves agree
/// where the scene's colours do not change with distance, and their disagreement measures
/// how far they do.
pub(crate) const ALL: [usize; 5] = [0, 1, 2, 3, 4];
pub(crate) const DARK: [usize; 2] = [0, 1];
pub(crate) const BRIGHT: [usize; 2] = [3, 4];

impl Bins {
    /// The nearer (`far` false) or farther half of the bins: fits on the two agree where the
    /// scene's colours do not change with distance.
    pub(crate) fn half(&self, far: bool) -> Bins {
        let m = self.z.len() / 2;
        let r = if far { m..self.z.len() } else { 0..m };
        Bins {
            z: self.z[r.clone()].to_vec(),
            q: self.q.iter().map(|q| q[r.clone()].to_vec()).collect(),
        }
    }
}

/// β and the airlight per channel from the bins' quantile `levels`, and the RMS residual.
pub(crate) fn fit_bins(b: &Bins, levels: &[usize]) -> (f64, Vec<f64>, f64) {
    let cost = |lb: f64| airlight_at(b, lb.exp(), levels).1;
    let best = (0..GRID)
        .map(|k| (k, cost(grid(k).ln())))
        .min_by(|x, y| x.1.total_cmp(&y.1))
        .map_or(0, |x| x.0);
    let (lo, hi) = (
        grid(best.saturating_sub(1)).ln(),
        grid((best + 1).min(GRID - 1)).ln(),
    );
    let (lb, _) = golden(lo, hi, 60, cost);
    let beta = lb.exp().clamp(BETA_RANGE.0, BETA_RANGE.1);
    let (a, r) = airlight_at(b, beta, levels);
    let n = (b.z.len() * levels.len() * b.q.len()) as f64;
    (beta, a, (r / n).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_quantile_curves_give_back_beta_and_the_airlight() {
        // Quantiles of a scene whose colours are the same at every distance, fogged exactly.
        let (beta, a) = (0.4, 0.8);
        let z: Vec<f64> = (0..12).map(|k| 1.0 + 0.35 * f64::from(k)).collect();
        let qj = [0.05, 0.2, 0.4, 0.6, 0.9];
        let q = vec![
            z.iter()
                .map(|zz| {
                    let t = (-beta * zz).exp();
                    qj.map(|j| a + (j - a) * t)
                })
                .collect(),
        ];
        let bins = Bins { z, q };
        let (b, air, rms) = fit_bins(&bins, &ALL);
        assert!((b - beta).abs() < 1e-4, "β {b}");
        assert!((air[0] - a).abs() < 1e-4, "A {air:?}");
        assert!(rms < 1e-6, "{rms}");
        // Exact curves: the dark and the bright levels alone say the same.
        for half in [&DARK[..], &BRIGHT[..]] {
            let (bh, ah, _) = fit_bins(&bins, half);
            assert!(
                (bh - beta).abs() < 1e-3 && (ah[0] - a).abs() < 1e-3,
                "{bh} {ah:?}"
            );
        }
    }
}
