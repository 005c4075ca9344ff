//! Resampling of interleaved planes to another size: a separable triangle (bilinear) filter
//! whose support widens with the shrink factor, so a downscale averages every source pixel
//! instead of skipping rows (PIL's "bilinear"; OpenCV's INTER_LINEAR equals it when enlarging),
//! and nearest sampling for maps whose values must not mix (disparity across an occlusion edge).
//!
//! Pixel centres sit at half-integers in both grids (`x_src = (x_dst + ½)·w_src/w_dst − ½`).
//! A NaN or infinite source value spreads to every output it touches, so an invalid input pixel
//! never turns into a plausible number.

use rayon::prelude::*;

/// The taps of one output coordinate: first source index and its weights (summing to 1).
struct Taps {
    start: usize,
    weights: Vec<f32>,
}

fn taps(n_in: usize, n_out: usize) -> Vec<Taps> {
    let scale = n_in as f64 / n_out as f64;
    // Enlarging keeps the unit triangle; shrinking stretches it over `scale` source pixels.
    let support = scale.max(1.0);
    (0..n_out)
        .map(|o| {
            let centre = (o as f64 + 0.5) * scale - 0.5;
            let lo = (centre - support).floor().max(0.0) as usize;
            let hi = ((centre + support).ceil() as usize).min(n_in - 1);
            let mut w: Vec<f64> = (lo..=hi)
                .map(|i| (1.0 - (i as f64 - centre).abs() / support).max(0.0))
                .collect();
            // Zero-weight taps at the ends would still carry a NaN (0·NaN = NaN): drop them.
            let mut lo = lo;
            while w.len() > 1 && w[0] == 0.0 {
                w.remove(0);
                lo += 1;
            }
            while w.len() > 1 && w[w.len() - 1] == 0.0 {
                w.pop();
            }
            let hi = lo + w.len() - 1;
            let sum: f64 = w.iter().sum();
            if sum <= 0.0 {
                // Only at the border with n_in = 1: take the nearest pixel.
                w = vec![0.0; hi - lo + 1];
                let near = centre.round().clamp(lo as f64, hi as f64) as usize;
                w[near - lo] = 1.0;
            } else {
                w.iter_mut().for_each(|x| *x /= sum);
            }
            Taps {
                start: lo,
                weights: w.into_iter().map(|x| x as f32).collect(),
            }
        })
        .collect()
}

/// Resamples a `width × height × channels` interleaved plane to `new_w × new_h` with the
/// triangle filter. Sizes of 0 give an empty plane.
pub fn resize_bilinear(
    src: &[f32],
    width: usize,
    height: usize,
    channels: usize,
    new_w: usize,
    new_h: usize,
) -> Vec<f32> {
    assert_eq!(src.len(), width * height * channels, "plane size");
    if new_w == 0 || new_h == 0 || width == 0 || height == 0 {
        return Vec::new();
    }
    let c = channels;
    let tx = taps(width, new_w);
    let ty = taps(height, new_h);
    // Horizontal pass over every source row, then vertical.
    let mut mid = vec![0f32; new_w * height * c];
    mid.par_chunks_mut(new_w * c)
        .enumerate()
        .for_each(|(y, out)| {
            let row = &src[y * width * c..(y + 1) * width * c];
            for (x, t) in tx.iter().enumerate() {
                for k in 0..c {
                    let mut acc = 0f32;
                    for (j, &w) in t.weights.iter().enumerate() {
                        acc += w * row[(t.start + j) * c + k];
                    }
                    out[x * c + k] = acc;
                }
            }
        });
    let mut out = vec![0f32; new_w * new_h * c];
    out.par_chunks_mut(new_w * c)
        .enumerate()
        .for_each(|(y, row)| {
            let t = &ty[y];
            for (j, &w) in t.weights.iter().enumerate() {
                let src_row = &mid[(t.start + j) * new_w * c..(t.start + j + 1) * new_w * c];
                for (o, &s) in row.iter_mut().zip(src_row) {
                    *o += w * s;
                }
            }
        });
    out
}

