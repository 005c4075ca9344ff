//! Single-pass SGM, the mode that races OpenCV's `MODE_SGBM_3WAY`: every row's costs are
//! computed, aggregated along both horizontal directions and the downward paths (from the row
//! above: vertical, and with `paths = 5` the two downward diagonals), and its disparities
//! selected at once (each pixel as its last path, right to left, finishes its sums), so nothing larger than one row of costs and sums per path is stored (a
//! few MB at KITTI's size, instead of 5·W·H·D bytes). No upward path exists: that is the
//! accuracy it gives up (docs/baselines.md).
//!
//! Rows are processed in stripes of [`STRIPE`] rows in parallel; the downward paths of a stripe
//! start [`WARM_UP`] rows above it (those rows are aggregated, not selected). Stripes follow
//! from the image height alone, so the output is the same whatever the thread count.

use super::aggregate::{Kernels, Path, PathState, Penalties, Plain, Prior};
use super::cost::{CostKind, RowCost};
use super::select::{RightView, SelectParams, searchable};
use crate::census::census;
use rayon::prelude::*;

/// Rows per stripe.
pub const STRIPE: usize = 64;
/// Rows above a stripe its downward paths start from.
pub const WARM_UP: usize = 16;

/// A worker's reusable state, costs and sums of one row, and the right view of the row being
/// selected.
type Buffers = (RowState, Vec<u8>, Vec<u16>, RightView);

/// Where a row's disparities go, for a row that is selected (not a stripe's warm-up row).
type Selection<'a> = Option<(SelectParams, &'a mut RightView, &'a mut [f32])>;

/// One row's aggregation state: the downward paths' previous rows and a ping-pong buffer for
/// the horizontal ones.
struct RowState {
    down: Vec<PathState>,
    horizontal: Vec<u16>,
    /// One pixel's new sums of an in-place path, before they replace its previous ones.
    scratch: Vec<u16>,
}

/// Whether a downward path from (x + dx, y − 1) can keep one row of sums, updated in place:
/// scanning x upwards, a pixel reads x + dx ≥ x, which no earlier pixel of the row has
/// overwritten. That halves the state of the vertical path (and of one diagonal with 5 paths),
/// which keeps more of a row's working set in L2.
fn in_place(dx: isize) -> bool {
    dx >= 0
}

/// Aggregates row `y` (costs `cost`, W·D) into `acc` (written, not added to: no clearing), and
/// with `select` picks each pixel's disparity as soon as its sums are final.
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
    mut select: Selection<'_>,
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
        // The first downward path (vertical with 3 paths) steps with the horizontal one in one
        // pass over the pixel's costs and sums, where both continue a path.
        let first_down = st.down.first().and_then(|p| match p.path {
            Path::Previous(dx) => {
                let fx = x as isize + dx;
                (x > 0 && !top && fx >= 0 && fx < w as isize).then_some(fx as usize)
            }
            Path::Horizontal => None,
        });
        let skip = if let Some(fx) = first_down {
            let p = &mut st.down[0];
            let h = Prior {
                prev,
                min: h_min,
                p2: pen.p2_at(row_gray[x], row_gray[x - 1]),
            };
            let v = Prior {
                prev: &p.prev[fx * stride..(fx + 1) * stride],
                min: p.prev_min[fx],
                p2: pen.p2_at(row_gray[x], gray[(y - 1) * w + fx]),
            };
            let out_v = if p.cur.is_empty() {
                &mut st.scratch[..]
            } else {
                &mut p.cur[x * stride..(x + 1) * stride]
            };
            let (hm, vm) = k.step2(c, h, v, pen.p1, cur, out_v, a);
            h_min = hm;
            finish_down(p, &st.scratch, x, stride, vm);
            1
        } else {
            h_min = if x == 0 {
                k.start(c, cur, a, true)
            } else {
                let p2 = pen.p2_at(row_gray[x], row_gray[x - 1]);
                k.step(c, prev, h_min, pen.p1, p2, cur, a, true)
            };
            0
        };
        for p in st.down.iter_mut().skip(skip) {
            let Path::Previous(dx) = p.path else {
                continue;
            };
            let fx = x as isize + dx;
            let out = if p.cur.is_empty() {
                &mut st.scratch[..]
            } else {
                &mut p.cur[x * stride..(x + 1) * stride]
            };
            let m = if top || fx < 0 || fx >= w as isize {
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
            finish_down(p, &st.scratch, x, stride, m);
        }
    }
    for p in st.down.iter_mut().filter(|p| !p.cur.is_empty()) {
        std::mem::swap(&mut p.prev, &mut p.cur);
        std::mem::swap(&mut p.prev_min, &mut p.cur_min);
    }
    // Right to left, the last writer: a pixel's sums are final after its step, and are selected
    // while they are still in L1.
    if let Some((_, right, _)) = select.as_mut() {
        right.reset(w);
    }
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
        if let Some((p, right, out)) = select.as_mut() {
            out[x] = k.select(&a[..searchable(x, d, *p)], x, *p, right);
        }
    }
    if let Some((p, right, out)) = select
        && p.lr_max_diff >= 0.0
    {
        right.check(out, p);
    }
}

