//! Timing a model on one pair, and an external reference (OpenCV) on the same files.

use crate::error::{BenchError, Result};
use crate::perf::{median, time};
use matcher::{Matcher, StereoInput};
use std::path::Path;
use stereo_io::{DisparityMap, Image};

/// Median seconds of `reps` predictions (after one warm-up) and the last prediction.
pub fn time_model(
    m: &dyn Matcher,
    left: &Image,
    right: &Image,
    max_disp: usize,
    reps: usize,
) -> Result<(f64, DisparityMap)> {
    let mut input = StereoInput::new(left, right);
    input.max_disp = Some(max_disp);
    let mut last = m
        .predict(&input)
        .map_err(|e| BenchError::Other(e.to_string()))?;
    let mut t = Vec::new();
    for _ in 0..reps {
        let (s, r) = time(|| m.predict(&input));
        last = r.map_err(|e| BenchError::Other(e.to_string()))?;
        t.push(s);
    }
    Ok((median(&t), last))
}

/// A process's peak resident memory and how much of it one computation added (MB).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Memory {
    pub peak_mb: f64,
    pub work_mb: f64,
}

/// [`Memory`] of one prediction of `m` in this process (call it in a fresh one).
pub fn model_memory(
    m: &dyn Matcher,
    left: &Image,
    right: &Image,
    max_disp: usize,
) -> Result<Memory> {
    let mut input = StereoInput::new(left, right);
    input.max_disp = Some(max_disp);
    let before = crate::net_speed::rss_mb().unwrap_or(f64::NAN);
    m.predict(&input)
        .map_err(|e| BenchError::Other(e.to_string()))?;
    let peak = crate::net_speed::peak_rss_mb().unwrap_or(f64::NAN);
    Ok(Memory {
        peak_mb: peak,
        work_mb: peak - before,
    })
}

/// Runs `benches/sgm_opencv.py` (OpenCV StereoSGBM) on the pair; returns the median seconds,
/// its disparity and its memory.
pub fn time_opencv(
    python: &str,
    repo: &Path,
    left: &Path,
    right: &Path,
    max_disp: usize,
    mode: &str,
    reps: usize,
) -> Result<(f64, DisparityMap, Memory)> {
    let dir = tempfile::tempdir().map_err(|e| BenchError::Other(e.to_string()))?;
    let out = dir.path().join("cv.pfm");
    let o = std::process::Command::new(python)
        .arg(repo.join("benches/sgm_opencv.py"))
        .args([
            left.display().to_string(),
            right.display().to_string(),
            max_disp.to_string(),
            mode.to_string(),
            reps.to_string(),
            out.display().to_string(),
        ])
        .output()
        .map_err(|e| BenchError::Other(format!("{python}: {e}")))?;
    if !o.status.success() {
        return Err(BenchError::Other(format!(
            "OpenCV script failed: {}",
            String::from_utf8_lossy(&o.stderr)
                .lines()
                .last()
                .unwrap_or("")
        )));
    }
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let field = |key: &str| -> Option<f64> {
        text.split_whitespace()
            .find_map(|t| t.strip_prefix(key))
            .and_then(|v| v.parse().ok())
    };
    let t = field("median=").ok_or_else(|| BenchError::Other(format!("no timing in {text:?}")))?;
    let mem = Memory {
        peak_mb: field("peak_mb=").unwrap_or(f64::NAN),
        work_mb: field("work_mb=").unwrap_or(f64::NAN),
    };
    Ok((t, stereo_io::read_disparity(&out, None)?, mem))
}
