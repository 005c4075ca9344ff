//! Semi-global cost aggregation along 8 (or 4) straight paths and disparity selection.
//!
//! Paths are independent of each other, so they are split into two groups, each run by its own
//! thread over the whole image into its own u16 volume: group A carries the horizontal and
//! vertical paths, group B the four diagonals (with 4 paths: A horizontal, B vertical). Each
//! group sweeps top to bottom, then bottom to top on the image flipped in both axes. Selection
//! then sums the two volumes row by row, in parallel. The threads meet only twice per image,
//! never per row, so no time goes to waking threads.
//!
//! L_r(p, d) = C(p, d) + min(L_r(p−r, d), L_r(p−r, d±1) + P1, min_k L_r(p−r, k) + P2) − min_k L_r(p−r, k)
//! with P2 optionally divided by 1 + |I(p) − I(p−r)| (never below P1 + 1).

use super::select::{RightView, SelectParams, select_descending, select_row};

/// Penalties and options of the aggregation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Penalties {
    /// P1: penalty for a disparity change of ±1 px between neighbours along a path.
    pub p1: u16,
    /// P2: penalty for larger disparity jumps.
    pub p2: u16,
    /// Divide P2 by 1 + |I(p) − I(p−r)| (grey levels), never below P1 + 1, so jumps are cheaper at
    /// intensity edges.
    pub adaptive_p2: bool,
}

impl Penalties {
    #[inline(always)]
    pub(super) fn p2_at(&self, a: u8, b: u8) -> u16 {
        if self.adaptive_p2 {
            let di = (i32::from(a) - i32::from(b)).unsigned_abs() as u16;
            (self.p2 / (di + 1)).max(self.p1 + 1)
        } else {
            self.p2
        }
    }
}

/// Sentinel outside the disparity range: adding P1 saturates, so it never wins a minimum.
pub(super) const FAR: u16 = u16::MAX;

/// Lanes per chunk: disparity counts are padded to a multiple of this (see `Sgm`).
pub const LANES: usize = 16;

/// Stores one chunk of path costs at disparity `b` and adds it to (or, `first`, writes) `acc`.
#[inline(always)]
fn emit(v: &[u16; LANES], b: usize, out: &mut [u16], acc: &mut [u16], first: bool) {
    out[b + 1..b + 1 + LANES].copy_from_slice(v);
    let a: &mut [u16; LANES] = (&mut acc[b..b + LANES]).try_into().expect("chunk");
    if first {
        *a = *v;
    } else {
        for j in 0..LANES {
            a[j] = a[j].wrapping_add(v[j]);
        }
    }
}

/// One path step at one pixel. `prev` and `out` hold D + 2 values with a sentinel at each end
/// (disparity i lives at i + 1); writes L(p, ·) to `out`, adds it to `acc` (or, with `first`,
/// overwrites it, so reused buffers need no clearing), returns its minimum. D is a multiple of
/// [`LANES`]; the work is done on fixed-size chunks, which LLVM turns into vector code reliably.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn step_impl(
    cost: &[u8],
    prev: &[u16],
    prev_min: u16,
    p1: u16,
    p2: u16,
    out: &mut [u16],
    acc: &mut [u16],
    first: bool,
) -> u16 {
    let n = cost.len();
    debug_assert_eq!(n % LANES, 0);
    let big = prev_min.saturating_add(p2);
    let mut m = [u16::MAX; LANES];
    for c in 0..n / LANES {
        let b = c * LANES;
        let lo: &[u16; LANES] = prev[b..b + LANES].try_into().expect("chunk");
        let mid: &[u16; LANES] = prev[b + 1..b + 1 + LANES].try_into().expect("chunk");
        let hi: &[u16; LANES] = prev[b + 2..b + 2 + LANES].try_into().expect("chunk");
        let cc: &[u8; LANES] = cost[b..b + LANES].try_into().expect("chunk");
        let mut v = [0u16; LANES];
        for j in 0..LANES {
            let nb = lo[j].min(hi[j]).saturating_add(p1);
            v[j] = mid[j].min(nb).min(big) - prev_min + u16::from(cc[j]);
            m[j] = m[j].min(v[j]);
        }
        emit(&v, b, out, acc, first);
    }
    m.into_iter().min().unwrap_or(u16::MAX)
}

/// One path's side of a step: the previous pixel's sums (D + 2 values with sentinels), their
/// minimum, and the P2 between the two pixels.
#[derive(Clone, Copy)]
pub(super) struct Prior<'a> {
    pub(super) prev: &'a [u16],
    pub(super) min: u16,
    pub(super) p2: u16,
}

