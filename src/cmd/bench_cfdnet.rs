//! `fogbench speed cfdnet`: inference and one training step of the CFDNet / RAFT-Stereo
//! presets at fixed sizes with random weights, peak memory included, next to the official
//! PyTorch RAFT-Stereo at the same configuration and thread count (`--pytorch`). Each
//! measurement runs in a fresh process (this command's hidden child mode). The measurements
//! are `speed::bench_cfdnet`.

use super::speed::{SizeOrder, child_command, child_mode, parse_size};
use clap::Parser;
use std::path::PathBuf;

#[derive(Parser, Debug)]
pub struct Args {
    #[arg(long, value_delimiter = ',', default_values_t = speed::bench_cfdnet::DEFAULT_PRESETS.map(String::from))]
    pub preset: Vec<String>,
    /// Inference input WxH (batch 1; default 512x256).
    #[arg(long, value_name = "WxH")]
    pub infer_size: Option<String>,
    /// Training crop WxH (default 256x128).
    #[arg(long, value_name = "WxH")]
    pub train_size: Option<String>,
    #[arg(long, default_value_t = 2)]
    pub batch: usize,
    #[arg(long, default_value_t = 12)]
    pub iters: usize,
    /// Timed runs after one warm-up.
    #[arg(long, default_value_t = 2)]
    pub reps: usize,
    /// A checkout of princeton-vl/RAFT-Stereo: also time the official code under PyTorch.
    #[arg(long)]
    pub pytorch: Option<PathBuf>,
    #[arg(long, default_value = "python3")]
    pub python: String,
    /// Internal: measure one (preset, phase) in this process and print JSON.
    #[arg(long, hide = true)]
    pub child: Option<String>,
}

pub fn run(a: Args, order: SizeOrder) -> anyhow::Result<()> {
    let size = |flag, s: &Option<String>, default| match s {
        Some(s) => parse_size(flag, s, order, 0),
        None => Ok(default),
    };
    let o = speed::bench_cfdnet::Options {
        presets: a.preset,
        infer_size: size("--infer-size", &a.infer_size, (256, 512))?,
        train_size: size("--train-size", &a.train_size, (128, 256))?,
        batch: a.batch,
        iters: a.iters,
        reps: a.reps,
        pytorch: a.pytorch.map(|raft_dir| speed::bench_cfdnet::PyTorch {
            raft_dir,
            python: a.python,
        }),
    };
    let child = |spec: &str| -> anyhow::Result<String> {
        Ok(serde_json::to_string(&speed::bench_cfdnet::child(
            &o, spec,
        )?)?)
    };
    if let Some(done) = child_mode(a.child.as_deref(), child) {
        return done;
    }
    let child = child_command("cfdnet")?;
    let table = speed::bench_cfdnet::run(&assets::base()?, &o, &child)?;
    println!("{}", table.caption);
    print!("{}", table.markdown());
    Ok(())
}
