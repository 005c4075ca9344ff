//! The `fogbench speed cfdnet` experiment: inference and one training step of the CFDNet /
//! RAFT-Stereo presets at fixed sizes with random weights, peak memory included, next to the
//! official PyTorch RAFT-Stereo at the same configuration and thread count. Each measurement
//! runs in a fresh process.

use crate::cfdnet_speed::measure;
use crate::error::Result;
use crate::harness::Phase;
use crate::net_speed::{NetTiming, run_pytorch};
use crate::process::run_child;
use crate::report::Table;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The official code to time beside fogbench.
#[derive(Clone, Debug)]
pub struct PyTorch {
    /// A checkout of princeton-vl/RAFT-Stereo.
    pub raft_dir: PathBuf,
    /// Python with torch, run on `benches/raft_pytorch.py`.
    pub python: String,
}

/// What `speed cfdnet` measures (sizes are height × width).
#[derive(Clone, Debug)]
pub struct Options {
    /// CFDNet / RAFT-Stereo preset names (default [`DEFAULT_PRESETS`]), each an inference row
    /// and a train-step row.
    pub presets: Vec<String>,
    /// Inference input (batch 1).
    pub infer_size: (usize, usize),
    /// Training crop.
    pub train_size: (usize, usize),
    /// Batch of the training step.
    pub batch: usize,
    /// Recurrent update iterations, for fogbench and PyTorch alike.
    pub iters: usize,
    /// Timed runs after one warm-up.
    pub reps: usize,
    /// None leaves out the PyTorch columns.
    pub pytorch: Option<PyTorch>,
}

/// The presets timed by default.
pub const DEFAULT_PRESETS: [&str; 4] = ["tiny", "cfdnet", "realtime", "raft-stereo"];

/// The official code's configuration matching a preset, when there is one, and how they differ.
pub fn official(preset: &str) -> Option<(&'static str, &'static str)> {
    match preset {
        "raft-stereo" => Some(("raft-stereo", "same")),
        "realtime" => Some(("realtime", "same")),
        "cfdnet" => Some(("cfdnet-backbone", "without the converter")),
        _ => None,
    }
}

impl Options {
    /// The input size and batch of `phase`.
    fn size_batch(&self, phase: Phase) -> ((usize, usize), usize) {
        match phase {
            Phase::Inference => (self.infer_size, 1),
            Phase::TrainStep => (self.train_size, self.batch),
        }
    }

    /// The child mode's arguments for `preset` in `phase`: `--child PRESET/PHASE --iters N
    /// --reps N --batch N --infer-size WxH --train-size WxH` (the command line's sizes are
    /// width × height; these options' are height × width).
    fn child_args(&self, preset: &str, phase: Phase) -> Vec<String> {
        let hw = |(h, w): (usize, usize)| format!("{w}x{h}");
        vec![
            "--child".into(),
            format!("{preset}/{}", phase.name()),
            "--iters".into(),
            self.iters.to_string(),
            "--reps".into(),
            self.reps.to_string(),
            "--batch".into(),
            self.batch.to_string(),
            "--infer-size".into(),
            hw(self.infer_size),
            "--train-size".into(),
            hw(self.train_size),
        ]
    }
}

/// The child mode: measures `spec` (`PRESET/PHASE`, the phase `inference` by default) in this
/// process at the sizes of `o`.
pub fn child(o: &Options, spec: &str) -> Result<NetTiming> {
    let (preset, phase) = spec.split_once('/').unwrap_or((spec, "inference"));
    let phase: Phase = phase.parse()?;
    let (hw, b) = o.size_batch(phase);
    measure(preset, phase, hw, b, o.iters, o.reps)
}

