//! Census transform (Zabih & Woodfill 1994): each pixel becomes a bit string saying which
//! window pixels are darker than the centre; matching cost is the Hamming distance.

use rayon::prelude::*;

/// Census codes of a w×h grey image with a `ww`×`wh` window (odd sizes, at most 64 bits without
/// the centre). Window pixels outside the image compare as the border pixel (replicate). The
/// first window position (row-major, centre skipped) is the code's highest bit.
pub fn census(gray: &[u8], w: usize, h: usize, ww: usize, wh: usize) -> Vec<u64> {
    assert!(
        ww % 2 == 1 && wh % 2 == 1 && ww * wh - 1 <= 64,
        "census window must be odd and ≤ 64 bits"
    );
    let mut out = vec![0u64; w * h];
    out.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { census_row_avx2(gray, w, h, (ww, wh), y, row) };
        }
        census_row(gray, w, h, (ww, wh), y, row);
    });
    out
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn census_row_avx2(
    gray: &[u8],
    w: usize,
    h: usize,
    win: (usize, usize),
    y: usize,
    row: &mut [u64],
) {
    census_row(gray, w, h, win, y, row);
}

/// Row `y`'s codes. The comparisons of 8 window positions are gathered as bits of one byte per
/// pixel (32 pixels per AVX2 instruction) and only then shifted into the 64-bit codes: the
/// codes see one shift per 8 comparisons instead of one per comparison.
#[inline(always)]
fn census_row(
    gray: &[u8],
    w: usize,
    h: usize,
    (ww, wh): (usize, usize),
    y: usize,
    row: &mut [u64],
) {
    let (rx, ry) = (ww / 2, wh / 2);
    let center = &gray[y * w..(y + 1) * w];
    // Each window row, padded by replication, so the inner loop is a plain shifted compare over
    // the whole image row (it vectorises).
    let mut padded = vec![0u8; w + 2 * rx];
    let mut plane = vec![0u8; w];
    let mut bits = 0;
    let flush = |row: &mut [u64], plane: &[u8], bits: u32| {
        let mask = ((1u16 << bits) - 1) as u8;
        for (code, &p) in row.iter_mut().zip(plane) {
            *code = (*code << bits) | u64::from(p & mask);
        }
    };
    for j in 0..wh {
        let yy = (y + j).saturating_sub(ry).min(h - 1);
        let src = &gray[yy * w..(yy + 1) * w];
        padded[rx..rx + w].copy_from_slice(src);
        padded[..rx].fill(src[0]);
        padded[rx + w..].fill(src[w - 1]);
        for dx in 0..ww {
            if j == ry && dx == rx {
                continue;
            }
            let shifted = &padded[dx..dx + w];
            for ((p, &c), &v) in plane.iter_mut().zip(center).zip(shifted) {
                *p = (*p << 1) | u8::from(v < c);
            }
            bits += 1;
            if bits == 8 {
                flush(row, &plane, 8);
                bits = 0;
            }
        }
    }
    if bits > 0 {
        flush(row, &plane, bits);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_by_hand() {
        // 3×3 image, 3×3 window at the centre pixel (value 5).
        let g = [1, 9, 1, 9, 5, 9, 1, 9, 1];
        let c = census(&g, 3, 3, 3, 3);
        // Row-major neighbours: 1 9 1 / 9 _ 9 / 1 9 1 → darker: 1 0 1 0 0 1 0 1.
        assert_eq!(c[4], 0b10100101);
        // A flat image has all-zero codes.
        assert!(census(&[7; 25], 5, 5, 5, 5).iter().all(|&v| v == 0));
    }

    /// The definition, one pixel and one window position at a time.
    fn census_direct(g: &[u8], w: usize, h: usize, ww: usize, wh: usize) -> Vec<u64> {
        let at = |x: isize, y: isize| {
            let (x, y) = (x.clamp(0, w as isize - 1), y.clamp(0, h as isize - 1));
            g[y as usize * w + x as usize]
        };
        let (rx, ry) = ((ww / 2) as isize, (wh / 2) as isize);
        let mut out = Vec::new();
        for y in 0..h as isize {
            for x in 0..w as isize {
                let c = at(x, y);
                let mut code = 0u64;
                for j in -ry..=ry {
                    for i in -rx..=rx {
                        if (i, j) != (0, 0) {
                            code = (code << 1) | u64::from(at(x + i, y + j) < c);
                        }
                    }
                }
                out.push(code);
            }
        }
        out
    }

    #[test]
    fn codes_equal_the_definition_for_every_window() {
        let (w, h) = (37, 11);
        let g: Vec<u8> = (0..w * h)
            .map(|i| ((i * 73 + i / 5) % 23 * 11) as u8)
            .collect();
        // 8, 24, 48 and 62 bits: whole bytes and a partial last one.
        for (ww, wh) in [(3, 3), (5, 5), (7, 7), (9, 7), (3, 1), (1, 5)] {
            assert_eq!(
                census(&g, w, h, ww, wh),
                census_direct(&g, w, h, ww, wh),
                "{ww}×{wh}"
            );
        }
    }
}
