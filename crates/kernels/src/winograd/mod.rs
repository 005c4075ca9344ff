//! The 3×3 stride-1 convolution with zero padding 1 by Winograd's minimal filtering
//! (Lavin & Gray, "Fast Algorithms for Convolutional Neural Networks", 2016).
//!
//! Each m×m output tile is `Aᵀ[(G g Gᵀ) ⊙ (Bᵀ d B)]A` over the (m+2)×(m+2) input patch `d`
//! around it, summed over input channels. Done as (m+2)² matrix products, one per point of the
//! transform domain, of the transformed weights `[out × in]` with the transformed patches
//! `[in × tiles]`, it needs (m+2)²/m² multiply-adds per output pixel and channel pair instead
//! of 9: 4 for [`Tile::F2`], F(2×2, 3×3), 2.25 for [`Tile::F4`], F(4×4, 3×3). F(2×2, 3×3)'s
//! transforms are exact in f32 but for halving, so its error is that of a direct convolution;
//! F(4×4, 3×3) with Lavin's points (0, ±1, ±2) is about 25× larger (see the tests).
//!
//! The transforms run on [`LANES`] channels at a time from a channels-last copy of the input,
//! so every load and store is a contiguous vector. Tiles are processed in blocks whose size
//! depends only on the channel count, and every output value is computed by the same
//! arithmetic in the same order whichever thread runs its block (and with or without AVX2), so
//! results do not depend on the thread count.

use crate::Nchw;

mod backward;
pub use backward::{conv3x3_input_grad, conv3x3_weight_grad};
use rayon::prelude::*;
use std::cell::RefCell;
use std::mem::MaybeUninit;

/// Channels transformed together, one per SIMD lane.
pub const LANES: usize = 8;
type Lanes = [f32; LANES];
/// The largest transform side (F(4×4, 3×3)'s); smaller ones use a prefix of each array.
const MAX_ALPHA: usize = 6;
const MAX_TILE: usize = 4;

/// The output tile size: which of Winograd's algorithms.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tile {
    /// F(2×2, 3×3): 4 multiply-adds per output and channel pair, a direct convolution's error.
    F2,
    /// F(4×4, 3×3): 2.25 multiply-adds, about 25× a direct convolution's error.
    F4,
}

/// One of Winograd's algorithms: its sizes and its three 1-D transforms, each on [`LANES`]
/// channels at once.
trait Variant: Sync {
    const TILE: usize;
    const ALPHA: usize = Self::TILE + 2;
    const POINTS: usize = Self::ALPHA * Self::ALPHA;
    /// `Bᵀ d` (the first ALPHA entries are used).
    fn input_1d(d: [Lanes; MAX_ALPHA]) -> [Lanes; MAX_ALPHA];
    /// `Aᵀ m`.
    fn output_1d(m: [Lanes; MAX_ALPHA]) -> [Lanes; MAX_TILE];
    /// `G g`.
    fn weight_1d(g: [Lanes; 3]) -> [Lanes; MAX_ALPHA];
    /// `A y`, the adjoint of [`Variant::output_1d`]: the backward passes carry an output
    /// tile's gradient into the transform domain with it.
    fn output_adjoint_1d(y: [Lanes; MAX_TILE]) -> [Lanes; MAX_ALPHA];
    /// `Gᵀ r`, the adjoint of [`Variant::weight_1d`]: the weight gradient leaves the
    /// transform domain with it.
    fn weight_adjoint_1d(r: [f64; MAX_ALPHA]) -> [f64; 3];
}

struct F2;
struct F4;

impl Variant for F2 {
    const TILE: usize = 2;

    #[inline(always)]
    fn input_1d(d: [Lanes; MAX_ALPHA]) -> [Lanes; MAX_ALPHA] {
        let mut r = [[0f32; LANES]; MAX_ALPHA];
        for l in 0..LANES {
            r[0][l] = d[0][l] - d[2][l];
            r[1][l] = d[1][l] + d[2][l];
            r[2][l] = d[2][l] - d[1][l];
            r[3][l] = d[1][l] - d[3][l];
        }
        r
    }

    #[inline(always)]
    fn output_1d(m: [Lanes; MAX_ALPHA]) -> [Lanes; MAX_TILE] {
        let mut r = [[0f32; LANES]; MAX_TILE];
        for l in 0..LANES {
            r[0][l] = m[0][l] + m[1][l] + m[2][l];
            r[1][l] = m[1][l] - m[2][l] - m[3][l];
        }
        r
    }

