//! Network inference speed and peak memory, each measurement in a fresh process so that one
//! configuration's peak does not hide the next: fogbench re-runs itself for one (pair, iters)
//! configuration, and `benches/raft_pytorch.py` runs the official PyTorch code on the same
//! pair, weights and thread count.

use crate::error::{BenchError, Result};
use crate::perf::median;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::process::Command;

/// One process's measurement.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct NetTiming {
    pub median_s: f64,
    pub times_s: Vec<f64>,
    pub peak_rss_mb: f64,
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
    let mut last = m
        .predict(&input)
        .map_err(|e| BenchError::Other(e.to_string()))?;
    let mut times = Vec::new();
    for _ in 0..reps.max(1) {
        let t = std::time::Instant::now();
        last = m
            .predict(&input)
            .map_err(|e| BenchError::Other(e.to_string()))?;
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

/// The last JSON line a finished process printed, as `T`; its failure with the tail of its
/// standard error otherwise. `what` names the process in errors.
pub fn parse_json_line<T: serde::de::DeserializeOwned>(
    what: &str,
    out: &std::process::Output,
) -> Result<T> {
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        let tail: Vec<&str> = err.lines().rev().take(3).collect();
        return Err(BenchError::Other(format!(
            "{what} failed ({}): {}",
            out.status,
            tail.into_iter().rev().collect::<Vec<_>>().join(" / ")
        )));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .rev()
        .find(|l| l.trim_start().starts_with('{'))
        .ok_or_else(|| BenchError::Other(format!("{what} printed no JSON line")))?;
    serde_json::from_str(line).map_err(|e| BenchError::Other(format!("{what}: {e}")))
}

/// Runs `cmd` (fogbench's own child mode) and reads its JSON line.
pub fn run_child(mut cmd: Command) -> Result<NetTiming> {
    let out = cmd
        .output()
        .map_err(|e| BenchError::Other(format!("cannot start the measuring process: {e}")))?;
    parse_json_line("fogbench child", &out)
}

/// Runs the official RAFT-Stereo under PyTorch through `benches/raft_pytorch.py` with `args`
/// (its flags; `--threads` and `--raft-dir` are added here).
pub fn run_pytorch(
    python: &str,
    script: &Path,
    raft_dir: &Path,
    threads: usize,
    args: &[String],
) -> Result<NetTiming> {
    let out = Command::new(python)
        .arg(script)
        .arg("--raft-dir")
        .arg(raft_dir)
        .args(["--threads".to_string(), threads.to_string()])
        .args(args)
        .env("OMP_NUM_THREADS", threads.to_string())
        .output()
        .map_err(|e| BenchError::Other(format!("cannot run {python}: {e}")))?;
    parse_json_line("PyTorch RAFT-Stereo", &out)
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

    #[test]
    fn json_lines_are_found_after_other_output() {
        let out = Command::new("sh")
            .args(["-c", "echo warning; echo '{\"median_s\":1.5,\"times_s\":[1.5],\"peak_rss_mb\":10,\"padded\":[384,1248]}'"])
            .output()
            .unwrap();
        let t: NetTiming = parse_json_line("x", &out).unwrap();
        assert_eq!((t.median_s, t.padded), (1.5, [384, 1248]));
        let bad = Command::new("sh")
            .args(["-c", "echo boom >&2; exit 2"])
            .output()
            .unwrap();
        let e = parse_json_line::<NetTiming>("x", &bad)
            .unwrap_err()
            .to_string();
        assert!(e.contains("boom") && e.contains("x failed"), "{e}");
    }
}
