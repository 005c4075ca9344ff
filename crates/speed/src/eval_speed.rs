//! Speed of scoring: one frame, and a folder of frames scored in parallel.

use crate::error::{BenchError, Result};
use crate::perf::{median, time};
use metrics::load::from_files;
use metrics::{Protocol, evaluate};
use std::path::Path;

/// Median seconds to read `pred` and `gt` and score them under `protocol`.
pub fn time_frame(protocol: &Protocol, pred: &Path, gt: &Path, reps: usize) -> Result<f64> {
    let mut t = Vec::new();
    for _ in 0..reps {
        let (s, r) = time(|| {
            let sample = from_files("frame", pred, gt, None, None, None)?;
            let scored = protocol.score(&sample)?;
            Ok::<_, metrics::MetricsError>(protocol.aggregate(std::slice::from_ref(&scored)))
        });
        r?;
        t.push(s);
    }
    Ok(median(&t))
}

/// Median seconds to score an already loaded frame (no file reading).
pub fn time_score_only(protocol: &Protocol, pred: &Path, gt: &Path, reps: usize) -> Result<f64> {
    let sample = from_files("frame", pred, gt, None, None, None)?;
    let mut t = Vec::new();
    for _ in 0..reps {
        let (s, r) = time(|| protocol.score(&sample));
        r?;
        t.push(s);
    }
    Ok(median(&t))
}

/// Seconds to score `n` copies of a frame pair (named 000000 …) in `dir` with `threads`.
pub fn time_folder(protocol: &Protocol, dir: &Path, n: usize, threads: usize) -> Result<f64> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|source| BenchError::Threads { threads, source })?;
    let ids: Vec<String> = (0..n).map(|i| format!("{i:06}")).collect();
    let load = |id: &str| {
        from_files(
            id,
            &dir.join(format!("pred/{id}.png")),
            &dir.join(format!("gt/{id}.png")),
            None,
            None,
            None,
        )
        .map(Some)
    };
    let (t, r) = time(|| pool.install(|| evaluate(protocol, &ids, &load, &|| {})));
    r?;
    Ok(t)
}