    #[inline(always)]
    fn weight_1d(g: [Lanes; 3]) -> [Lanes; MAX_ALPHA] {
        let mut r = [[0f32; LANES]; MAX_ALPHA];
        for l in 0..LANES {
            let (a, b, c) = (g[0][l], g[1][l], g[2][l]);
            r[0][l] = a;
            r[1][l] = 0.5 * (a + b + c);
            r[2][l] = 0.5 * (a - b + c);
            r[3][l] = c;
        }
        r
    }

    #[inline(always)]
    fn output_adjoint_1d(y: [Lanes; MAX_TILE]) -> [Lanes; MAX_ALPHA] {
        let mut r = [[0f32; LANES]; MAX_ALPHA];
        for l in 0..LANES {
            r[0][l] = y[0][l];
            r[1][l] = y[0][l] + y[1][l];
            r[2][l] = y[0][l] - y[1][l];
            r[3][l] = -y[1][l];
        }
        r
    }

    fn weight_adjoint_1d(r: [f64; MAX_ALPHA]) -> [f64; 3] {
        [
            r[0] + 0.5 * (r[1] + r[2]),
            0.5 * (r[1] - r[2]),
            0.5 * (r[1] + r[2]) + r[3],
        ]
    }
}

impl Variant for F4 {
    const TILE: usize = 4;

    #[inline(always)]
    fn input_1d(d: [Lanes; MAX_ALPHA]) -> [Lanes; MAX_ALPHA] {
        let mut r = [[0f32; LANES]; MAX_ALPHA];
        for l in 0..LANES {
            r[0][l] = 4.0 * d[0][l] - 5.0 * d[2][l] + d[4][l];
            r[1][l] = -4.0 * (d[1][l] + d[2][l]) + d[3][l] + d[4][l];
            r[2][l] = 4.0 * (d[1][l] - d[2][l]) - d[3][l] + d[4][l];
            r[3][l] = 2.0 * (d[3][l] - d[1][l]) - d[2][l] + d[4][l];
            r[4][l] = 2.0 * (d[1][l] - d[3][l]) - d[2][l] + d[4][l];
            r[5][l] = 4.0 * d[1][l] - 5.0 * d[3][l] + d[5][l];
        }
        r
    }

    #[inline(always)]
    fn output_1d(m: [Lanes; MAX_ALPHA]) -> [Lanes; MAX_TILE] {
        let mut r = [[0f32; LANES]; MAX_TILE];
        for l in 0..LANES {
            let (a, b) = (m[1][l] + m[2][l], m[1][l] - m[2][l]);
            let (c, d) = (m[3][l] + m[4][l], m[3][l] - m[4][l]);
            r[0][l] = m[0][l] + a + c;
            r[1][l] = b + 2.0 * d;
            r[2][l] = a + 4.0 * c;
            r[3][l] = b + 8.0 * d + m[5][l];
        }
        r
    }

    #[inline(always)]
    fn weight_1d(g: [Lanes; 3]) -> [Lanes; MAX_ALPHA] {
        const SIXTH: f32 = 1.0 / 6.0;
        let mut r = [[0f32; LANES]; MAX_ALPHA];
        for l in 0..LANES {
            let (a, b, c) = (g[0][l], g[1][l], g[2][l]);
            r[0][l] = 0.25 * a;
            r[1][l] = -SIXTH * (a + b + c);
            r[2][l] = -SIXTH * (a - b + c);
            r[3][l] = SIXTH * (0.25 * a + 0.5 * b + c);
            r[4][l] = SIXTH * (0.25 * a - 0.5 * b + c);
            r[5][l] = c;
        }
        r
    }

    #[inline(always)]
    fn output_adjoint_1d(y: [Lanes; MAX_TILE]) -> [Lanes; MAX_ALPHA] {
        let mut r = [[0f32; LANES]; MAX_ALPHA];
        for l in 0..LANES {
            let (y0, y1, y2, y3) = (y[0][l], y[1][l], y[2][l], y[3][l]);
            let (even, odd) = (y0 + y2, y1 + y3);
            let (even4, odd2) = (y0 + 4.0 * y2, 2.0 * y1 + 8.0 * y3);
            r[0][l] = y0;
            r[1][l] = even + odd;
            r[2][l] = even - odd;
            r[3][l] = even4 + odd2;
            r[4][l] = even4 - odd2;
            r[5][l] = y3;
        }
        r
    }

