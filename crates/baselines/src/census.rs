//! Census transform (Zabih & Woodfill 1994): each pixel becomes a bit string saying which
//! window pixels are darker than the centre; matching cost is the Hamming distance.

use rayon::prelude::*;

/// Census codes of a w×h grey image with a `ww`×`wh` window (odd sizes, at most 64 bits without
/// the centre). Window pixels outside the image compare as the border pixel (replicate).
pub fn census(gray: &[u8], w: usize, h: usize, ww: usize, wh: usize) -> Vec<u64> {
    assert!(
        ww % 2 == 1 && wh % 2 == 1 && ww * wh - 1 <= 64,
        "census window must be odd and ≤ 64 bits"
    );
    let (rx, ry) = (ww / 2, wh / 2);
    let mut out = vec![0u64; w * h];
    out.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        let center = &gray[y * w..(y + 1) * w];
        // Each window row, padded by replication, so the inner loop is a plain shifted compare
        // over the whole image row (it vectorises).
        let mut padded = vec![0u8; w + 2 * rx];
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
                for ((code, &c), &v) in row.iter_mut().zip(center).zip(shifted) {
                    *code = (*code << 1) | u64::from(v < c);
                }
            }
        }
    });
    out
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
}
