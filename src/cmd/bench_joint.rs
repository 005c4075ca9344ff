//! `fogbench bench-joint`: the joint networks' inference on one pair and training step on a
//! batch, with random weights, beside CFDNet's `small` and `tiny` presets timed the same way in
//! the same process (its preset's iterations), so the table compares them in one sitting. The
//! measurements are `speed::bench_joint`.

use clap::Parser;

#[derive(Parser, Debug)]
pub struct Args {
    /// Joint-network presets (sdnet, sdnet-tiny, ssmdnet, ssmdnet-tiny, foggystereo,
    /// foggystereo-tiny).
    #[arg(
        long,
        value_delimiter = ',',
        default_values_t = speed::bench_joint::DEFAULT_PRESETS.map(String::from)
    )]
    pub preset: Vec<String>,
    /// CFDNet presets timed beside them (none: `--cfdnet ''`).
    #[arg(long, value_delimiter = ',', default_values_t = speed::bench_joint::DEFAULT_CFDNET.map(String::from))]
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

pub fn run(a: Args) -> anyhow::Result<()> {
    let o = speed::bench_joint::Options {
        size: super::parse_hw_bounded("--size", &a.size)?,
        crop: super::parse_hw_bounded("--crop", &a.crop)?,
        presets: a.preset,
        cfdnet: a.cfdnet,
        batch: a.batch,
        reps: a.reps,
    };
    super::print_streamed(speed::bench_joint::run(&o))
}