    fn weight_adjoint_1d(r: [f64; MAX_ALPHA]) -> [f64; 3] {
        let (s12, d12, s34, d34) = (r[1] + r[2], r[1] - r[2], r[3] + r[4], r[3] - r[4]);
        [
            0.25 * r[0] - s12 / 6.0 + s34 / 24.0,
            -d12 / 6.0 + d34 / 12.0,
            (s34 - s12) / 6.0 + r[5],
        ]
    }
}

/// `n` rounded up to whole vectors.
fn padded(n: usize) -> usize {
    n.div_ceil(LANES) * LANES
}

/// A 3×3 convolution's weights in one algorithm's transform domain (`[in][point][out]`, both
/// channel counts padded with zeros to whole vectors) and its bias.
pub struct Filter {
    tile: Tile,
    out_channels: usize,
    in_channels: usize,
    u: Vec<f32>,
    bias: Vec<f32>,
}

impl Filter {
    /// `weight` is PyTorch's `[out, in, 3, 3]`; `bias` has `out` values.
    ///
    /// # Panics
    /// If the lengths do not match the channel counts.
    pub fn new(
        tile: Tile,
        weight: &[f32],
        out_channels: usize,
        in_channels: usize,
        bias: Option<&[f32]>,
    ) -> Self {
        assert_eq!(
            weight.len(),
            out_channels * in_channels * 9,
            "3×3 weight length"
        );
        let u = match tile {
            Tile::F2 => transform_weights::<F2>(weight, out_channels, in_channels),
            Tile::F4 => transform_weights::<F4>(weight, out_channels, in_channels),
        };
        let mut b = vec![0f32; padded(out_channels)];
        if let Some(bias) = bias {
            assert_eq!(bias.len(), out_channels, "bias length");
            b[..out_channels].copy_from_slice(bias);
        }
        Filter {
            tile,
            out_channels,
            in_channels,
            u,
            bias: b,
        }
    }

    /// The algorithm the weights were transformed for.
    pub fn tile(&self) -> Tile {
        self.tile
    }

    /// Output channels, unpadded.
    pub fn out_channels(&self) -> usize {
        self.out_channels
    }

    /// Input channels, unpadded.
    pub fn in_channels(&self) -> usize {
        self.in_channels
    }
}

/// `u[c][point][o] = (G g Gᵀ)[point]` of kernel (o, c).
fn transform_weights<V: Variant>(weight: &[f32], o_n: usize, c_n: usize) -> Vec<f32> {
    let (op, cp) = (padded(o_n), padded(c_n));
    let mut u = vec![0f32; cp * V::POINTS * op];
    u.par_chunks_mut(V::POINTS * op)
        .take(c_n)
        .enumerate()
        .for_each(|(c, uc)| {
            for o0 in (0..o_n).step_by(LANES) {
                // g[k][l]: tap k of output channel o0 + l.
                let mut g = [[0f32; LANES]; 9];
                for l in 0..LANES.min(o_n - o0) {
                    let taps = &weight[((o0 + l) * c_n + c) * 9..][..9];
                    for (k, v) in taps.iter().enumerate() {
                        g[k][l] = *v;
                    }
                }
                let mut t = [[[0f32; LANES]; 3]; MAX_ALPHA];
                for s in 0..3 {
                    let col = V::weight_1d([g[s], g[3 + s], g[6 + s]]);
                    for i in 0..V::ALPHA {
                        t[i][s] = col[i];
                    }
                }
                for (i, row) in t.iter().enumerate().take(V::ALPHA) {
                    for (j, v) in V::weight_1d(*row).iter().enumerate().take(V::ALPHA) {
                        uc[(i * V::ALPHA + j) * op + o0..][..LANES].copy_from_slice(v);
                    }
                }
            }
        });
    u
}

/// Tiles per block: the transformed patches of a block take about 1 MiB, in whole multiples of
/// 12 columns (gemm's f32 micro-kernels are 6 or 12 columns wide).
fn block_tiles(points: usize, in_channels: usize) -> usize {
    ((1usize << 18) / (points * padded(in_channels))).clamp(12, 240) / 12 * 12
}

