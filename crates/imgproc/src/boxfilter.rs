//! Box mean over a (2r+1)² window, clipped at the borders and normalised by the number of
//! pixels actually inside (He et al.'s `boxfilter(I) ./ boxfilter(ones)`).

use rayon::prelude::*;

/// Mean of `src` (w×h) over the window of radius `r` around each pixel.
pub fn box_mean(src: &[f32], w: usize, h: usize, r: usize) -> Vec<f32> {
    assert_eq!(src.len(), w * h);
    // Horizontal running sums in f64, so long rows do not lose precision.
    let mut tmp = vec![0f64; w * h];
    tmp.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        let s = &src[y * w..(y + 1) * w];
        let mut prefix = vec![0f64; w + 1];
        for x in 0..w {
            prefix[x + 1] = prefix[x] + f64::from(s[x]);
        }
        for (x, out) in row.iter_mut().enumerate() {
            let lo = x.saturating_sub(r);
            let hi = (x + r + 1).min(w);
            *out = prefix[hi] - prefix[lo];
        }
    });
    // Column prefix sums of the row sums: each output is then two lookups.
    let mut prefix = vec![0f64; (h + 1) * w];
    for y in 0..h {
        let (done, next) = prefix.split_at_mut((y + 1) * w);
        let prev = &done[y * w..];
        for x in 0..w {
            next[x] = prev[x] + tmp[y * w + x];
        }
    }
    let mut out = vec![0f32; w * h];
    out.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        let lo = y.saturating_sub(r);
        let hi = (y + r + 1).min(h);
        let ny = (hi - lo) as f64;
        for (x, o) in row.iter_mut().enumerate() {
            let acc = prefix[hi * w + x] - prefix[lo * w + x];
            let nx = ((x + r + 1).min(w) - x.saturating_sub(r)) as f64;
            *o = (acc / (nx * ny)) as f32;
        }
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_brute_force_including_borders() {
        let (w, h, r) = (7, 5, 2);
        let src: Vec<f32> = (0..w * h).map(|i| ((i * 37) % 11) as f32).collect();
        let got = box_mean(&src, w, h, r);
        for y in 0..h {
            for x in 0..w {
                let (mut s, mut n) = (0.0, 0.0);
                for yy in y.saturating_sub(r)..(y + r + 1).min(h) {
                    for xx in x.saturating_sub(r)..(x + r + 1).min(w) {
                        s += src[yy * w + xx];
                        n += 1.0;
                    }
                }
                assert!((got[y * w + x] - s / n).abs() < 1e-5);
            }
        }
    }
}