/// Two paths' steps at one pixel in one pass over its costs: [`step_impl`] for `a` (writing
/// `acc`) and for `b` (adding to it), with one load of the costs and one store of `acc`.
/// Returns both minima.
#[inline(always)]
fn step2_impl(
    cost: &[u8],
    a: Prior,
    b: Prior,
    p1: u16,
    out_a: &mut [u16],
    out_b: &mut [u16],
    acc: &mut [u16],
) -> (u16, u16) {
    let n = cost.len();
    debug_assert_eq!(n % LANES, 0);
    let (big_a, big_b) = (a.min.saturating_add(a.p2), b.min.saturating_add(b.p2));
    let (mut ma, mut mb) = ([u16::MAX; LANES], [u16::MAX; LANES]);
    let chunk =
        |v: &[u16], at: usize| -> [u16; LANES] { v[at..at + LANES].try_into().expect("chunk") };
    for c in 0..n / LANES {
        let o = c * LANES;
        let (lo_a, mid_a, hi_a) = (chunk(a.prev, o), chunk(a.prev, o + 1), chunk(a.prev, o + 2));
        let (lo_b, mid_b, hi_b) = (chunk(b.prev, o), chunk(b.prev, o + 1), chunk(b.prev, o + 2));
        let cc: &[u8; LANES] = cost[o..o + LANES].try_into().expect("chunk");
        let (mut va, mut vb) = ([0u16; LANES], [0u16; LANES]);
        for j in 0..LANES {
            let nb = lo_a[j].min(hi_a[j]).saturating_add(p1);
            va[j] = mid_a[j].min(nb).min(big_a) - a.min + u16::from(cc[j]);
            let nb = lo_b[j].min(hi_b[j]).saturating_add(p1);
            vb[j] = mid_b[j].min(nb).min(big_b) - b.min + u16::from(cc[j]);
            ma[j] = ma[j].min(va[j]);
            mb[j] = mb[j].min(vb[j]);
        }
        out_a[o + 1..o + 1 + LANES].copy_from_slice(&va);
        out_b[o + 1..o + 1 + LANES].copy_from_slice(&vb);
        let s: &mut [u16; LANES] = (&mut acc[o..o + LANES]).try_into().expect("chunk");
        for j in 0..LANES {
            s[j] = va[j].wrapping_add(vb[j]);
        }
    }
    let min = |m: [u16; LANES]| m.into_iter().min().unwrap_or(u16::MAX);
    (min(ma), min(mb))
}

/// The first pixel of a path: L = C.
#[inline(always)]
fn start_impl(cost: &[u8], out: &mut [u16], acc: &mut [u16], first: bool) -> u16 {
    let n = cost.len();
    let mut m = [u16::MAX; LANES];
    for c in 0..n / LANES {
        let b = c * LANES;
        let cc: &[u8; LANES] = cost[b..b + LANES].try_into().expect("chunk");
        let v: [u16; LANES] = std::array::from_fn(|j| u16::from(cc[j]));
        for j in 0..LANES {
            m[j] = m[j].min(v[j]);
        }
        emit(&v, b, out, acc, first);
    }
    m.into_iter().min().unwrap_or(u16::MAX)
}