/// The output buffer, written from several threads at disjoint tiles.
#[derive(Clone, Copy)]
struct Out(*mut f32);
// SAFETY: each output element belongs to exactly one tile and each tile to one block, so no two
// threads write the same element, and nothing reads the buffer until every block is done.
unsafe impl Send for Out {}
unsafe impl Sync for Out {}

thread_local! {
    /// Each thread's transformed patches and products, kept between calls so the pages are
    /// not faulted in again for every convolution.
    static SCRATCH: RefCell<(Vec<f32>, Vec<f32>)> = const { RefCell::new((Vec::new(), Vec::new())) };
}

/// `conv2d(x, weight, bias, stride 1, padding 1)` of `x` (`shape`, NCHW) with `filter`;
/// returns `[batch, out, height, width]`.
///
/// # Panics
/// If `x` does not have `shape`'s length or `filter` another input-channel count.
pub fn conv3x3(x: &[f32], shape: Nchw, filter: &Filter) -> Vec<f32> {
    assert_eq!(x.len(), shape.len(), "input length");
    assert_eq!(shape.channels, filter.in_channels, "input channels");
    match filter.tile {
        Tile::F2 => run::<F2>(x, shape, filter),
        Tile::F4 => run::<F4>(x, shape, filter),
    }
}

fn run<V: Variant>(x: &[f32], shape: Nchw, filter: &Filter) -> Vec<f32> {
    let Nchw {
        batch,
        height: h,
        width: w,
        ..
    } = shape;
    let len = batch * filter.out_channels * h * w;
    if len == 0 {
        return vec![];
    }
    let grid = Grid::<V> {
        shape,
        th: h.div_ceil(V::TILE),
        tw: w.div_ceil(V::TILE),
        cp: padded(shape.channels),
        op: padded(filter.out_channels),
        variant: std::marker::PhantomData,
    };
    let avx2 = has_avx2();
    let xt = grid.channels_last(x, avx2);
    let tiles = batch * grid.th * grid.tw;
    let nb = block_tiles(V::POINTS, shape.channels);
    let mut y: Vec<MaybeUninit<f32>> = Vec::with_capacity(len);
    // SAFETY: MaybeUninit needs no initialisation.
    unsafe { y.set_len(len) };
    let out = Out(y.as_mut_ptr().cast());
    (0..tiles.div_ceil(nb)).into_par_iter().for_each(|bi| {
        let first = bi * nb;
        let count = nb.min(tiles - first);
        SCRATCH.with_borrow_mut(|(v, m)| {
            // Neither buffer is read where it was not written in this block, so what an
            // earlier call left there does no harm.
            v.resize(v.len().max(V::POINTS * grid.cp * nb), 0.0);
            m.resize(m.len().max(V::POINTS * grid.op * nb), 0.0);
            grid.transform_input(&xt, first, count, nb, v, avx2);
            grid.multiply(filter, v, m, count, nb);
            grid.transform_output(filter, m, first, count, nb, out, avx2);
        });
    });
    let mut y = std::mem::ManuallyDrop::new(y);
    // SAFETY: every element is initialised (each output pixel lies in one tile and every tile
    // was transformed), and MaybeUninit<f32> has f32's layout.
    unsafe { Vec::from_raw_parts(y.as_mut_ptr().cast::<f32>(), y.len(), y.capacity()) }
}

fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// How the output is cut into tiles: tile `t` is image `t / (th·tw)`, tile row `t / tw % th`,
/// tile column `t % tw`; `cp`, `op`: the channel counts in whole vectors.
struct Grid<V> {
    shape: Nchw,
    th: usize,
    tw: usize,
    cp: usize,
    op: usize,
    variant: std::marker::PhantomData<V>,
}

impl<V: Variant> Grid<V> {
    fn tile(&self, t: usize) -> (usize, usize, usize) {
        (t / (self.th * self.tw), t / self.tw % self.th, t % self.tw)
    }

