//! `fogbench bench-dehaze`: FFA-Net (or AOD-Net) inference and a training step with random
//! weights, next to the official FFA-Net PyTorch code with --pytorch (same size, batch and
//! threads; the ratio is fogbench's time over PyTorch's).

use clap::Parser;
use std::path::PathBuf;

#[derive(Parser, Debug)]
pub struct Args {
    /// ffa-net (3 × 19 × 64), ffa-tiny, aod-net; --blocks overrides FFA-Net's.
    #[arg(long, default_value = "ffa-net")]
    pub preset: String,
    #[arg(long)]
    pub blocks: Option<usize>,
    /// HxW of the input.
    #[arg(long, default_value = "256x256")]
    pub size: String,
    /// Batch of the training step (inference runs one image).
    #[arg(long, default_value_t = 2)]
    pub batch: usize,
    #[arg(long, default_value_t = 3)]
    pub reps: usize,
    /// Python with torch, to time the official code too (needs --ffa-dir).
    #[arg(long, requires = "ffa_dir")]
    pub pytorch: Option<String>,
    /// A checkout of zhilin007/FFA-Net.
    #[arg(long)]
    pub ffa_dir: Option<PathBuf>,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let mut cfg = dehaze::DehazeConfig::preset(&a.preset).ok_or_else(|| {
        anyhow::anyhow!(
            "--preset {}: {}",
            a.preset,
            dehaze::config::PRESETS.join(", ")
        )
    })?;
    if let (Some(b), dehaze::DehazeConfig::FfaNet(f)) = (a.blocks, &mut cfg) {
        f.blocks = b;
    }
    cfg.validate().map_err(anyhow::Error::msg)?;
    let (h, w) = a
        .size
        .split_once('x')
        .and_then(|(h, w)| Some((h.parse::<usize>().ok()?, w.parse::<usize>().ok()?)))
        .filter(|&(h, w)| (1..=4096).contains(&h) && (1..=4096).contains(&w))
        .ok_or_else(|| anyhow::anyhow!("--size {}: HxW, each 1 to 4096", a.size))?;
    let threads = rayon::current_num_threads();
    let blocks = match &cfg {
        dehaze::DehazeConfig::FfaNet(f) => Some(f.blocks),
        _ => None,
    };
    println!(
        "{} {h}x{w}, {threads} threads (training step: batch {})\n",
        a.preset, a.batch
    );
    println!(
        "| mode | fogbench s | PyTorch s | ratio | fogbench peak MB |\n|---|---:|---:|---:|---:|"
    );
    use bench::dehaze_speed::{Mode, time};
    for (mode, name, batch) in [
        (Mode::Inference, "inference", 1),
        (Mode::TrainStep, "train-step", a.batch),
    ] {
        let ours = time(&cfg, mode, (h, w), batch, a.reps)?;
        let theirs = match (&a.pytorch, &a.ffa_dir, blocks) {
            (Some(py), Some(dir), Some(b)) => {
                let out = std::process::Command::new(py)
                    .arg(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("benches/ffa_pytorch.py"))
                    .args(["--ffa-dir", &dir.to_string_lossy()])
                    .args(["--blocks", &b.to_string(), "--size", &a.size])
                    .args(["--batch", &batch.to_string(), "--mode", name])
                    .args([
                        "--reps",
                        &a.reps.to_string(),
                        "--threads",
                        &threads.to_string(),
                    ])
                    .env("OMP_NUM_THREADS", threads.to_string())
                    .output()?;
                let t: bench::net_speed::NetTiming =
                    bench::net_speed::parse_json_line("ffa_pytorch.py", &out)?;
                Some(t.median_s)
            }
            _ => None,
        };
        let (p, r) = match theirs {
            Some(t) => (format!("{t:.3}"), format!("{:.2}×", ours.median_s / t)),
            None => ("—".into(), "—".into()),
        };
        println!(
            "| {name} | {:.3} | {p} | {r} | {:.0} |",
            ours.median_s, ours.peak_rss_mb
        );
    }
    Ok(())
}