/// Resamples a single-channel plane by taking, for each output pixel, the source pixel whose
/// centre is nearest (values are copied, never mixed).
pub fn resize_nearest(
    src: &[f32],
    width: usize,
    height: usize,
    new_w: usize,
    new_h: usize,
) -> Vec<f32> {
    assert_eq!(src.len(), width * height, "plane size");
    if new_w == 0 || new_h == 0 || width == 0 || height == 0 {
        return Vec::new();
    }
    let pick = |o: usize, n_in: usize, n_out: usize| {
        let c = (o as f64 + 0.5) * n_in as f64 / n_out as f64;
        (c.floor() as usize).min(n_in - 1)
    };
    let xs: Vec<usize> = (0..new_w).map(|x| pick(x, width, new_w)).collect();
    let mut out = vec![0f32; new_w * new_h];
    out.par_chunks_mut(new_w).enumerate().for_each(|(y, row)| {
        let sy = pick(y, height, new_h);
        let src_row = &src[sy * width..(sy + 1) * width];
        for (o, &sx) in row.iter_mut().zip(&xs) {
            *o = src_row[sx];
        }
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn halving_averages_each_two_by_two_block_with_its_neighbours() {
        // Shrinking 4 → 2: output centre 0 sits at source 0.5, support 2 px: taps at −0.5…2.5
        // with weights 1 − |i − 0.5|/2 over i = 0, 1, 2 → 0.75, 0.75, 0.25, normalised 3/7,
        // 3/7, 1/7.
        let src = [0.0, 7.0, 14.0, 21.0];
        let out = resize_bilinear(&src, 4, 1, 1, 2, 1);
        let want0 = (3.0 * 0.0 + 3.0 * 7.0 + 14.0) / 7.0;
        let want1 = (7.0 + 3.0 * 14.0 + 3.0 * 21.0) / 7.0;
        assert!((out[0] - want0).abs() < 1e-5, "{out:?}");
        assert!((out[1] - want1).abs() < 1e-5, "{out:?}");
    }

    #[test]
    fn doubling_interpolates_linearly_between_centres() {
        // 2 → 4: output centres at source −0.25, 0.25, 0.75, 1.25 (edges clamped).
        let out = resize_bilinear(&[0.0, 4.0], 2, 1, 1, 4, 1);
        assert_eq!(out, vec![0.0, 1.0, 3.0, 4.0]);
    }

    #[test]
    fn constant_planes_stay_constant_and_channels_stay_apart() {
        let src: Vec<f32> = (0..5 * 3).flat_map(|_| [0.2, 0.5, 0.9]).collect();
        let out = resize_bilinear(&src, 5, 3, 3, 7, 2);
        assert_eq!(out.len(), 7 * 2 * 3);
        for p in out.chunks(3) {
            assert!((p[0] - 0.2).abs() < 1e-6 && (p[1] - 0.5).abs() < 1e-6);
            assert!((p[2] - 0.9).abs() < 1e-6);
        }
    }

    #[test]
    fn nan_spreads_instead_of_becoming_a_value() {
        let out = resize_bilinear(&[1.0, f32::NAN, 1.0, 1.0], 4, 1, 1, 2, 1);
        assert!(out[0].is_nan() && out[1].is_nan());
    }

    #[test]
    fn nearest_copies_values() {
        let src = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        // One output row's centre falls on source row 1's top edge: row 1 is taken.
        assert_eq!(
            resize_nearest(&src, 3, 2, 6, 1),
            vec![4.0, 4.0, 5.0, 5.0, 6.0, 6.0]
        );
        assert_eq!(resize_nearest(&src, 3, 2, 2, 2), vec![1.0, 3.0, 4.0, 6.0]);
    }
}
