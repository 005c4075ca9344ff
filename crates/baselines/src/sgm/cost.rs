//! Matching cost volumes, u8, laid out `[(y·W + x)·D + d]`: census Hamming distance, or
//! AD-census (Mei et al. 2011). Disparities that reach outside the right image cost the maximum.

use crate::census::census;
use rayon::prelude::*;

/// Which matching cost.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CostKind {
    /// Hamming distance of census codes.
    Census,
    /// ρ(census, λc) + ρ(|ΔI|, λad), ρ(c, λ) = 1 − exp(−c/λ), scaled to 0…64.
    AdCensus {
        /// λc: scale of the census Hamming distance in ρ.
        lambda_census: f32,
        /// λad: scale of the absolute grey difference (0…255) in ρ.
        lambda_ad: f32,
    },
}

/// The largest cost of a volume built with this census window.
pub fn max_cost(kind: CostKind, window: (usize, usize)) -> u8 {
    match kind {
        CostKind::Census => (window.0 * window.1 - 1) as u8,
        CostKind::AdCensus { .. } => 64,
    }
}

#[inline(always)]
fn census_row(cl: &[u64], cr: &[u64], x: usize, out: &mut [u8]) {
    let c = cl[x];
    // cr[x], cr[x − 1], …: the right row read backwards.
    let r = &cr[x + 1 - out.len()..=x];
    for (o, &v) in out.iter_mut().zip(r.iter().rev()) {
        *o = (c ^ v).count_ones() as u8;
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vpopcntdq,avx512vl,avx512bw,popcnt,avx2")]
unsafe fn census_row_avx512(cl: &[u64], cr: &[u64], x: usize, out: &mut [u8]) {
    census_row(cl, cr, x, out);
}

/// The popcount the CPU offers: 0 software, 1 POPCNT + AVX2, 2 AVX-512 VPOPCNTQ.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) struct Popcount(u8);

/// The right row's census codes as byte planes, read backwards: byte `p` of the code at
/// x = w − 1 − i is `bytes[p·w + i]`, so the codes a left pixel x meets at disparities 0, 1, 2,
/// … (right pixels x, x − 1, x − 2, …) lie at increasing addresses from i = w − 1 − x. One
/// vector then holds a byte of 32 disparities' codes, and per-byte popcounts add up to costs
/// that are bytes already (a u64 popcount per disparity has to be packed down to bytes, which
/// was most of the costs' time).
pub(crate) struct RightPlanes {
    bytes: Vec<u8>,
    w: usize,
    /// Bytes per code that can be non-zero: ⌈(window pixels − 1) / 8⌉.
    planes: usize,
}

impl RightPlanes {
    fn new(cr: &[u64], planes: usize) -> Self {
        let w = cr.len();
        let mut bytes = vec![0u8; planes * w];
        for (i, &code) in cr.iter().rev().enumerate() {
            for p in 0..planes {
                bytes[p * w + i] = (code >> (8 * p)) as u8;
            }
        }
        RightPlanes { bytes, w, planes }
    }
}

/// Census costs of left pixel x (code `c`) for disparities 0..out.len() from the planes of
/// the right row `cr`, 32 disparities per AVX2 vector (the last few, direct).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,popcnt")]
unsafe fn census_planes_avx2(rp: &RightPlanes, cr: &[u64], c: u64, x: usize, out: &mut [u8]) {
    use std::arch::x86_64::*;
    debug_assert!(out.len() <= x + 1 && cr.len() == rp.w);
    let start = rp.w - 1 - x;
    // Popcounts of the 16 nibbles, in both 128-bit lanes.
    let lut = _mm256_setr_epi8(
        0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4, 0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3,
        3, 4,
    );
    let nibble = _mm256_set1_epi8(0x0f);
    let mut left = [_mm256_setzero_si256(); 8];
    for (p, l) in left.iter_mut().enumerate().take(rp.planes) {
        *l = _mm256_set1_epi8((c >> (8 * p)) as u8 as i8);
    }
    let full = out.len() / 32 * 32;
    for k0 in (0..full).step_by(32) {
        let mut acc = _mm256_setzero_si256();
        for (p, l) in left.iter().enumerate().take(rp.planes) {
            // start + k0 + 32 ≤ w − 1 − x + out.len() ≤ w, as out.len() ≤ x + 1.
            let row = &rp.bytes[p * rp.w + start + k0..][..32];
            // SAFETY: `row` holds 32 bytes; loadu has no alignment requirement.
            let v = _mm256_xor_si256(unsafe { _mm256_loadu_si256(row.as_ptr().cast()) }, *l);
            let lo = _mm256_shuffle_epi8(lut, _mm256_and_si256(v, nibble));
            let hi = _mm256_shuffle_epi8(lut, _mm256_and_si256(_mm256_srli_epi16(v, 4), nibble));
            acc = _mm256_add_epi8(acc, _mm256_add_epi8(lo, hi));
        }
        let dst = &mut out[k0..k0 + 32];
        // SAFETY: `dst` holds 32 bytes; storeu has no alignment requirement.
        unsafe { _mm256_storeu_si256(dst.as_mut_ptr().cast(), acc) };
    }
    for (k, o) in out.iter_mut().enumerate().skip(full) {
        *o = (c ^ cr[x - k]).count_ones() as u8;
    }
}

/// Census costs of pixel x for disparities 0..out.len(), with the fastest popcount available
/// (`planes`: the right row's planes, built when the CPU has AVX2).
fn census_costs(
    cl: &[u64],
    cr: &[u64],
    planes: Option<&RightPlanes>,
    x: usize,
    out: &mut [u8],
    hw: Popcount,
) {
    #[cfg(target_arch = "x86_64")]
    match (hw.0, planes) {
        // SAFETY: the level is only set after detecting these features (`has_popcnt`).
        (2, _) => return unsafe { census_row_avx512(cl, cr, x, out) },
        // SAFETY: as above.
        (1, Some(rp)) => return unsafe { census_planes_avx2(rp, cr, cl[x], x, out) },
        _ => {}
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = planes;
    census_row(cl, cr, x, out);
}

pub(crate) fn has_popcnt() -> Popcount {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::is_x86_feature_detected as has;
        if has!("avx512f")
            && has!("avx512vpopcntdq")
            && has!("avx512vl")
            && has!("avx512bw")
            && has!("popcnt")
            && has!("avx2")
        {
            return Popcount(2);
        }
        if has!("popcnt") && has!("avx2") {
            return Popcount(1);
        }
    }
    Popcount(0)
}

/// Cost volume of grey images `l`, `r` (w×h) over disparities 0..d.
pub fn cost_volume(
    l: &[u8],
    r: &[u8],
    w: usize,
    h: usize,
    d: usize,
    kind: CostKind,
    window: (usize, usize),
) -> Vec<u8> {
    let mut vol = vec![0u8; w * h * d];
    cost_volume_into(l, r, w, h, d, d, kind, window, &mut vol);
    vol
}

/// The costs of one image row, for a volume of `d` disparities of which the first `d_real` are
/// real (the rest, and those reaching outside the right image, cost the maximum).
#[derive(Clone, Copy)]
pub(crate) struct RowCost {
    kind: CostKind,
    d: usize,
    d_real: usize,
    max: u8,
    hw: Popcount,
    /// Bytes of a census code that can be non-zero.
    planes: usize,
}

impl RowCost {
    pub(crate) fn new(kind: CostKind, window: (usize, usize), d: usize, d_real: usize) -> Self {
        RowCost {
            kind,
            d,
            d_real,
            max: max_cost(kind, window),
            hw: has_popcnt(),
            planes: (window.0 * window.1 - 1).div_ceil(8),
        }
    }

    /// Fills `out` (W·D bytes) with the costs of row `y` of images `w` wide: census codes `cl`,
    /// `cr` and grey values `l`, `r` of the whole images.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn fill_row(
        &self,
        (cl, cr): (&[u64], &[u64]),
        (l, r): (&[u8], &[u8]),
        w: usize,
        y: usize,
        out: &mut [u8],
    ) {
        let span = y * w..(y + 1) * w;
        self.fill(
            &cl[span.clone()],
            &cr[span.clone()],
            &l[span.clone()],
            &r[span],
            out,
        );
    }

    /// Fills `out` (W·D bytes, every entry) from one row of census codes `cl`, `cr` and grey
    /// values `gl`, `gr`.
    fn fill(&self, cl: &[u64], cr: &[u64], gl: &[u8], gr: &[u8], out: &mut [u8]) {
        let d = self.d;
        let planes = (self.kind == CostKind::Census && self.hw == Popcount(1))
            .then(|| RightPlanes::new(cr, self.planes));
        for x in 0..cl.len() {
            let out = &mut out[x * d..(x + 1) * d];
            let reach = self.d_real.min(x + 1);
            match self.kind {
                CostKind::Census => {
                    census_costs(cl, cr, planes.as_ref(), x, &mut out[..reach], self.hw);
                }
                CostKind::AdCensus {
                    lambda_census,
                    lambda_ad,
                } => {
                    let c = cl[x];
                    for (k, o) in out[..reach].iter_mut().enumerate() {
                        let hc = (c ^ cr[x - k]).count_ones() as f32;
                        let ad = (f32::from(gl[x]) - f32::from(gr[x - k])).abs();
                        let v = 2.0 - (-hc / lambda_census).exp() - (-ad / lambda_ad).exp();
                        *o = (v * 32.0).round() as u8;
                    }
                }
            }
            out[reach..].iter_mut().for_each(|o| *o = self.max);
        }
    }
}

/// Fills `vol` (W·H·D bytes, every entry written) with the costs of disparities 0..d_real;
/// disparities d_real..d (padding) and those reaching outside the right image cost the maximum.
#[allow(clippy::too_many_arguments)]
pub fn cost_volume_into(
    l: &[u8],
    r: &[u8],
    w: usize,
    h: usize,
    d: usize,
    d_real: usize,
    kind: CostKind,
    window: (usize, usize),
    vol: &mut [u8],
) {
    assert_eq!(vol.len(), w * h * d);
    let cl = census(l, w, h, window.0, window.1);
    let cr = census(r, w, h, window.0, window.1);
    let row = RowCost::new(kind, window, d, d_real);
    vol.par_chunks_mut(w * d)
        .enumerate()
        .for_each(|(y, out)| row.fill_row((&cl, &cr), (l, r), w, y, out));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn census_costs_are_the_hamming_distances_at_every_level() {
        // Codes of 8 to 64 bits (census windows 3×3 to 5×13), at widths around the 32-wide
        // vectors, every reach from 0 to x + 1.
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        for window in [(3, 3), (5, 5), (7, 7), (9, 7), (5, 13)] {
            let bits = window.0 * window.1 - 1;
            let mask = if bits == 64 {
                u64::MAX
            } else {
                (1 << bits) - 1
            };
            for w in [1, 31, 32, 33, 97] {
                let cl: Vec<u64> = (0..w).map(|_| next() & mask).collect();
                let mut cr: Vec<u64> = (0..w).map(|_| next() & mask).collect();
                cr[w / 2] = cl[w - 1]; // a zero cost
                let rc = RowCost::new(CostKind::Census, window, w, w);
                let planes = RightPlanes::new(&cr, rc.planes);
                // Every level this CPU runs: AVX-512 CPUs run the AVX2 planes too.
                let mut levels = vec![Popcount(0), has_popcnt()];
                #[cfg(target_arch = "x86_64")]
                if std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("popcnt")
                {
                    levels.push(Popcount(1));
                }
                for hw in levels {
                    for x in 0..w {
                        for reach in [0, x / 2, x + 1] {
                            let mut out = vec![0xAA; reach];
                            census_costs(&cl, &cr, Some(&planes), x, &mut out, hw);
                            for (k, &o) in out.iter().enumerate() {
                                let want = (cl[x] ^ cr[x - k]).count_ones() as u8;
                                assert_eq!(o, want, "{window:?} w {w} x {x} d {k}");
                            }
                        }
                    }
                }
            }
        }
    }
}
