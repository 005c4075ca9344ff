//! Single-pass SGM, the mode that races OpenCV's `MODE_SGBM_3WAY`: every row's costs are
//! computed, aggregated along both horizontal directions and the downward paths (from the row
//! above: vertical, and with `paths = 5` the two downward diagonals), and its disparities
//! selected at once, so nothing larger than one row of costs and sums per path is stored (a
//! few MB at KITTI's size, instead of 5·W·H·D bytes). No upward path exists: that is the
//! accuracy it gives up (docs/baselines.md).
//!
//! Rows are processed in stripes of [`STRIPE`] rows in parallel; the downward paths of a stripe
//! start [`WARM_UP`] rows above it (those rows are aggregated, not selected). Stripes follow
//! from the image height alone, so the output is the same whatever the thread count.

use super::aggregate::{Kernels, Path, PathState, Penalties, Plain};
use super::cost::{CostKind, RowCost};
use super::select::{SelectParams, select_row};
use crate::census::census;
use rayon::prelude::*;

/// Rows per stripe.
pub const STRIPE: usize = 64;
/// Rows above a stripe its downward paths start from.
pub const WARM_UP: usize = 16;

/// A worker's reusable state, costs and sums of one row.
type Buffers = (RowState, Vec<u8>, Vec<u16>);

/// One row's aggregation state: the downward paths' previous rows and a ping-pong buffer for
/// the horizontal ones.
struct RowState {
    down: Vec<PathState>,
    horizontal: Vec<u16>,
}

/// Aggregates row `y` (costs `cost`, W·D) into `acc` (written, not added to: no clearing).
/// `top`: the first row of this stripe's run, where the downward paths start.
#[allow(clippy::too_many_arguments)]
fn row<K: Kernels>(
    k: K,
    cost: &[u8],
    gray: &[u8],
    y: usize,
    top: bool,
    (w, d): (usize, usize),
    pen: Penalties,
    st: &mut RowState,
    acc: &mut [u16],
) {
    let stride = d + 2;
    let row_gray = &gray[y * w..(y + 1) * w];
    let mut h_min = 0;
    for x in 0..w {
        let c = &cost[x * d..(x + 1) * d];
        let a = &mut acc[x * d..(x + 1) * d];
        // Left to right, the first writer of the pixel's sums.
        let (lo, hi) = st.horizontal.split_at_mut(stride);
        let (prev, cur) = if x % 2 == 0 { (&*hi, lo) } else { (&*lo, hi) };
        h_min = if x == 0 {
            k.start(c, cur, a, true)
        } else {
            let p2 = pen.p2_at(row_gray[x], row_gray[x - 1]);
            k.step(c, prev, h_min, pen.p1, p2, cur, a, true)
        };
        for p in st.down.iter_mut() {
            let Path::Previous(dx) = p.path else {
                continue;
            };
            let fx = x as isize + dx;
            let out = &mut p.cur[x * stride..(x + 1) * stride];
            p.cur_min[x] = if top || fx < 0 || fx >= w as isize {
                k.start(c, out, a, false)
            } else {
                let fx = fx as usize;
                let p2 = pen.p2_at(row_gray[x], gray[(y - 1) * w + fx]);
                k.step(
                    c,
                    &p.prev[fx * stride..(fx + 1) * stride],
                    p.prev_min[fx],
                    pen.p1,
                    p2,
                    out,
                    a,
                    false,
                )
            };
        }
    }
    for p in st.down.iter_mut() {
        std::mem::swap(&mut p.prev, &mut p.cur);
        std::mem::swap(&mut p.prev_min, &mut p.cur_min);
    }
    // Right to left.
    for (i, x) in (0..w).rev().enumerate() {
        let c = &cost[x * d..(x + 1) * d];
        let a = &mut acc[x * d..(x + 1) * d];
        let (lo, hi) = st.horizontal.split_at_mut(stride);
        let (prev, cur) = if i % 2 == 0 { (&*hi, lo) } else { (&*lo, hi) };
        h_min = if i == 0 {
            k.start(c, cur, a, false)
        } else {
            let p2 = pen.p2_at(row_gray[x], row_gray[x + 1]);
            k.step(c, prev, h_min, pen.p1, p2, cur, a, false)
        };
    }
}

/// [`row`] with the best kernels this CPU runs (the same integer arithmetic either way).
#[allow(clippy::too_many_arguments)]
fn run_row(
    cost: &[u8],
    gray: &[u8],
    y: usize,
    top: bool,
    size: (usize, usize),
    pen: Penalties,
    st: &mut RowState,
    acc: &mut [u16],
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        return row(
            super::aggregate::Avx2(()),
            cost,
            gray,
            y,
            top,
            size,
            pen,
            st,
            acc,
        );
    }
    row(Plain, cost, gray, y, top, size, pen, st, acc);
}

