//! Memory estimates checked before large buffers are allocated.
//!
//! Rust aborts the process when an allocation fails, with no message that names the cause. A
//! command about to allocate a buffer sized by user input (an image size in a config, a scene
//! count) first compares its estimate with what the machine can give: the kernel's available
//! memory, the address-space limit (`ulimit -v`) less what the process already maps, and a
//! cgroup's memory limit. Linux only; elsewhere nothing is known and the check passes.

use crate::error::{IoError, Result};
use std::path::PathBuf;

fn read(path: &str) -> Option<String> {
    std::fs::read_to_string(path).ok()
}

/// `Key:   123 kB` from a /proc file, in bytes.
fn proc_kb(text: &str, key: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with(key))?;
    let kb: u64 = line[key.len()..]
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    kb.checked_mul(1024)
}

/// Bytes this process can still allocate, as far as the system says; `None` when unknown.
pub fn available_bytes() -> Option<u64> {
    let mut limits = Vec::new();
    if let Some(m) = read("/proc/meminfo").and_then(|t| proc_kb(&t, "MemAvailable:")) {
        limits.push(m);
    }
    // Address-space limit (ulimit -v): what is left of it.
    if let Some(t) = read("/proc/self/limits")
        && let Some(line) = t.lines().find(|l| l.starts_with("Max address space"))
        && let Some(soft) = line.split_whitespace().nth(3)
        && let Ok(limit) = soft.parse::<u64>()
    {
        let used = read("/proc/self/status")
            .and_then(|s| proc_kb(&s, "VmSize:"))
            .unwrap_or(0);
        limits.push(limit.saturating_sub(used));
    }
    // cgroup v2 memory limit of this process's group.
    if let (Some(max), Some(cur)) = (
        read("/sys/fs/cgroup/memory.max").and_then(|t| t.trim().parse::<u64>().ok()),
        read("/sys/fs/cgroup/memory.current").and_then(|t| t.trim().parse::<u64>().ok()),
    ) {
        limits.push(max.saturating_sub(cur));
    }
    limits.into_iter().min()
}

/// Fails, naming `what`, when `bytes` is more than the process can allocate.
pub fn ensure_fits(bytes: u64, what: &str) -> Result<()> {
    match available_bytes() {
        Some(avail) if bytes > avail => Err(IoError::Invalid {
            path: PathBuf::from(what),
            reason: format!(
                "needs about {} of memory, but only {} is available; use a smaller size or count",
                human(bytes),
                human(avail)
            ),
        }),
        _ => Ok(()),
    }
}

/// `1.5 GiB`-style size.
pub fn human(bytes: u64) -> String {
    const UNITS: [&str; 5] = ["B", "KiB", "MiB", "GiB", "TiB"];
    let mut v = bytes as f64;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    format!("{v:.1} {}", UNITS[u])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_proc_fields_and_refuses_the_impossible() {
        assert_eq!(
            proc_kb(
                "MemTotal: 10 kB\nMemAvailable:   2048 kB\n",
                "MemAvailable:"
            ),
            Some(2048 * 1024)
        );
        assert_eq!(proc_kb("MemTotal: 10 kB\n", "MemAvailable:"), None);
        assert_eq!(human(1536 * 1024 * 1024), "1.5 GiB");
        if available_bytes().is_some() {
            let e = ensure_fits(u64::MAX, "scene buffers")
                .unwrap_err()
                .to_string();
            assert!(
                e.contains("scene buffers") && e.contains("available"),
                "{e}"
            );
        }
        assert!(ensure_fits(1024, "a small buffer").is_ok());
    }
}