    /// `x` as `[batch][height][width][cp]`, the padding channels zero.
    fn channels_last(&self, x: &[f32], avx2: bool) -> Vec<f32> {
        let (h, w, cp) = (self.shape.height, self.shape.width, self.cp);
        let mut xt = vec![0f32; self.shape.batch * h * w * cp];
        xt.par_chunks_mut(w * cp)
            .enumerate()
            .for_each(|(row, dst)| {
                #[cfg(target_arch = "x86_64")]
                if avx2 {
                    // SAFETY: the CPU has AVX2 (checked by the caller).
                    return unsafe { self.channels_last_row_avx2(x, row, dst) };
                }
                let _ = avx2;
                self.channels_last_row(x, row, dst);
            });
        xt
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn channels_last_row_avx2(&self, x: &[f32], row: usize, dst: &mut [f32]) {
        self.channels_last_row(x, row, dst);
    }

    /// One image row, transposed in 8×8 blocks of channels × pixels.
    #[inline(always)]
    fn channels_last_row(&self, x: &[f32], row: usize, dst: &mut [f32]) {
        let Nchw {
            channels: c_n,
            height: h,
            width: w,
            ..
        } = self.shape;
        let cp = self.cp;
        let (b, i) = (row / h, row % h);
        let plane = h * w;
        let src = &x[b * c_n * plane + i * w..];
        for c0 in (0..c_n).step_by(LANES) {
            let cs = LANES.min(c_n - c0);
            for j0 in (0..w).step_by(LANES) {
                let js = LANES.min(w - j0);
                let mut blk = [[0f32; LANES]; LANES];
                for (cc, line) in blk.iter_mut().enumerate().take(cs) {
                    line[..js].copy_from_slice(&src[(c0 + cc) * plane + j0..][..js]);
                }
                for jj in 0..js {
                    let out: &mut [f32] = &mut dst[(j0 + jj) * cp + c0..][..LANES];
                    for (cc, o) in out.iter_mut().enumerate() {
                        *o = blk[cc][jj];
                    }
                }
            }
        }
    }

    /// `v[point][n][c] = (Bᵀ d B)[point]` for the patches of tiles `first..first + count`.
    fn transform_input(
        &self,
        xt: &[f32],
        first: usize,
        count: usize,
        nb: usize,
        v: &mut [f32],
        avx2: bool,
    ) {
        #[cfg(target_arch = "x86_64")]
        if avx2 {
            // SAFETY: the CPU has AVX2 (checked by the caller).
            return unsafe { self.transform_input_avx2(xt, first, count, nb, v) };
        }
        let _ = avx2;
        self.transform_input_body(xt, first, count, nb, v);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn transform_input_avx2(
        &self,
        xt: &[f32],
        first: usize,
        count: usize,
        nb: usize,
        v: &mut [f32],
    ) {
        self.transform_input_body(xt, first, count, nb, v);
    }

    #[inline(always)]
    fn transform_input_body(
        &self,
        xt: &[f32],
        first: usize,
        count: usize,
        nb: usize,
        v: &mut [f32],
    ) {
        let Nchw {
            height: h,
            width: w,
            ..
        } = self.shape;
        let (cp, alpha) = (self.cp, V::ALPHA);
        for n in 0..count {
            let (b, ty, tx) = self.tile(first + n);
            let (r0, s0) = ((ty * V::TILE) as isize - 1, (tx * V::TILE) as isize - 1);
            for c0 in (0..cp).step_by(LANES) {
                let mut d = [[[0f32; LANES]; MAX_ALPHA]; MAX_ALPHA];
                for (r, row) in d.iter_mut().enumerate().take(alpha) {
                    let yy = r0 + r as isize;
                    if yy < 0 || yy >= h as isize {
                        continue;
                    }
                    let line = &xt[(b * h + yy as usize) * w * cp..][..w * cp];
                    for (s, px) in row.iter_mut().enumerate().take(alpha) {
                        let xx = s0 + s as isize;
                        if xx >= 0 && xx < w as isize {
                            *px = line[xx as usize * cp + c0..][..LANES]
                                .try_into()
                                .expect("LANES values");
                        }
                    }
                }
                // Bᵀ d: the columns, then (· B) the rows.
                let mut t = [[[0f32; LANES]; MAX_ALPHA]; MAX_ALPHA];
                for s in 0..alpha {
                    let col = V::input_1d(std::array::from_fn(|r| d[r][s]));
                    for i in 0..alpha {
                        t[i][s] = col[i];
                    }
                }
                for (i, row) in t.iter().enumerate().take(alpha) {
                    for (j, val) in V::input_1d(*row).iter().enumerate().take(alpha) {
                        v[((i * alpha + j) * nb + n) * cp + c0..][..LANES].copy_from_slice(val);
                    }
                }
            }
        }
    }

    /// `m[point] = u[point] · v[point]` for every point: `[op × cp] · [cp × count]`, written as
    /// `m[point][n][o]`.
    fn multiply(&self, filter: &Filter, v: &[f32], m: &mut [f32], count: usize, nb: usize) {
        let (op, cp) = (self.op, self.cp);
        for p in 0..V::POINTS {
            let lhs = &filter.u[p * op..];
            let rhs = &v[p * nb * cp..][..nb * cp];
            let dst = &mut m[p * nb * op..][..nb * op];
            // SAFETY: lhs holds the [op × cp] matrix with element (o, c) at c·points·op + o;
            // rhs the [cp × nb] one with (c, n) at n·cp + c; dst the [op × nb] one with (o, n)
            // at n·op + o. gemm touches only the first `count` columns of the last two.
            unsafe {
                gemm::gemm(
                    op,
                    count,
                    cp,
                    dst.as_mut_ptr(),
                    op as isize,
                    1,
                    false,
                    lhs.as_ptr(),
                    (V::POINTS * op) as isize,
                    1,
                    rhs.as_ptr(),
                    cp as isize,
                    1,
                    0.0,
                    1.0,
                    false,
                    false,
                    false,
                    gemm::Parallelism::None,
                );
            }
        }
    }

    /// `y[tile] = Aᵀ m A + bias` for tiles `first..first + count`, clipped at the image edge.
    #[allow(clippy::too_many_arguments)]
    fn transform_output(
        &self,
        filter: &Filter,
        m: &[f32],
        first: usize,
        count: usize,
        nb: usize,
        out: Out,
        avx2: bool,
    ) {
        #[cfg(target_arch = "x86_64")]
        if avx2 {
            // SAFETY: the CPU has AVX2 (checked by the caller).
            return unsafe { self.transform_output_avx2(filter, m, first, count, nb, out) };
        }
        let _ = avx2;
        self.transform_output_body(filter, m, first, count, nb, out);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn transform_output_avx2(
        &self,
        filter: &Filter,
        m: &[f32],
        first: usize,
        count: usize,
        nb: usize,
        out: Out,
    ) {
        self.transform_output_body(filter, m, first, count, nb, out);
    }

    #[inline(always)]
    fn transform_output_body(
        &self,
        filter: &Filter,
        m: &[f32],
        first: usize,
        count: usize,
        nb: usize,
        out: Out,
    ) {
        let Nchw {
            height: h,
            width: w,
            ..
        } = self.shape;
        let (o_n, op, alpha, tile) = (filter.out_channels, self.op, V::ALPHA, V::TILE);
        for n in 0..count {
            let (b, ty, tx) = self.tile(first + n);
            let rows = tile.min(h - ty * tile);
            let cols = tile.min(w - tx * tile);
            for o0 in (0..op).step_by(LANES) {
                let at = |p: usize| -> Lanes {
                    m[(p * nb + n) * op + o0..][..LANES]
                        .try_into()
                        .expect("LANES values")
                };
                let mut s = [[[0f32; LANES]; MAX_ALPHA]; MAX_TILE];
                #[allow(clippy::needless_range_loop)] // j picks a column of the 2-D transform
                for j in 0..alpha {
                    let col = V::output_1d(std::array::from_fn(|i| {
                        if i < alpha {
                            at(i * alpha + j)
                        } else {
                            [0.0; LANES]
                        }
                    }));
                    for i in 0..tile {
                        s[i][j] = col[i];
                    }
                }
                let y: [[Lanes; MAX_TILE]; MAX_TILE] = s.map(V::output_1d);
                let bias: Lanes = filter.bias[o0..][..LANES].try_into().expect("LANES values");
                for l in 0..LANES.min(o_n - o0) {
                    let base = ((b * o_n + o0 + l) * h + ty * tile) * w + tx * tile;
                    for (i, row) in y.iter().enumerate().take(rows) {
                        for (j, val) in row.iter().enumerate().take(cols) {
                            // SAFETY: (b, o, ty·tile + i, tx·tile + j) lies inside the output
                            // and in this tile only (see `Out`).
                            unsafe { *out.0.add(base + i * w + j) = val[l] + bias[l] };
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::conv_same;

    pub(super) fn noise(n: usize, seed: u32) -> Vec<f32> {
        let mut s = seed.wrapping_mul(2654435761).wrapping_add(1);
        (0..n)
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 17;
                s ^= s << 5;
                (s as f32 / u32::MAX as f32) * 2.0 - 1.0
            })
            .collect()
    }

    /// Largest |winograd − direct (f64)| over the scale Σ|w|·max|x| of one output.
    fn relative_error(tile: Tile, shape: Nchw, out: usize, bias: bool) -> f32 {
        let x = noise(shape.len(), 1 + shape.width as u32);
        let wt = noise(out * shape.channels * 9, 7 + out as u32);
        let b = bias.then(|| noise(out, 3));
        let want = conv_same(&x, shape, &wt, out, 3, b.as_deref());
        let f = Filter::new(tile, &wt, out, shape.channels, b.as_deref());
        let got = conv3x3(&x, shape, &f);
        assert_eq!(got.len(), want.len());
        let scale = wt.iter().map(|v| v.abs()).sum::<f32>() / out as f32;
        got.iter()
            .zip(&want)
            .map(|(a, b)| (a - b).abs() / scale)
            .fold(0.0, f32::max)
    }

    pub(super) fn shape(batch: usize, channels: usize, height: usize, width: usize) -> Nchw {
        Nchw {
            batch,
            channels,
            height,
            width,
        }
    }

    #[test]
    fn both_tiles_match_the_direct_convolution_on_edge_and_interior_tiles() {
        // Channel counts that are and are not whole vectors, sizes that are and are not whole
        // tiles, one pixel, more output than input channels and the reverse.
        for (s, o) in [
            (shape(1, 1, 1, 1), 1),
            (shape(1, 3, 5, 7), 2),
            (shape(2, 4, 8, 8), 3),
            (shape(1, 16, 13, 21), 16),
            (shape(2, 40, 9, 30), 24),
            (shape(1, 128, 12, 20), 64),
        ] {
            let e2 = relative_error(Tile::F2, s, o, true);
            let e4 = relative_error(Tile::F4, s, o, true);
            assert!(e2 < 3e-7, "F2 {s:?} → {o}: {e2:e}");
            assert!(e4 < 4e-6, "F4 {s:?} → {o}: {e4:e}");
        }
    }

    #[test]
    fn many_blocks_and_no_bias() {
        let s = shape(2, 64, 48, 40);
        for (tile, tiles) in [(Tile::F2, 2 * 24 * 20), (Tile::F4, 2 * 12 * 10)] {
            let points = match tile {
                Tile::F2 => F2::POINTS,
                Tile::F4 => F4::POINTS,
            };
            assert!(
                block_tiles(points, 64) * 2 < tiles,
                "{tile:?}: several blocks"
            );
            assert!(relative_error(tile, s, 8, false) < 4e-6);
            assert!(relative_error(tile, shape(2, 20, 48, 40), 13, true) < 4e-6);
        }
    }

    #[test]
    fn output_does_not_depend_on_the_thread_count() {
        let s = shape(2, 24, 37, 45);
        let x = noise(s.len(), 5);
        for tile in [Tile::F2, Tile::F4] {
            let f = Filter::new(tile, &noise(32 * 24 * 9, 6), 32, 24, None);
            let run = |threads| {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap()
                    .install(|| conv3x3(&x, s, &f))
            };
            let one = run(1);
            assert_eq!(one, run(3));
            assert_eq!(one, run(8));
        }
    }

    /// Aᵀ[(G g) ⊙ (Bᵀ d)] = the outputs of correlating d with g, in 1-D.
    fn one_dimensional<V: Variant>() {
        let d = [0.5f32, -1.0, 2.0, 3.0, -0.25, 1.5];
        let g = [1.0f32, -2.0, 0.5];
        // Every lane carries the same values.
        let gd = V::weight_1d(g.map(|v| [v; LANES]));
        let bd = V::input_1d(d.map(|v| [v; LANES]));
        let prod: [Lanes; MAX_ALPHA] = std::array::from_fn(|i| [gd[i][0] * bd[i][0]; LANES]);
        let y = V::output_1d(prod).map(|v| v[LANES - 1]);
        for (i, yi) in y.iter().enumerate().take(V::TILE) {
            let want = d[i] * g[0] + d[i + 1] * g[1] + d[i + 2] * g[2];
            assert!((yi - want).abs() < 1e-5, "{i}: {yi} vs {want}");
        }
    }

    #[test]
    fn transforms_reproduce_a_one_dimensional_correlation() {
        one_dimensional::<F2>();
        one_dimensional::<F4>();
    }
}
