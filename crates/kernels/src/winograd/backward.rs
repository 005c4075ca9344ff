//! The two gradients of [`conv3x3`] for training, by the same minimal filtering.
//!
//! The input's gradient is itself a 3×3 convolution (of the output's gradient with every kernel
//! rotated by 180° and its channels swapped), so it reuses the forward pass. The weight's
//! gradient is the adjoint of the forward pass in the transform domain: with `M = A dY Aᵀ` for
//! each output tile's gradient `dY` and `V = Bᵀ d B` for its input patch, `dU[point] = Σ_tiles
//! M[point] · V[point]ᵀ` (one matrix product per point over the tiles), and `dg = Gᵀ dU G`.
//! So both gradients cost the forward pass's (m+2)²/m² multiply-adds per pixel instead of 9.
//!
//! The weight gradient sums over every tile; blocks are summed in [`CHUNKS`] fixed ranges and
//! the ranges in order, so the sum's rounding depends on the shapes only, not on the threads.

use super::*;

/// How many ranges of blocks the weight gradient is summed in before they are added in order.
const CHUNKS: usize = 16;

/// The gradient of `conv3x3(x, weight)` with respect to `x`, given the output's gradient `dy`
/// (`dy_shape`: `[batch, out, height, width]`) and PyTorch's `[out, in, 3, 3]` weights;
/// returns `[batch, in, height, width]`.
///
/// # Panics
/// If the lengths do not match the shapes.
pub fn conv3x3_input_grad(
    tile: Tile,
    dy: &[f32],
    dy_shape: Nchw,
    weight: &[f32],
    in_channels: usize,
) -> Vec<f32> {
    let out_channels = dy_shape.channels;
    assert_eq!(
        weight.len(),
        out_channels * in_channels * 9,
        "3×3 weight length"
    );
    // Tap (ki, kj) of kernel (o, c) becomes tap (2 − ki, 2 − kj) of kernel (c, o).
    let mut rotated = vec![0f32; weight.len()];
    for o in 0..out_channels {
        for c in 0..in_channels {
            for k in 0..9 {
                rotated[(c * out_channels + o) * 9 + 8 - k] = weight[(o * in_channels + c) * 9 + k];
            }
        }
    }
    let filter = Filter::new(tile, &rotated, in_channels, out_channels, None);
    conv3x3(dy, dy_shape, &filter)
}

/// Tiles per block of the weight gradient: 4× the forward pass's, since each block adds a
/// whole `[out × in]` product per point to the sum, and the more tiles it sums the fewer such
/// passes over the sum (F(4×4)'s 36 points made the forward's blocks too short).
fn gradient_block_tiles(points: usize, channels: usize) -> usize {
    ((1usize << 20) / (points * padded(channels))).clamp(48, 960) / 12 * 12
}

/// The gradient of `conv3x3(x, weight)` with respect to the `[out, in, 3, 3]` weights, given
/// the input `x` (`shape`) and the output's gradient `dy` (`[batch, out, height, width]`).
///
/// # Panics
/// If the lengths do not match the shapes.
pub fn conv3x3_weight_grad(
    tile: Tile,
    x: &[f32],
    shape: Nchw,
    dy: &[f32],
    out_channels: usize,
) -> Vec<f32> {
    assert_eq!(x.len(), shape.len(), "input length");
    let dy_shape = Nchw {
        channels: out_channels,
        ..shape
    };
    assert_eq!(dy.len(), dy_shape.len(), "gradient length");
    match tile {
        Tile::F2 => weight_grad::<F2>(x, shape, dy, out_channels),
        Tile::F4 => weight_grad::<F4>(x, shape, dy, out_channels),
    }
}