/// Declares the per-pixel kernels once and compiles them once per instruction set: the
/// [`Kernels`] trait, its plain implementation and, on x86-64, its AVX2 one (each method a
/// `#[target_feature]` function). They are separate (not inlined) functions on purpose: as
/// function arguments the slices keep their no-alias guarantee, which is what lets the loops
/// vectorise.
macro_rules! kernels {
    ($($(#[$doc:meta])* fn $name:ident($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty = $imp:ident;)*) => {
        #[allow(clippy::too_many_arguments)]
        pub(super) trait Kernels: Copy + Send + Sync {
            $($(#[$doc])* fn $name(self, $($arg: $ty),*) -> $ret;)*
        }

        impl Kernels for Plain {
            $(
                #[inline(never)]
                fn $name(self, $($arg: $ty),*) -> $ret {
                    $imp($($arg),*)
                }
            )*
        }

        #[cfg(target_arch = "x86_64")]
        impl Kernels for Avx2 {
            $(
                #[inline(always)]
                fn $name(self, $($arg: $ty),*) -> $ret {
                    #[target_feature(enable = "avx2")]
                    #[allow(clippy::too_many_arguments)]
                    unsafe fn avx2($($arg: $ty),*) -> $ret {
                        $imp($($arg),*)
                    }
                    // SAFETY: an `Avx2` value exists only when the CPU supports AVX2.
                    unsafe { avx2($($arg),*) }
                }
            )*
        }
    };
}

kernels! {
    /// One path step ([`step_impl`]).
    fn step(
        cost: &[u8],
        prev: &[u16],
        prev_min: u16,
        p1: u16,
        p2: u16,
        out: &mut [u16],
        acc: &mut [u16],
        first: bool,
    ) -> u16 = step_impl;
    /// A path's first pixel ([`start_impl`]).
    fn start(cost: &[u8], out: &mut [u16], acc: &mut [u16], first: bool) -> u16 = start_impl;
    /// Two paths' steps in one pass ([`step2_impl`]): `a` writes `acc`, `b` adds to it.
    fn step2(
        cost: &[u8],
        a: Prior,
        b: Prior,
        p1: u16,
        out_a: &mut [u16],
        out_b: &mut [u16],
        acc: &mut [u16],
    ) -> (u16, u16) = step2_impl;
    /// Selects pixel `x` from its final sums `s` (its searchable disparities) and offers them
    /// to the right view ([`select_descending`]).
    fn select(s: &[u16], x: usize, p: SelectParams, right: &mut RightView) -> f32 = select_descending;
}

/// The kernels as the compiler builds them for any CPU.
#[derive(Clone, Copy)]
pub(super) struct Plain;

/// AVX2 kernels; only constructed after the CPU was found to support AVX2.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
pub(super) struct Avx2(pub(super) ());

/// Where a path comes from, in the sweep's (possibly flipped) coordinates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Path {
    /// From (x − 1, y).
    Horizontal,
    /// From (x + dx, y − 1), dx ∈ {−1, 0, 1}.
    Previous(isize),
}

/// State of one path between rows.
pub(super) struct PathState {
    pub(super) path: Path,
    pub(super) prev: Vec<u16>,
    pub(super) cur: Vec<u16>,
    pub(super) prev_min: Vec<u16>,
    pub(super) cur_min: Vec<u16>,
}

impl PathState {
    pub(super) fn new(path: Path, w: usize, d: usize) -> Self {
        let len = if path == Path::Horizontal {
            2 * (d + 2)
        } else {
            w * (d + 2)
        };
        let mins = if path == Path::Horizontal { 1 } else { w };
        PathState {
            path,
            prev: vec![FAR; len],
            cur: vec![FAR; len],
            prev_min: vec![0; mins],
            cur_min: vec![0; mins],
        }
    }
}

/// Geometry shared by the sweeps.
#[derive(Clone, Copy)]
struct Grid<'a> {
    cost: &'a [u8],
    gray: &'a [u8],
    w: usize,
    h: usize,
    d: usize,
    flip: bool,
}

impl Grid<'_> {
    #[inline(always)]
    fn real(&self, x: usize, y: usize) -> usize {
        if self.flip {
            (self.h - 1 - y) * self.w + (self.w - 1 - x)
        } else {
            y * self.w + x
        }
    }
}

/// Runs the paths of one group over virtual row `y`, adding into `acc` (the real row's W×D sums,
/// zeroed by the caller). Pixels are the outer loop and paths the inner one, so each pixel's
/// sums stay in L1 while all its paths are added.
/// With `overwrite`, the group's first path writes `acc` instead of adding to it.
fn row_group<K: Kernels>(
    k: K,
    g: &Grid,
    y: usize,
    paths: &mut [PathState],
    pen: Penalties,
    acc: &mut [u16],
    overwrite: bool,
) {
    let (w, d) = (g.w, g.d);
    let stride = d + 2;
    let real_row = if g.flip { g.h - 1 - y } else { y };
    for x in 0..w {
        let p = g.real(x, y);
        let c = &g.cost[p * d..(p + 1) * d];
        let ax = p - real_row * w;
        let a = &mut acc[ax * d..(ax + 1) * d];
        for (pi, st) in paths.iter_mut().enumerate() {
            let first = overwrite && pi == 0;
            match st.path {
                Path::Horizontal => {
                    // Ping-pong between the two halves of the buffer.
                    let (lo, hi) = st.prev.split_at_mut(stride);
                    let (prev, cur) = if x % 2 == 0 { (&*hi, lo) } else { (&*lo, hi) };
                    st.prev_min[0] = if x == 0 {
                        k.start(c, cur, a, first)
                    } else {
                        let p2 = pen.p2_at(g.gray[p], g.gray[g.real(x - 1, y)]);
                        k.step(c, prev, st.prev_min[0], pen.p1, p2, cur, a, first)
                    };
                }
                Path::Previous(dx) => {
                    let fx = x as isize + dx;
                    let out = &mut st.cur[x * stride..(x + 1) * stride];
                    st.cur_min[x] = if y == 0 || fx < 0 || fx >= w as isize {
                        k.start(c, out, a, first)
                    } else {
                        let fx = fx as usize;
                        let p2 = pen.p2_at(g.gray[p], g.gray[g.real(fx, y - 1)]);
                        k.step(
                            c,
                            &st.prev[fx * stride..(fx + 1) * stride],
                            st.prev_min[fx],
                            pen.p1,
                            p2,
                            out,
                            a,
                            first,
                        )
                    };
                }
            }
        }
    }
    for st in paths.iter_mut() {
        if st.path != Path::Horizontal {
            std::mem::swap(&mut st.prev, &mut st.cur);
            std::mem::swap(&mut st.prev_min, &mut st.cur_min);
        }
    }
}

/// `row_group` with the best kernels this CPU runs (the same integer arithmetic either way).
fn run_row_group(
    g: &Grid,
    y: usize,
    paths: &mut [PathState],
    pen: Penalties,
    acc: &mut [u16],
    overwrite: bool,
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        return row_group(Avx2(()), g, y, paths, pen, acc, overwrite);
    }
    row_group(Plain, g, y, paths, pen, acc, overwrite);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn add_row_avx2(row: &mut [u16], b: &[u16]) {
    add_row_plain(row, b);
}

#[inline(always)]
fn add_row_plain(row: &mut [u16], b: &[u16]) {
    for (r, v) in row.iter_mut().zip(b) {
        *r = r.wrapping_add(*v);
    }
}

fn add_row(row: &mut [u16], b: &[u16]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        return unsafe { add_row_avx2(row, b) };
    }
    add_row_plain(row, b);
}

