//! Time per operation kind while profiling is on: every [`Conv`](crate::conv::Conv) and
//! [`Norm`](crate::norm::Norm) forward records its kind, its shapes and its wall time, so a
//! profile of one network pass says which kind of layer the time goes to (and the rest of the
//! pass, the element-wise work between layers, is the difference to the pass's own time).
//!
//! burn-flex runs each op when it is called, so a forward's wall time is its cost. The backward
//! pass runs inside burn's autodiff all at once; [`replay_conv`] times a recorded convolution's
//! forward and backward on its own, at the recorded shapes, for the backward column.

use burn::prelude::*;
use std::collections::BTreeMap;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

static ON: AtomicBool = AtomicBool::new(false);
static RECORDS: Mutex<Vec<Record>> = Mutex::new(Vec::new());

/// One recorded layer call.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// e.g. `conv 3×3 s1 winograd-f2`, `conv 1×1 s1 burn`, `norm instance`.
    pub kind: String,
    /// The input's `[B, C, H, W]`.
    pub input: [usize; 4],
    /// For a convolution: `[out, in, k, stride]`; for a norm, zeros.
    pub conv: [usize; 4],
    /// Forward wall time, until the output's first element was readable.
    pub elapsed: Duration,
}

/// Starts recording (and forgets earlier records).
pub fn start() {
    if let Ok(mut r) = RECORDS.lock() {
        r.clear();
    }
    ON.store(true, Ordering::Relaxed);
}

/// Stops recording and returns what was recorded since [`start`].
pub fn stop() -> Vec<Record> {
    ON.store(false, Ordering::Relaxed);
    RECORDS
        .lock()
        .map(|mut r| std::mem::take(&mut *r))
        .unwrap_or_default()
}

pub(crate) fn on() -> bool {
    ON.load(Ordering::Relaxed)
}

/// Runs `f`, recording its time under `kind` when profiling is on. The output's first element
/// is read so the op has finished whichever backend runs it.
pub(crate) fn timed(
    kind: impl FnOnce() -> String,
    input: [usize; 4],
    conv: [usize; 4],
    f: impl FnOnce() -> Tensor<4>,
) -> Tensor<4> {
    if !on() {
        return f();
    }
    let t0 = Instant::now();
    let y = f();
    let _ = y.clone().slice([0..1, 0..1, 0..1, 0..1]).into_data();
    let elapsed = t0.elapsed();
    if let Ok(mut r) = RECORDS.lock() {
        r.push(Record {
            kind: kind(),
            input,
            conv,
            elapsed,
        });
    }
    y
}

/// Per kind: calls and total forward time, in the order of the largest total first.
pub fn by_kind(records: &[Record]) -> Vec<(String, usize, Duration)> {
    let mut m: BTreeMap<&str, (usize, Duration)> = BTreeMap::new();
    for r in records {
        let e = m.entry(&r.kind).or_default();
        e.0 += 1;
        e.1 += r.elapsed;
    }
    let mut v: Vec<_> = m
        .into_iter()
        .map(|(k, (n, t))| (k.to_string(), n, t))
        .collect();
    v.sort_by(|a, b| b.2.cmp(&a.2).then(a.0.cmp(&b.0)));
    v
}

/// Median wall time of a recorded convolution's forward and of its forward + backward (weight
/// and input gradients) on `device` (an autodiff device), at the recorded shapes.
pub fn replay_conv(r: &Record, device: &Device, reps: usize) -> Option<(Duration, Duration)> {
    let [o, c, k, s] = r.conv;
    if k == 0 {
        return None;
    }
    let conv = crate::conv::Conv::new([c, o], k, s, None, device);
    let x = || {
        Tensor::<4>::random(
            r.input,
            burn::tensor::Distribution::Normal(0.0, 1.0),
            device,
        )
        .require_grad()
    };
    let median = |mut v: Vec<Duration>| {
        v.sort();
        v[v.len() / 2]
    };
    let (mut fwd, mut both) = (vec![], vec![]);
    for _ in 0..reps.max(1) + 1 {
        let xi = x();
        let t0 = Instant::now();
        let y = conv.forward(xi);
        let _ = y.clone().slice([0..1, 0..1, 0..1, 0..1]).into_data();
        let t1 = Instant::now();
        let grads = y.sum().backward();
        drop(grads);
        let t2 = Instant::now();
        fwd.push(t1 - t0);
        both.push(t2 - t0);
    }
    // The first run warms the allocator and kernels.
    fwd.remove(0);
    both.remove(0);
    Some((median(fwd), median(both)))
}