fn weight_grad<V: Variant>(x: &[f32], shape: Nchw, dy: &[f32], o_n: usize) -> Vec<f32> {
    let c_n = shape.channels;
    let mut dw = vec![0f32; o_n * c_n * 9];
    if shape.is_empty() || o_n == 0 {
        return dw;
    }
    let (th, tw) = (
        shape.height.div_ceil(V::TILE),
        shape.width.div_ceil(V::TILE),
    );
    let (cp, op) = (padded(c_n), padded(o_n));
    let grid = Grid::<V> {
        shape,
        th,
        tw,
        cp,
        op,
        variant: std::marker::PhantomData,
    };
    // The gradient's channels-last copy: the same grid with the output channels as its input.
    let dy_grid = Grid::<V> {
        shape: Nchw {
            channels: o_n,
            ..shape
        },
        cp: op,
        ..grid
    };
    let avx2 = has_avx2();
    let xt = grid.channels_last(x, avx2);
    let gt = dy_grid.channels_last(dy, avx2);
    let tiles = shape.batch * th * tw;
    let nb = gradient_block_tiles(V::POINTS, c_n.max(o_n));
    let blocks = tiles.div_ceil(nb);
    let chunks = CHUNKS.min(blocks);
    let partial: Vec<Vec<f32>> = (0..chunks)
        .into_par_iter()
        .map(|k| {
            let mut du = vec![0f32; V::POINTS * cp * op];
            SCRATCH.with_borrow_mut(|(v, m)| {
                v.resize(v.len().max(V::POINTS * cp * nb), 0.0);
                m.resize(m.len().max(V::POINTS * op * nb), 0.0);
                for bi in k * blocks / chunks..(k + 1) * blocks / chunks {
                    let first = bi * nb;
                    let count = nb.min(tiles - first);
                    grid.transform_input(&xt, first, count, nb, v, avx2);
                    grid.transform_output_grad(&gt, first, count, nb, m, avx2);
                    grid.accumulate(v, m, &mut du, count, nb);
                }
            });
            du
        })
        .collect();
    let mut du = partial[0].clone();
    for p in &partial[1..] {
        for (a, b) in du.iter_mut().zip(p) {
            *a += b;
        }
    }
    // dg = Gᵀ dU G for every kernel: the rows (kj), then the columns (ki).
    let alpha = V::ALPHA;
    dw.par_chunks_mut(c_n * 9)
        .enumerate()
        .for_each(|(o, kernels)| {
            for (c, g) in kernels.chunks_exact_mut(9).enumerate() {
                let at = |i: usize, j: usize| f64::from(du[((i * alpha + j) * cp + c) * op + o]);
                let mut t = [[0f64; 3]; MAX_ALPHA];
                for (i, ti) in t.iter_mut().enumerate().take(alpha) {
                    *ti = V::weight_adjoint_1d(std::array::from_fn(|j| {
                        if j < alpha { at(i, j) } else { 0.0 }
                    }));
                }
                for kj in 0..3 {
                    let col = V::weight_adjoint_1d(std::array::from_fn(|i| t[i][kj]));
                    for (ki, v) in col.iter().enumerate() {
                        g[ki * 3 + kj] = *v as f32;
                    }
                }
            }
        });
    dw
}