/// Runs a path group forward then backward over the image into `acc`, which the forward
/// sweep's first path overwrites (no clearing needed).
#[allow(clippy::too_many_arguments)]
fn run_group(
    cost: &[u8],
    gray: &[u8],
    w: usize,
    h: usize,
    d: usize,
    pen: Penalties,
    paths: &[Path],
    acc: &mut [u16],
) {
    let row_len = w * d;
    for flip in [false, true] {
        let g = Grid {
            cost,
            gray,
            w,
            h,
            d,
            flip,
        };
        let mut states: Vec<PathState> = paths.iter().map(|&p| PathState::new(p, w, d)).collect();
        for yv in 0..h {
            let y = if flip { h - 1 - yv } else { yv };
            run_row_group(
                &g,
                yv,
                &mut states,
                pen,
                &mut acc[y * row_len..(y + 1) * row_len],
                !flip,
            );
        }
    }
}

/// The two path groups.
fn group_paths(four: bool) -> (Vec<Path>, Vec<Path>) {
    if four {
        (vec![Path::Horizontal], vec![Path::Previous(0)])
    } else {
        (
            vec![Path::Horizontal, Path::Previous(0)],
            vec![Path::Previous(-1), Path::Previous(1)],
        )
    }
}

/// Fills the two partial-sum volumes `a` (group A) and `b` (group B), each W·H·D long.
#[allow(clippy::too_many_arguments)]
pub fn aggregate_into(
    cost: &[u8],
    gray: &[u8],
    w: usize,
    h: usize,
    d: usize,
    pen: Penalties,
    four: bool,
    a: &mut [u16],
    b: &mut [u16],
) {
    assert_eq!(cost.len(), w * h * d);
    assert!(a.len() == cost.len() && b.len() == cost.len());
    let (pa, pb) = group_paths(four);
    rayon::join(
        || run_group(cost, gray, w, h, d, pen, &pa, a),
        || run_group(cost, gray, w, h, d, pen, &pb, b),
    );
}

/// The two partial-sum volumes (group A, group B) of the cost volume.
pub fn aggregate(
    cost: &[u8],
    gray: &[u8],
    w: usize,
    h: usize,
    d: usize,
    pen: Penalties,
    four: bool,
) -> (Vec<u16>, Vec<u16>) {
    let n = w * h * d;
    let (mut a, mut b) = (vec![0u16; n], vec![0u16; n]);
    aggregate_into(cost, gray, w, h, d, pen, four, &mut a, &mut b);
    (a, b)
}

