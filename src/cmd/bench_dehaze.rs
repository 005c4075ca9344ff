//! `fogbench speed dehaze`: FFA-Net (or AOD-Net) inference and a training step with random
//! weights, next to the official FFA-Net PyTorch code with --pytorch (same size, batch and
//! threads; the ratio is fogbench's time over PyTorch's). The measurements are
//! `speed::bench_dehaze`.

use clap::Parser;
use std::path::PathBuf;

#[derive(Parser, Debug)]
pub struct Args {
    /// ffa-net (3 × 19 × 64), ffa-tiny, aod-net; --blocks overrides FFA-Net's.
    #[arg(long, default_value = "ffa-net")]
    pub preset: String,
    #[arg(long)]
    pub blocks: Option<usize>,
    /// WxH of the input.
    #[arg(long, default_value = "256x256", value_name = "WxH")]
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

pub fn run(a: Args, order: super::speed::SizeOrder) -> anyhow::Result<()> {
    let size = super::speed::parse_size("--size", &a.size, order, 1)?;
    let o = speed::bench_dehaze::Options {
        preset: a.preset,
        blocks: a.blocks,
        size,
        batch: a.batch,
        reps: a.reps,
        pytorch: match (a.pytorch, a.ffa_dir) {
            // The scripts are found only for PyTorch: unpacking the embedded files counts in
            // this process's peak memory, which the table reports.
            (Some(python), Some(ffa_dir)) => Some(speed::bench_dehaze::PyTorch {
                python,
                ffa_dir,
                base: assets::base()?,
            }),
            _ => None,
        },
    };
    super::print_streamed(speed::bench_dehaze::run(&o)?)
}
