//! The `fogbench speed dehaze` experiment: FFA-Net (or AOD-Net) inference and a training step
//! with random weights, next to the official FFA-Net PyTorch code (same size, batch and
//! threads; the ratio is fogbench's time over PyTorch's).

use crate::dehaze_speed::time;
use crate::error::{BenchError, Result};
use crate::harness::Phase;
use crate::net_speed::NetTiming;
use crate::process::{json_line, run_script};
use crate::report::Streamed;
use dehaze::DehazeConfig;
use std::path::PathBuf;

/// The official code to time beside fogbench.
#[derive(Clone, Debug)]
pub struct PyTorch {
    /// Python with torch.
    pub python: String,
    /// A checkout of zhilin007/FFA-Net.
    pub ffa_dir: PathBuf,
    /// The folder holding `benches/ffa_pytorch.py`.
    pub base: PathBuf,
}

/// What `speed dehaze` measures.
#[derive(Clone, Debug)]
pub struct Options {
    /// A dehaze preset (ffa-net, ffa-tiny, aod-net).
    pub preset: String,
    /// FFA-Net's blocks per group instead of the preset's.
    pub blocks: Option<usize>,
    /// Height and width of the input.
    pub size: (usize, usize),
    /// Batch of the training step (inference runs one image).
    pub batch: usize,
    /// Timed runs after one warm-up (the median is reported).
    pub reps: usize,
    /// Only FFA-Net has official code; the PyTorch column is empty for the others.
    pub pytorch: Option<PyTorch>,
}

/// The experiment's table; each row (inference, then the training step) is measured as it is
/// read. The peak memory is this process's: find nothing large before (the embedded assets).
pub fn run(o: &Options) -> Result<Streamed<'_>> {
    let mut cfg = DehazeConfig::preset(&o.preset).ok_or_else(|| BenchError::UnknownPreset {
        kind: "dehaze",
        preset: o.preset.clone(),
        known: dehaze::config::PRESETS.to_vec(),
    })?;
    if let (Some(b), DehazeConfig::FfaNet(f)) = (o.blocks, &mut cfg) {
        f.blocks = b;
    }
    cfg.validate().map_err(|source| BenchError::InvalidConfig {
        network: o.preset.clone(),
        source,
    })?;
    let (h, w) = o.size;
    let threads = rayon::current_num_threads();
    let blocks = match &cfg {
        DehazeConfig::FfaNet(f) => Some(f.blocks),
        _ => None,
    };
    let rows = Phase::ALL.into_iter().map(move |phase| {
        let name = phase.name();
        let batch = match phase {
            Phase::Inference => 1,
            Phase::TrainStep => o.batch,
        };
        let ours = time(&cfg, phase, (h, w), batch, o.reps)?;
        let theirs = match (&o.pytorch, blocks) {
            (Some(p), Some(b)) => {
                let script = p.base.join("benches/ffa_pytorch.py");
                let mut cmd = std::process::Command::new(&p.python);
                cmd.arg(&script)
                    .args(["--ffa-dir", &p.ffa_dir.to_string_lossy()])
                    .args(["--blocks", &b.to_string(), "--size", &format!("{h}x{w}")])
                    .args(["--batch", &batch.to_string(), "--mode", name])
                    .args([
                        "--reps",
                        &o.reps.to_string(),
                        "--threads",
                        &threads.to_string(),
                    ])
                    .env("OMP_NUM_THREADS", threads.to_string());
                let text = run_script(cmd, &script)?;
                let t: NetTiming = json_line(&script.display().to_string(), &text)?;
                Some(t.median_s)
            }
            _ => None,
        };
        let (p, r) = match theirs {
            Some(t) => (format!("{t:.3}"), format!("{:.2}×", ours.median_s / t)),
            None => ("—".into(), "—".into()),
        };
        Ok(vec![
            name.to_string(),
            format!("{:.3}", ours.median_s),
            p,
            r,
            format!("{:.0}", ours.peak_rss_mb),
        ])
    });
    Ok(Streamed {
        caption: format!(
            "{} {h}x{w}, {threads} threads (training step: batch {})",
            o.preset, o.batch
        ),
        header: vec![
            "mode",
            "fogbench s",
            "PyTorch s",
            "ratio",
            "fogbench peak MB",
        ],
        numbers_from: 1,
        rows: Box::new(rows),
    })
}
