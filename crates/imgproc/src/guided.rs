//! The guided filter (He, Sun & Tang, ECCV 2010 / TPAMI 2013): an edge-preserving smoothing of
//! `p` that follows the edges of a guide image. The colour version solves a 3×3 system per pixel.

use crate::boxfilter::box_mean;

fn mul(a: &[f32], b: &[f32]) -> Vec<f32> {
    a.iter().zip(b).map(|(x, y)| x * y).collect()
}

/// Guided filter of `p` with a one-channel guide `i`, radius `r`, regulariser `eps`.
pub fn guided_filter_gray(
    i: &[f32],
    p: &[f32],
    w: usize,
    h: usize,
    r: usize,
    eps: f32,
) -> Vec<f32> {
    let mean_i = box_mean(i, w, h, r);
    let mean_p = box_mean(p, w, h, r);
    let corr_ip = box_mean(&mul(i, p), w, h, r);
    let corr_ii = box_mean(&mul(i, i), w, h, r);
    let n = w * h;
    let mut a = vec![0f32; n];
    let mut b = vec![0f32; n];
    for k in 0..n {
        let var = corr_ii[k] - mean_i[k] * mean_i[k];
        let cov = corr_ip[k] - mean_i[k] * mean_p[k];
        a[k] = cov / (var + eps);
        b[k] = mean_p[k] - a[k] * mean_i[k];
    }
    let ma = box_mean(&a, w, h, r);
    let mb = box_mean(&b, w, h, r);
    (0..n).map(|k| ma[k] * i[k] + mb[k]).collect()
}

/// Guided filter of `p` with an interleaved RGB guide (`rgb.len() == 3·w·h`).
pub fn guided_filter_color(
    rgb: &[f32],
    p: &[f32],
    w: usize,
    h: usize,
    r: usize,
    eps: f32,
) -> Vec<f32> {
    let n = w * h;
    assert_eq!(rgb.len(), 3 * n);
    let ch: Vec<Vec<f32>> = (0..3)
        .map(|c| rgb.iter().skip(c).step_by(3).copied().collect())
        .collect();
    let mean: Vec<Vec<f32>> = ch.iter().map(|c| box_mean(c, w, h, r)).collect();
    let mean_p = box_mean(p, w, h, r);
    let mean_ip: Vec<Vec<f32>> = ch.iter().map(|c| box_mean(&mul(c, p), w, h, r)).collect();
    let pairs = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];
    let corr: Vec<Vec<f32>> = pairs
        .iter()
        .map(|&(a, b)| box_mean(&mul(&ch[a], &ch[b]), w, h, r))
        .collect();
    let mut coef = [vec![0f32; n], vec![0f32; n], vec![0f32; n]];
    let mut b = vec![0f32; n];
    for k in 0..n {
        let m = [
            f64::from(mean[0][k]),
            f64::from(mean[1][k]),
            f64::from(mean[2][k]),
        ];
        let cov_ip: [f64; 3] =
            std::array::from_fn(|c| f64::from(mean_ip[c][k]) - m[c] * f64::from(mean_p[k]));
        let s = |idx: usize, a: usize, bb: usize| f64::from(corr[idx][k]) - m[a] * m[bb];
        let e = f64::from(eps);
        let (rr, rg, rb, gg, gb, bbv) = (
            s(0, 0, 0) + e,
            s(1, 0, 1),
            s(2, 0, 2),
            s(3, 1, 1) + e,
            s(4, 1, 2),
            s(5, 2, 2) + e,
        );
        // Inverse of the symmetric 3×3 covariance by cofactors.
        let inv = [
            gg * bbv - gb * gb,
            gb * rb - rg * bbv,
            rg * gb - gg * rb,
            rr * bbv - rb * rb,
            rb * rg - rr * gb,
            rr * gg - rg * rg,
        ];
        let det = inv[0] * rr + inv[1] * rg + inv[2] * rb;
        let a = [
            (cov_ip[0] * inv[0] + cov_ip[1] * inv[1] + cov_ip[2] * inv[2]) / det,
            (cov_ip[0] * inv[1] + cov_ip[1] * inv[3] + cov_ip[2] * inv[4]) / det,
            (cov_ip[0] * inv[2] + cov_ip[1] * inv[4] + cov_ip[2] * inv[5]) / det,
        ];
        for c in 0..3 {
            coef[c][k] = a[c] as f32;
        }
        b[k] = (f64::from(mean_p[k]) - a[0] * m[0] - a[1] * m[1] - a[2] * m[2]) as f32;
    }
    let ma: Vec<Vec<f32>> = coef.iter().map(|c| box_mean(c, w, h, r)).collect();
    let mb = box_mean(&b, w, h, r);
    (0..n)
        .map(|k| ma[0][k] * ch[0][k] + ma[1][k] * ch[1][k] + ma[2][k] * ch[2][k] + mb[k])
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_input_is_unchanged_and_edges_survive() {
        let (w, h) = (16, 8);
        let p = vec![0.3f32; w * h];
        let g: Vec<f32> = (0..w * h)
            .map(|i| if i % w < 8 { 0.0 } else { 1.0 })
            .collect();
        let out = guided_filter_gray(&g, &p, w, h, 3, 1e-3);
        assert!(out.iter().all(|v| (v - 0.3).abs() < 1e-5));
        // Filtering the guide itself with a small eps keeps the step edge sharp.
        let out = guided_filter_gray(&g, &g, w, h, 3, 1e-4);
        assert!(
            out[3 * w + 7] < 0.05 && out[3 * w + 8] > 0.95,
            "{} {}",
            out[3 * w + 7],
            out[3 * w + 8]
        );
        let rgb: Vec<f32> = g.iter().flat_map(|&v| [v, v * 0.5, 1.0 - v]).collect();
        let out = guided_filter_color(&rgb, &g, w, h, 3, 1e-4);
        assert!(out[3 * w + 7] < 0.05 && out[3 * w + 8] > 0.95);
        let flat = guided_filter_color(&rgb, &p, w, h, 3, 1e-3);
        assert!(flat.iter().all(|v| (v - 0.3).abs() < 1e-4));
    }
}
