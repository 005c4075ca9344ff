//! `fogbench speed joint`: the joint networks' inference on one pair and training step on a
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
    /// WxH of the inference pair (default 512x256).
    #[arg(long, value_name = "WxH")]
    pub size: Option<String>,
    /// WxH of the training crops (default the shipped recipes': 256x128).
    #[arg(long, value_name = "WxH")]
    pub crop: Option<String>,
    #[arg(long, default_value_t = 2)]
    pub batch: usize,
    #[arg(long, default_value_t = 3)]
    pub reps: usize,
}

pub fn run(a: Args, order: super::speed::SizeOrder) -> anyhow::Result<()> {
    let size = |flag, s: &Option<String>, default| match s {
        Some(s) => super::speed::parse_size(flag, s, order, 1),
        None => Ok(default),
    };
    let o = speed::bench_joint::Options {
        size: size("--size", &a.size, (256, 512))?,
        crop: size("--crop", &a.crop, (128, 256))?,
        presets: a.preset,
        cfdnet: a.cfdnet,
        batch: a.batch,
        reps: a.reps,
    };
    super::print_streamed(speed::bench_joint::run(&o))
}
