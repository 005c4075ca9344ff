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

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "popcnt,avx2")]
unsafe fn census_row_hw(cl: &[u64], cr: &[u64], x: usize, out: &mut [u8]) {
    census_row(cl, cr, x, out);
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

/// Census costs of pixel x for disparities 0..out.len(), with the fastest popcount available.
fn census_costs(cl: &[u64], cr: &[u64], x: usize, out: &mut [u8], hw: Popcount) {
    #[cfg(target_arch = "x86_64")]
    match hw.0 {
        // SAFETY: the level is only set after detecting these features (`has_popcnt`).
        2 => return unsafe { census_row_avx512(cl, cr, x, out) },
        // SAFETY: as above.
        1 => return unsafe { census_row_hw(cl, cr, x, out) },
        _ => {}
    }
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
}

impl RowCost {
    pub(crate) fn new(kind: CostKind, window: (usize, usize), d: usize, d_real: usize) -> Self {
        RowCost {
            kind,
            d,
            d_real,
            max: max_cost(kind, window),
            hw: has_popcnt(),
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
        for x in 0..cl.len() {
            let out = &mut out[x * d..(x + 1) * d];
            let reach = self.d_real.min(x + 1);
            match self.kind {
                CostKind::Census => census_costs(cl, cr, x, &mut out[..reach], self.hw),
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