/// Runs the experiment: each (preset, phase) in a fresh process made by `child` (the program
/// and its sub-command; the child mode's flags are added here), and under PyTorch through
/// `benches/raft_pytorch.py` of `base` when asked.
pub fn run(base: &Path, o: &Options, child: &dyn Fn() -> Command) -> Result<Table> {
    let threads = rayon::current_num_threads();
    let script = base.join("benches/raft_pytorch.py");
    let mut rows = Vec::new();
    for preset in &o.presets {
        for phase in Phase::ALL {
            let pname = phase.name();
            let ((h, w), b) = o.size_batch(phase);
            let mut cmd = child();
            cmd.args(o.child_args(preset, phase));
            let ours: Result<NetTiming> = run_child(cmd);
            let mut row = vec![preset.clone(), pname.to_string(), format!("{b}×{h}×{w}")];
            match &ours {
                Ok(t) => row.extend([
                    format!("{:.2}", t.median_s),
                    format!("{:.0}", t.peak_rss_mb),
                ]),
                Err(e) => row.extend([format!("failed: {e}"), String::new()]),
            }
            if let Some(p) = &o.pytorch {
                row.extend(pytorch_cells(p, &script, threads, o, preset, phase, &ours));
            }
            rows.push(row);
        }
    }
    let mut header = vec![
        "preset",
        "phase",
        "B×H×W",
        "fogbench s",
        "fogbench peak MiB",
    ];
    if o.pytorch.is_some() {
        header.extend([
            "PyTorch config",
            "PyTorch s",
            "PyTorch peak MiB",
            "time ratio",
            "memory ratio",
        ]);
    }
    Ok(Table {
        caption: format!(
            "{threads} threads, {} iterations, random weights, median of {} runs after a warm-up, each in a fresh process",
            o.iters, o.reps
        ),
        header: header.into_iter().map(String::from).collect(),
        rows,
    })
}

/// The PyTorch columns of one row: its configuration, time, memory and the ratios to `ours`.
fn pytorch_cells(
    p: &PyTorch,
    script: &Path,
    threads: usize,
    o: &Options,
    preset: &str,
    phase: Phase,
    ours: &Result<NetTiming>,
) -> [String; 5] {
    let Some((cfg, note)) = official(preset) else {
        return [
            "no equivalent".to_string(),
            "".into(),
            "".into(),
            "".into(),
            "".into(),
        ];
    };
    let ((h, w), b) = o.size_batch(phase);
    let args: Vec<String> = [
        "--config",
        cfg,
        "--mode",
        phase.name(),
        "--size",
        &format!("{h}x{w}"),
        "--batch",
        &b.to_string(),
        "--iters",
        &o.iters.to_string(),
        "--reps",
        &o.reps.to_string(),
    ]
    .iter()
    .map(std::string::ToString::to_string)
    .collect();
    match (
        ours,
        run_pytorch(&p.python, script, &p.raft_dir, threads, &args),
    ) {
        (Ok(o), Ok(t)) => [
            format!("{cfg} ({note})"),
            format!("{:.2}", t.median_s),
            format!("{:.0}", t.peak_rss_mb),
            format!("{:.2}×", o.median_s / t.median_s),
            format!("{:.2}×", o.peak_rss_mb / t.peak_rss_mb),
        ],
        (_, Err(e)) => [
            format!("PyTorch failed: {}", e.with_causes()),
            "".into(),
            "".into(),
            "".into(),
            "".into(),
        ],
        (Err(_), Ok(t)) => [
            cfg.to_string(),
            format!("{:.2}", t.median_s),
            format!("{:.0}", t.peak_rss_mb),
            "".into(),
            "".into(),
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::BenchError;

    #[test]
    fn child_arguments_name_the_phase_and_sizes() {
        let o = Options {
            presets: vec!["tiny".into()],
            infer_size: (64, 128),
            train_size: (32, 64),
            batch: 2,
            iters: 3,
            reps: 1,
            pytorch: None,
        };
        let a = o.child_args("tiny", Phase::TrainStep);
        assert_eq!(a[..2], ["--child", "tiny/train-step"]);
        assert!(a.windows(2).any(|w| w == ["--train-size", "64x32"]));
        assert!(matches!(
            child(&o, "tiny/sideways"),
            Err(BenchError::UnknownPhase(p)) if p == "sideways"
        ));
        assert_eq!(o.size_batch(Phase::Inference), ((64, 128), 1));
    }
}