/// Left disparities (NaN where rejected) of grey images `l`, `r` (w×h), `d` disparities of
/// which `d_real` are searched, with 3 paths (both horizontal directions and vertical) or, with
/// `diagonals`, 5.
#[allow(clippy::too_many_arguments)]
pub fn single_pass_select(
    l: &[u8],
    r: &[u8],
    (w, h): (usize, usize),
    (d, d_real): (usize, usize),
    kind: CostKind,
    window: (usize, usize),
    pen: Penalties,
    diagonals: bool,
    sel: SelectParams,
) -> Vec<f32> {
    let (cl, cr) = rayon::join(
        || census(l, w, h, window.0, window.1),
        || census(r, w, h, window.0, window.1),
    );
    let costs = RowCost::new(kind, window, d, d_real);
    let down: &[isize] = if diagonals { &[-1, 0, 1] } else { &[0] };
    let mut disp = vec![f32::NAN; w * h];
    disp.par_chunks_mut(STRIPE * w)
        .enumerate()
        .for_each(|(s, out)| {
            let (y0, y1) = (s * STRIPE, ((s + 1) * STRIPE).min(h));
            let start = y0.saturating_sub(WARM_UP);
            // A worker's buffers are reused by its next stripe and call (as the two-sweep
            // mode's volumes are): fresh pages cost more than the aggregation of a stripe.
            thread_local! {
                static BUFFERS: std::cell::RefCell<Option<Buffers>> =
                    const { std::cell::RefCell::new(None) };
            }
            let (mut st, mut cost, mut acc) = BUFFERS
                .with(|b| b.borrow_mut().take())
                .filter(|(st, cost, _)| {
                    // The same W and D (so the same sentinels) and the same paths.
                    cost.len() == w * d
                        && st.horizontal.len() == 2 * (d + 2)
                        && st
                            .down
                            .iter()
                            .map(|p| p.path)
                            .eq(down.iter().map(|&dx| Path::Previous(dx)))
                })
                .unwrap_or_else(|| (row_state(down, w, d), vec![0u8; w * d], vec![0u16; w * d]));
            for y in start..y1 {
                costs.fill_row((&cl, &cr), (l, r), w, y, &mut cost);
                run_row(&cost, l, y, y == start, (w, d), pen, &mut st, &mut acc);
                if y >= y0 {
                    select_row(&acc, w, d, sel, &mut out[(y - y0) * w..(y - y0 + 1) * w]);
                }
            }
            BUFFERS.with(|b| *b.borrow_mut() = Some((st, cost, acc)));
        });
    disp
}

/// Fresh path state: the downward paths at horizontal offsets `down` and the horizontal
/// buffer. (A reused one needs no reset: every row of a stripe's first row starts its paths,
/// and no kernel writes the sentinels.)
fn row_state(down: &[isize], w: usize, d: usize) -> RowState {
    RowState {
        down: down
            .iter()
            .map(|&dx| PathState::new(Path::Previous(dx), w, d))
            .collect(),
        horizontal: vec![super::aggregate::FAR; 2 * (d + 2)],
    }
}

/// The summed volume of a cost volume (for tests): one stripe from the top, no selection.
pub fn single_pass_volume(
    cost: &[u8],
    gray: &[u8],
    (w, h, d): (usize, usize, usize),
    pen: Penalties,
    diagonals: bool,
) -> Vec<u16> {
    let down: &[isize] = if diagonals { &[-1, 0, 1] } else { &[0] };
    let mut st = row_state(down, w, d);
    let mut out = vec![0u16; w * h * d];
    for y in 0..h {
        let span = y * w * d..(y + 1) * w * d;
        run_row(
            &cost[span.clone()],
            gray,
            y,
            y == 0,
            (w, d),
            pen,
            &mut st,
            &mut out[span],
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::reference::reference;
    use super::*;

    #[test]
    fn three_and_five_paths_equal_the_direct_recurrence() {
        let (w, h, d) = (11, 6, 16);
        let cost = super::super::reference::test_volume(w, h, d);
        let gray = vec![0u8; w * h];
        let pen = Penalties {
            p1: 3,
            p2: 11,
            adaptive_p2: false,
        };
        let three = [(1, 0), (-1, 0), (0, 1)];
        assert_eq!(
            single_pass_volume(&cost, &gray, (w, h, d), pen, false),
            reference(&cost, (w, h, d), &three, (3, 11))
        );
        let five = [(1, 0), (-1, 0), (0, 1), (1, 1), (-1, 1)];
        assert_eq!(
            single_pass_volume(&cost, &gray, (w, h, d), pen, true),
            reference(&cost, (w, h, d), &five, (3, 11))
        );
    }

    #[test]
    fn the_output_does_not_depend_on_the_thread_count() {
        let (w, h) = (40, STRIPE * 2 + 9);
        let img = |s: usize| -> Vec<u8> {
            (0..w * h)
                .map(|i| ((i * 37 + s + (i / w) * 11) % 251) as u8)
                .collect()
        };
        let (l, r) = (img(0), img(3));
        let sel = SelectParams {
            uniqueness: 5,
            lr_max_diff: 1.0,
            subpixel: true,
            max_disp: 16,
        };
        let pen = Penalties {
            p1: 6,
            p2: 40,
            adaptive_p2: false,
        };
        let run = |threads: usize| -> Vec<u32> {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                single_pass_select(
                    &l,
                    &r,
                    (w, h),
                    (16, 16),
                    CostKind::Census,
                    (7, 7),
                    pen,
                    true,
                    sel,
                )
            })
            .iter()
            .map(|v| v.to_bits())
            .collect()
        };
        assert_eq!(run(1), run(2));
        assert_eq!(run(1), run(3));
    }
}
