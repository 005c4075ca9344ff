//! `fogbench bench-joint`: the joint networks' inference on one pair and training step on a
//! batch, with random weights, beside CFDNet's `small` and `tiny` presets timed the same way in
//! the same process (its preset's iterations), so the table compares them in one sitting.

use bench::dehaze_speed::Mode;
use clap::Parser;

#[derive(Parser, Debug)]
pub struct Args {
    /// Joint-network presets (sdnet, sdnet-tiny, ssmdnet, ssmdnet-tiny, foggystereo,
    /// foggystereo-tiny).
    #[arg(
        long,
        value_delimiter = ',',
        default_values_t = ["sdnet-tiny".to_string(), "ssmdnet-tiny".into(), "foggystereo-tiny".into()]
    )]
    pub preset: Vec<String>,
    /// CFDNet presets timed beside them (none: `--cfdnet ''`).
    #[arg(long, value_delimiter = ',', default_values_t = ["small".to_string(), "tiny".into()])]
    pub cfdnet: Vec<String>,
    /// HxW of the inference pair.
    #[arg(long, default_value = "256x512")]
    pub size: String,
    /// HxW of the training crops (the shipped recipes': 128×256).
    #[arg(long, default_value = "128x256")]
    pub crop: String,
    #[arg(long, default_value_t = 2)]
    pub batch: usize,
    #[arg(long, default_value_t = 3)]
    pub reps: usize,
}

fn size(flag: &str, s: &str) -> anyhow::Result<(usize, usize)> {
    s.split_once('x')
        .and_then(|(h, w)| Some((h.parse::<usize>().ok()?, w.parse::<usize>().ok()?)))
        .filter(|&(h, w)| (1..=4096).contains(&h) && (1..=4096).contains(&w))
        .ok_or_else(|| anyhow::anyhow!("{flag} {s}: HxW, each 1 to 4096"))
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let (infer, crop) = (size("--size", &a.size)?, size("--crop", &a.crop)?);
    println!(
        "{} threads; inference on one {}x{} pair, training step on {} crops of {}x{}\n",
        rayon::current_num_threads(),
        infer.0,
        infer.1,
        a.batch,
        crop.0,
        crop.1
    );
    println!("| network | inference s | training step s | peak MB |\n|---|---:|---:|---:|");
    for p in &a.preset {
        let cfg = joint::JointConfig::preset(p).ok_or_else(|| {
            anyhow::anyhow!("--preset {p}: {}", joint::config::PRESETS.join(", "))
        })?;
        let i = bench::joint_speed::time(&cfg, Mode::Inference, infer, 1, a.reps)?;
        let t = bench::joint_speed::time(&cfg, Mode::TrainStep, crop, a.batch, a.reps)?;
        println!(
            "| {p} | {:.3} | {:.3} | {:.0} |",
            i.median_s, t.median_s, t.peak_rss_mb
        );
    }
    use bench::cfdnet_speed::{Phase, measure};
    for p in a.cfdnet.iter().filter(|p| !p.is_empty()) {
        let iters = cfdnet::RaftStereoConfig::preset(p)
            .ok_or_else(|| anyhow::anyhow!("--cfdnet {p}: {}", cfdnet::config::PRESETS.join(", ")))?
            .iters;
        let i = measure(p, Phase::Inference, infer, 1, iters, a.reps)?;
        let t = measure(p, Phase::TrainStep, crop, a.batch, iters, a.reps)?;
        println!(
            "| cfdnet {p} ({iters} iterations) | {:.3} | {:.3} | {:.0} |",
            i.median_s, t.median_s, t.peak_rss_mb
        );
    }
    Ok(())
}