impl<V: Variant> Grid<V> {
    /// `m[point][n][o] = (A dY Aᵀ)[point]` for the output-gradient tiles `first..first + count`
    /// of `gt` (channels-last, `op` channels), zero past the image edge.
    fn transform_output_grad(
        &self,
        gt: &[f32],
        first: usize,
        count: usize,
        nb: usize,
        m: &mut [f32],
        avx2: bool,
    ) {
        #[cfg(target_arch = "x86_64")]
        if avx2 {
            // SAFETY: the CPU has AVX2 (checked by the caller).
            return unsafe { self.transform_output_grad_avx2(gt, first, count, nb, m) };
        }
        let _ = avx2;
        self.transform_output_grad_body(gt, first, count, nb, m);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn transform_output_grad_avx2(
        &self,
        gt: &[f32],
        first: usize,
        count: usize,
        nb: usize,
        m: &mut [f32],
    ) {
        self.transform_output_grad_body(gt, first, count, nb, m);
    }

    #[inline(always)]
    fn transform_output_grad_body(
        &self,
        gt: &[f32],
        first: usize,
        count: usize,
        nb: usize,
        m: &mut [f32],
    ) {
        let Nchw {
            height: h,
            width: w,
            ..
        } = self.shape;
        let (op, alpha, tile) = (self.op, V::ALPHA, V::TILE);
        for n in 0..count {
            let (b, ty, tx) = self.tile(first + n);
            let rows = tile.min(h - ty * tile);
            let cols = tile.min(w - tx * tile);
            for o0 in (0..op).step_by(LANES) {
                let mut d = [[[0f32; LANES]; MAX_TILE]; MAX_TILE];
                for (i, row) in d.iter_mut().enumerate().take(rows) {
                    let line = &gt[((b * h + ty * tile + i) * w + tx * tile) * op..];
                    for (j, px) in row.iter_mut().enumerate().take(cols) {
                        *px = line[j * op + o0..][..LANES]
                            .try_into()
                            .expect("LANES values");
                    }
                }
                // A dY: the columns, then (· Aᵀ) the rows.
                let mut s = [[[0f32; LANES]; MAX_TILE]; MAX_ALPHA];
                for j in 0..tile {
                    let col = V::output_adjoint_1d(std::array::from_fn(|i| d[i][j]));
                    for i in 0..alpha {
                        s[i][j] = col[i];
                    }
                }
                for (i, row) in s.iter().enumerate().take(alpha) {
                    let t = V::output_adjoint_1d(*row);
                    for (j, val) in t.iter().enumerate().take(alpha) {
                        m[((i * alpha + j) * nb + n) * op + o0..][..LANES].copy_from_slice(val);
                    }
                }
            }
        }
    }

    /// `du[point] += m[point] · v[point]ᵀ` over the block's `count` tiles: `[op × count] ·
    /// [count × cp]`, `du[point][c][o]`.
    fn accumulate(&self, v: &[f32], m: &[f32], du: &mut [f32], count: usize, nb: usize) {
        let (op, cp) = (self.op, self.cp);
        for p in 0..V::POINTS {
            let lhs = &m[p * nb * op..][..nb * op];
            let rhs = &v[p * nb * cp..][..nb * cp];
            let dst = &mut du[p * cp * op..][..cp * op];
            // SAFETY: lhs holds the [op × count] matrix with (o, n) at n·op + o; rhs the
            // [count × cp] one with (n, c) at n·cp + c; dst the [op × cp] one with (o, c) at
            // c·op + o. All lie inside their slices.
            unsafe {
                gemm::gemm(
                    op,
                    cp,
                    count,
                    dst.as_mut_ptr(),
                    op as isize,
                    1,
                    true,
                    lhs.as_ptr(),
                    op as isize,
                    1,
                    rhs.as_ptr(),
                    1,
                    cp as isize,
                    1.0,
                    1.0,
                    false,
                    false,
                    false,
                    gemm::Parallelism::None,
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::{noise, shape};
    use super::*;
    use crate::reference::conv_same_grads;

    /// Largest |kernel − f64 definition| of both gradients, each over its own largest value.
    fn errors(tile: Tile, s: Nchw, out: usize) -> (f32, f32) {
        let x = noise(s.len(), 11 + s.height as u32);
        let wt = noise(out * s.channels * 9, 13 + out as u32);
        let dy = noise(s.batch * out * s.height * s.width, 17);
        let (want_dx, want_dw) = conv_same_grads(&x, s, &wt, out, 3, &dy);
        let dy_shape = Nchw { channels: out, ..s };
        let dx = conv3x3_input_grad(tile, &dy, dy_shape, &wt, s.channels);
        let dw = conv3x3_weight_grad(tile, &x, s, &dy, out);
        let rel = |got: &[f32], want: &[f32]| {
            assert_eq!(got.len(), want.len());
            let scale = want.iter().fold(0f32, |a, v| a.max(v.abs()));
            got.iter()
                .zip(want)
                .fold(0f32, |a, (g, w)| a.max((g - w).abs() / scale))
        };
        (rel(&dx, &want_dx), rel(&dw, &want_dw))
    }

    #[test]
    fn both_gradients_match_their_definitions() {
        // Partial tiles at both edges, channel counts that are not whole vectors, several
        // blocks (2·24·20 tiles of F2 against blocks of ≤ 240), out > in and the reverse.
        for (s, o) in [
            (shape(1, 1, 1, 1), 1),
            (shape(1, 3, 5, 7), 2),
            (shape(2, 16, 13, 9), 24),
            (shape(1, 40, 9, 30), 8),
            (shape(2, 24, 48, 40), 16),
        ] {
            let (dx2, dw2) = errors(Tile::F2, s, o);
            let (dx4, dw4) = errors(Tile::F4, s, o);
            assert!(dx2 < 1e-6 && dw2 < 1e-6, "F2 {s:?} → {o}: {dx2:e} {dw2:e}");
            assert!(dx4 < 2e-5 && dw4 < 2e-5, "F4 {s:?} → {o}: {dx4:e} {dw4:e}");
        }
    }

    #[test]
    fn weight_gradient_does_not_depend_on_the_thread_count() {
        let s = shape(2, 24, 45, 37);
        let (x, dy) = (noise(s.len(), 3), noise(2 * 20 * 45 * 37, 4));
        for tile in [Tile::F2, Tile::F4] {
            let run = |threads| {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap()
                    .install(|| conv3x3_weight_grad(tile, &x, s, &dy, 20))
            };
            let one = run(1);
            assert_eq!(one, run(3));
            assert_eq!(one, run(8));
        }
    }
}
