//! `fogbench bench-cfdnet`: inference and one training step of the CFDNet / RAFT-Stereo
//! presets at fixed sizes with random weights, peak memory included, next to the official
//! PyTorch RAFT-Stereo at the same configuration and thread count (`--pytorch`). Each
//! measurement runs in a fresh process (this command's hidden child mode). The measurements
//! are `speed::bench_cfdnet`.

use clap::Parser;
use std::path::PathBuf;

#[derive(Parser, Debug)]
pub struct Args {
    #[arg(long, value_delimiter = ',', default_values_t = speed::bench_cfdnet::DEFAULT_PRESETS.map(String::from))]
    pub preset: Vec<String>,
    /// Inference input HxW (batch 1).
    #[arg(long, default_value = "256x512", value_parser = parse_hw)]
    pub infer_size: (usize, usize),
    /// Training crop HxW.
    #[arg(long, default_value = "128x256", value_parser = parse_hw)]
    pub train_size: (usize, usize),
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

fn parse_hw(s: &str) -> Result<(usize, usize), String> {
    let (h, w) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("{s:?} must be HxW"))?;
    Ok((
        h.parse().map_err(|_| format!("bad height in {s:?}"))?,
        w.parse().map_err(|_| format!("bad width in {s:?}"))?,
    ))
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let o = speed::bench_cfdnet::Options {
        presets: a.preset,
        infer_size: a.infer_size,
        train_size: a.train_size,
        batch: a.batch,
        iters: a.iters,
        reps: a.reps,
        pytorch: a.pytorch.map(|raft_dir| speed::bench_cfdnet::PyTorch {
            raft_dir,
            python: a.python,
        }),
    };
    if let Some(spec) = &a.child {
        let t = speed::bench_cfdnet::child(&o, spec)?;
        println!("{}", serde_json::to_string(&t)?);
        return Ok(());
    }
    let child = super::child_command("bench-cfdnet")?;
    let table = speed::bench_cfdnet::run(&assets::base()?, &o, &child)?;
    println!("{}", table.caption);
    print!("{}", table.markdown());
    Ok(())
}
