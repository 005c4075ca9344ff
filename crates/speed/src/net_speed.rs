//! Network inference speed and peak memory in this process ([`time_in_process`], for a fresh
//! process per configuration so that one configuration's peak does not hide the next), and the
//! official PyTorch code timed on the same pair, weights and thread count through
//! `benches/raft_pytorch.py` ([`run_pytorch`]).

use crate::error::Result;
use crate::perf::median;
use crate::process::{json_line, run_script};
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::process::Command;

/// One process's measurement.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct NetTiming {
    pub(crate) median_s: f64,
    pub(crate) times_s: Vec<f64>,
    pub(crate) peak_rss_mb: f64,
    /// Padded input height and width.
    pub padded: [usize; 2],
}

impl NetTiming {
    /// The median of `times`, this process's peak memory so far, and the input size.
    pub fn from_times(times: Vec<f64>, padded: [usize; 2]) -> Self {
        NetTiming {
            median_s: median(&times),
            times_s: times,
            peak_rss_mb: peak_rss_mb().unwrap_or(f64::NAN),
            padded,
        }
    }
}

/// Peak resident memory of this process in MiB (Linux `VmHWM`; None elsewhere).
pub fn peak_rss_mb() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// Current resident memory of this process in MiB (Linux `VmRSS`).
pub fn rss_mb() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// Times `predict` `reps` times after one warm-up, in this process.
pub fn time_in_process(
    m: &dyn matcher::Matcher,
    left: &stereo_io::Image,
    right: &stereo_io::Image,
    reps: usize,
) -> Result<(NetTiming, stereo_io::DisparityMap)> {
    let input = matcher::StereoInput::new(left, right);
    let mut last = m.predict(&input)?;
    let mut times = Vec::new();
    for _ in 0..reps.max(1) {
        let t = std::time::Instant::now();
        last = m.predict(&input)?;
        times.push(t.elapsed().as_secs_f64());
    }
    let pad = |v: usize| v.div_ceil(32) * 32;
    Ok((
        NetTiming {
            median_s: median(&times),
            times_s: times,
            peak_rss_mb: peak_rss_mb().unwrap_or(f64::NAN),
            padded: [pad(left.height), pad(left.width)],
        },
        last,
    ))
}

/// Runs the official RAFT-Stereo under PyTorch through `script` (`benches/raft_pytorch.py`)
/// with `args` (its flags; `--threads` and `--raft-dir` are added here).
pub fn run_pytorch(
    python: &str,
    script: &Path,
    raft_dir: &Path,
    threads: usize,
    args: &[String],
) -> Result<NetTiming> {
    let mut cmd = Command::new(python);
    cmd.arg(script)
        .arg("--raft-dir")
        .arg(raft_dir)
        .args(["--threads".to_string(), threads.to_string()])
        .args(args)
        .env("OMP_NUM_THREADS", threads.to_string());
    let text = run_script(cmd, script)?;
    json_line(&script.display().to_string(), &text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peak_memory_grows_with_a_touched_allocation() {
        // The high-water mark is at least what is resident now plus what we touch.
        let now = rss_mb().unwrap();
        let v = vec![1u8; 256 << 20];
        let peak = peak_rss_mb().unwrap();
        assert!(v.iter().step_by(4096).all(|&x| x == 1));
        assert!(peak >= now + 200.0, "{now} -> {peak}");
    }
}