/// Stores pixel `x`'s new minimum `m` of a downward path, and for an in-place path its new
/// sums from `scratch` over the previous ones (sentinels untouched).
#[inline(always)]
fn finish_down(p: &mut PathState, scratch: &[u16], x: usize, stride: usize, m: u16) {
    if p.cur.is_empty() {
        p.prev[x * stride + 1..(x + 1) * stride - 1].copy_from_slice(&scratch[1..stride - 1]);
        p.prev_min[x] = m;
    } else {
        p.cur_min[x] = m;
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
    select: Selection<'_>,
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
            select,
        );
    }
    row(Plain, cost, gray, y, top, size, pen, st, acc, select);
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
            // Boxed: a thread-local's value sits in the static TLS block, which the Python
            // extension (loaded by dlopen) must keep small (docs/python.md).
            thread_local! {
                static BUFFERS: std::cell::RefCell<Option<Box<Buffers>>> =
                    const { std::cell::RefCell::new(None) };
            }
            let (mut st, mut cost, mut acc, mut right) = BUFFERS
                .with(|b| b.borrow_mut().take())
                .map(|b| *b)
                .filter(|(st, cost, _, _)| {
                    // The same W and D (so the same sentinels) and the same paths.
                    cost.len() == w * d
                        && st.horizontal.len() == 2 * (d + 2)
                        && st
                            .down
                            .iter()
                            .map(|p| p.path)
                            .eq(down.iter().map(|&dx| Path::Previous(dx)))
                })
                .unwrap_or_else(|| {
                    (
                        row_state(down, w, d),
                        vec![0u8; w * d],
                        vec![0u16; w * d],
                        RightView::default(),
                    )
                });
            for y in start..y1 {
                costs.fill_row((&cl, &cr), (l, r), w, y, &mut cost);
                let select =
                    (y >= y0).then(|| (sel, &mut right, &mut out[(y - y0) * w..(y - y0 + 1) * w]));
                run_row(
                    &cost,
                    l,
                    y,
                    y == start,
                    (w, d),
                    pen,
                    &mut st,
                    &mut acc,
                    select,
                );
            }
            BUFFERS.with(|b| *b.borrow_mut() = Some(Box::new((st, cost, acc, right))));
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
            .map(|&dx| {
                let mut p = PathState::new(Path::Previous(dx), w, d);
                if in_place(dx) {
                    p.cur = Vec::new();
                    p.cur_min = Vec::new();
                }
                p
            })
            .collect(),
        horizontal: vec![super::aggregate::FAR; 2 * (d + 2)],
        scratch: vec![super::aggregate::FAR; d + 2],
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
            None,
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

    #[test]
    fn selecting_during_the_last_path_equals_selecting_whole_rows() {
        // One stripe (h ≤ STRIPE): its sums are the volume's from the top, so selecting each
        // row of `single_pass_volume` with `select_row` must give the fused selection's output,
        // for each selection setting (ties are common with these images' repeating texture).
        let (w, h, d) = (53, STRIPE - 3, 32);
        let img = |s: usize| -> Vec<u8> {
            (0..w * h)
                .map(|i| ((i * 29 + s + (i / w) * 7) % 61 * 4) as u8)
                .collect()
        };
        let (l, r) = (img(0), img(5));
        let pen = Penalties {
            p1: 6,
            p2: 40,
            adaptive_p2: false,
        };
        let cost = super::super::cost::cost_volume(&l, &r, w, h, d, CostKind::Census, (7, 7));
        for diagonals in [false, true] {
            let vol = single_pass_volume(&cost, &l, (w, h, d), pen, diagonals);
            for (uniqueness, lr_max_diff, subpixel, max_disp) in [
                (0, -1.0, false, 32),
                (5, 1.0, true, 32),
                (15, 0.0, false, 20),
            ] {
                let sel = SelectParams {
                    uniqueness,
                    lr_max_diff,
                    subpixel,
                    max_disp,
                };
                let mut rows = vec![0f32; w * h];
                for (y, out) in rows.chunks_mut(w).enumerate() {
                    let sums = &vol[y * w * d..(y + 1) * w * d];
                    super::super::select::select_row(sums, w, d, sel, out);
                }
                let fused = single_pass_select(
                    &l,
                    &r,
                    (w, h),
                    (d, d),
                    CostKind::Census,
                    (7, 7),
                    pen,
                    diagonals,
                    sel,
                );
                let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&fused), bits(&rows), "{sel:?}, diagonals {diagonals}");
                assert!(rows.iter().filter(|v| v.is_nan()).count() < w * h / 2);
            }
        }
    }
}
