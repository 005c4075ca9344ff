//! Timing a model on one pair, and an external reference (OpenCV) on the same files.

use crate::error::{BenchError, Result};
use crate::perf::{median, time};
use crate::process::{field, run_script};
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
    let mut last = m.predict(&input)?;
    let mut t = Vec::new();
    for _ in 0..reps {
        let (s, r) = time(|| m.predict(&input));
        last = r?;
        t.push(s);
    }
    Ok((median(&t), last))
}

/// A process's peak resident memory and how much of it one computation added (MB).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Memory {
    pub(crate) peak_mb: f64,
    pub(crate) work_mb: f64,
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
    m.predict(&input)?;
    let peak = crate::net_speed::peak_rss_mb().unwrap_or(f64::NAN);
    Ok(Memory {
        peak_mb: peak,
        work_mb: peak - before,
    })
}

/// Runs `benches/sgm_opencv.py` of `base` (OpenCV StereoSGBM in `mode`, `sgbm` or `3way`) under
/// `python` on the pair; returns the median seconds, its disparity and its memory.
pub fn time_opencv(
    python: &str,
    base: &Path,
    left: &Path,
    right: &Path,
    max_disp: usize,
    mode: &str,
    reps: usize,
) -> Result<(f64, DisparityMap, Memory)> {
    let dir = tempfile::tempdir().map_err(BenchError::Scratch)?;
    let out = dir.path().join("cv.pfm");
    let script = base.join("benches/sgm_opencv.py");
    let mut cmd = std::process::Command::new(python);
    cmd.arg(&script).args([
        left.display().to_string(),
        right.display().to_string(),
        max_disp.to_string(),
        mode.to_string(),
        reps.to_string(),
        out.display().to_string(),
    ]);
    let text = run_script(cmd, &script)?;
    let what = script.display().to_string();
    let t = field(&what, &text, "median=")?;
    let optional = |key: &str| field(&what, &text, key).unwrap_or(f64::NAN);
    let mem = Memory {
        peak_mb: optional("peak_mb="),
        work_mb: optional("work_mb="),
    };
    Ok((t, stereo_io::read_disparity(&out, None)?, mem))
}