/// Aggregates the cost volume and selects the left disparities (NaN where rejected).
#[allow(clippy::too_many_arguments)]
pub fn aggregate_select(
    cost: &[u8],
    gray: &[u8],
    w: usize,
    h: usize,
    d: usize,
    pen: Penalties,
    four: bool,
    sel: SelectParams,
) -> Vec<f32> {
    use rayon::prelude::*;
    let n = w * h * d;
    // Reused between calls on the same thread: a fresh 2×2·W·H·D bytes per frame cost more in
    // page faults than the aggregation itself.
    thread_local! {
        static VOLUMES: std::cell::RefCell<(Vec<u16>, Vec<u16>)> = const { std::cell::RefCell::new((Vec::new(), Vec::new())) };
    }
    let (mut a, mut b) = VOLUMES.with(|v| std::mem::take(&mut *v.borrow_mut()));
    if a.len() < n {
        a.resize(n, 0);
        b.resize(n, 0);
    }
    aggregate_into(cost, gray, w, h, d, pen, four, &mut a[..n], &mut b[..n]);
    let row_len = w * d;
    let mut disp = vec![f32::NAN; w * h];
    disp.par_chunks_mut(w)
        .zip(a[..n].par_chunks_mut(row_len))
        .zip(b[..n].par_chunks(row_len))
        .for_each(|((out, ra), rb)| {
            add_row(ra, rb);
            select_row(ra, w, d, sel, out);
        });
    VOLUMES.with(|v| *v.borrow_mut() = (a, b));
    disp
}

/// The summed volume S (for tests): aggregation without selection.
pub fn aggregate_volume(
    cost: &[u8],
    gray: &[u8],
    w: usize,
    h: usize,
    d: usize,
    pen: Penalties,
    four: bool,
) -> Vec<u16> {
    let (mut a, b) = aggregate(cost, gray, w, h, d, pen, four);
    add_row(&mut a, &b);
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_matches_the_recurrence_by_hand() {
        // prev = [5, 1, 9, 20, 20, …], min 1, P1 = 2, P2 = 4; cost 3 everywhere (16 disparities).
        let mut prev = [20u16; 18];
        prev[0] = FAR;
        prev[17] = FAR;
        prev[1..4].copy_from_slice(&[5, 1, 9]);
        let (mut out, mut acc) = ([0u16; 18], [10u16; 16]);
        let m = Plain.step(&[3; 16], &prev, 1, 2, 4, &mut out, &mut acc, false);
        // d0: min(5, 1+2, 1+4) − 1 = 2 → 5; d1: min(1, …) − 1 = 0 → 3; d2: min(9, 3, 5) − 1 = 2 → 5;
        // d3…: min(20, 11 or 22, 5) − 1 = 4 → 7.
        assert_eq!(&out[1..5], &[5, 3, 5, 7]);
        assert_eq!(&acc[..4], &[15, 13, 15, 17]);
        assert_eq!(m, 3);
        let mut fresh = [99u16; 16];
        Plain.step(&[3; 16], &prev, 1, 2, 4, &mut out, &mut fresh, true);
        assert_eq!(&fresh[..4], &[5, 3, 5, 7], "first path overwrites");
    }

    #[test]
    fn flat_volume_aggregates_to_path_count_times_cost() {
        let (w, h, d) = (5, 4, 16);
        let cost = vec![2u8; w * h * d];
        let gray = vec![0u8; w * h];
        let pen = Penalties {
            p1: 3,
            p2: 9,
            adaptive_p2: false,
        };
        assert!(
            aggregate_volume(&cost, &gray, w, h, d, pen, false)
                .iter()
                .all(|&v| v == 16)
        );
        assert!(
            aggregate_volume(&cost, &gray, w, h, d, pen, true)
                .iter()
                .all(|&v| v == 8)
        );
    }

    const EIGHT: [(i32, i32); 8] = [
        (1, 0),
        (-1, 0),
        (0, 1),
        (0, -1),
        (1, 1),
        (-1, -1),
        (1, -1),
        (-1, 1),
    ];

    #[test]
    fn eight_paths_equal_the_direct_recurrence() {
        let (w, h, d) = (9, 7, 16);
        let cost = super::super::reference::test_volume(w, h, d);
        let gray = vec![0u8; w * h];
        let pen = Penalties {
            p1: 3,
            p2: 11,
            adaptive_p2: false,
        };
        assert_eq!(
            aggregate_volume(&cost, &gray, w, h, d, pen, false),
            super::super::reference::reference(&cost, (w, h, d), &EIGHT, (3, 11))
        );
    }
}
