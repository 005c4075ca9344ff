//! Post-processing of disparity maps (NaN = invalid): OpenCV's speckle filter and a 3×3 median
//! over valid pixels.

use rayon::prelude::*;

/// Invalidates connected regions (4-neighbours differing by ≤ `max_diff`) of at most
/// `max_size` pixels, as OpenCV's `filterSpeckles` does.
pub fn filter_speckles(d: &mut [f32], w: usize, h: usize, max_size: usize, max_diff: f32) {
    if max_size == 0 {
        return;
    }
    let mut label = vec![0u32; w * h];
    let mut next = 1u32;
    let mut stack = Vec::new();
    let mut region = Vec::new();
    for start in 0..w * h {
        if label[start] != 0 || d[start].is_nan() {
            continue;
        }
        label[start] = next;
        stack.push(start);
        region.clear();
        while let Some(p) = stack.pop() {
            region.push(p);
            let (x, y) = (p % w, p / w);
            let v = d[p];
            let mut visit = |q: usize| {
                if label[q] == 0 && !d[q].is_nan() && (d[q] - v).abs() <= max_diff {
                    label[q] = next;
                    stack.push(q);
                }
            };
            if x > 0 {
                visit(p - 1);
            }
            if x + 1 < w {
                visit(p + 1);
            }
            if y > 0 {
                visit(p - w);
            }
            if y + 1 < h {
                visit(p + w);
            }
        }
        if region.len() <= max_size {
            for &p in &region {
                d[p] = f32::NAN;
            }
        }
        next += 1;
    }
}

/// 3×3 median of the valid pixels around each valid pixel (invalid pixels stay invalid). Of an
/// even count the upper median; values are ordered as `f32::total_cmp` orders them.
pub fn median3(d: &[f32], w: usize, h: usize) -> Vec<f32> {
    let mut out = d.to_vec();
    out.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        let mut buf = [0f32; 9];
        for (x, o) in row.iter_mut().enumerate() {
            if d[y * w + x].is_nan() {
                continue;
            }
            let mut n = 0;
            for yy in y.saturating_sub(1)..(y + 2).min(h) {
                for xx in x.saturating_sub(1)..(x + 2).min(w) {
                    let v = d[yy * w + xx];
                    if !v.is_nan() {
                        buf[n] = v;
                        n += 1;
                    }
                }
            }
            *o = if n == 9 {
                median9(&buf)
            } else {
                let (_, m, _) = buf[..n].select_nth_unstable_by(n / 2, f32::total_cmp);
                *m
            };
        }
    });
    out
}

/// `f32::total_cmp`'s order as a plain integer order.
#[inline(always)]
fn total_key(v: f32) -> i32 {
    let b = v.to_bits() as i32;
    b ^ (((b >> 31) as u32) >> 1) as i32
}

#[inline(always)]
fn from_total_key(k: i32) -> f32 {
    f32::from_bits((k ^ (((k >> 31) as u32) >> 1) as i32) as u32)
}

/// The median of 9 values by Paeth's 19 compare-exchanges (as in Devillard's `opt_med9`), on
/// integer keys: branch-free, and the same value `select_nth_unstable_by(4, total_cmp)` picks.
#[inline(always)]
fn median9(v: &[f32; 9]) -> f32 {
    let mut p = v.map(total_key);
    let mut sort = |a: usize, b: usize| {
        let (x, y) = (p[a], p[b]);
        p[a] = x.min(y);
        p[b] = x.max(y);
    };
    for (a, b) in [
        (1, 2),
        (4, 5),
        (7, 8),
        (0, 1),
        (3, 4),
        (6, 7),
        (1, 2),
        (4, 5),
        (7, 8),
        (0, 3),
        (5, 8),
        (4, 7),
        (3, 6),
        (1, 4),
        (2, 5),
        (4, 7),
        (4, 2),
        (6, 4),
        (4, 2),
    ] {
        sort(a, b);
    }
    from_total_key(p[4])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_islands_go_large_regions_stay() {
        let n = f32::NAN;
        #[rustfmt::skip]
        let mut d = vec![
            1.0, 1.0, 1.0, 1.0,
            1.0, 9.0, 1.0, 1.0,
            1.0, 1.0, 1.0, n,
        ];
        filter_speckles(&mut d, 4, 3, 2, 1.0);
        assert!(d[5].is_nan(), "a 1-pixel island of 9 is a speckle");
        assert_eq!(d.iter().filter(|v| !v.is_nan()).count(), 10);
        let m = median3(&[1.0, 2.0, 3.0, 100.0, 5.0, 6.0, 7.0, 8.0, 9.0], 3, 3);
        assert_eq!(m[4], 6.0);
        assert!(median3(&[n, 1.0, 2.0, 3.0], 2, 2)[0].is_nan());
    }

    #[test]
    fn nine_value_median_equals_selection_on_every_order() {
        // Every order of nine distinct values (with both zeros, which total_cmp tells apart),
        // then values with ties.
        let vals = [
            -3.5f32,
            -0.0,
            0.0,
            1.0,
            2.25,
            7.0,
            8.5,
            100.0,
            f32::INFINITY,
        ];
        let mut idx: Vec<usize> = (0..9).collect();
        let reference = |v: &[f32; 9]| {
            let mut b = *v;
            let (_, m, _) = b.select_nth_unstable_by(4, f32::total_cmp);
            m.to_bits()
        };
        let mut count = 0;
        // Heap's algorithm over all 9! permutations.
        let mut c = [0usize; 9];
        let mut check = |idx: &[usize]| {
            let v: [f32; 9] = std::array::from_fn(|i| vals[idx[i]]);
            assert_eq!(median9(&v).to_bits(), reference(&v), "{v:?}");
            count += 1;
        };
        check(&idx);
        let mut i = 0;
        while i < 9 {
            if c[i] < i {
                if i % 2 == 0 {
                    idx.swap(0, i);
                } else {
                    idx.swap(c[i], i);
                }
                check(&idx);
                c[i] += 1;
                i = 0;
            } else {
                c[i] = 0;
                i += 1;
            }
        }
        assert_eq!(count, 362_880);
        for seed in 0..500u32 {
            let v: [f32; 9] = std::array::from_fn(|i| ((seed * 31 + i as u32 * 17) % 4) as f32);
            assert_eq!(median9(&v).to_bits(), reference(&v), "{v:?}");
        }
    }
}
