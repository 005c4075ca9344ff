//! `fogbench speed net`: a network's inference time and peak memory on real pairs at the
//! sizes of the RAFT-Stereo paper, next to the official PyTorch code with the same weights and
//! threads. Each measurement runs in a fresh process (this command's hidden child mode). The
//! pairs and measurements are `speed::bench_net`.

use anyhow::Context;
use clap::Parser;
use std::path::{Path, PathBuf};

#[derive(Parser, Debug)]
pub struct Args {
    /// The network, as --model takes it; `{iters}` is replaced per run
    /// (e.g. raft-stereo:W.pth,iters={iters}).
    #[arg(long)]
    pub model: String,
    /// Pairs as LEFT,RIGHT (default: the KITTI 2015 and SceneFlow samples).
    #[arg(long)]
    pub pair: Vec<String>,
    #[arg(long, value_delimiter = ',', default_values_t = vec![12, 32])]
    pub iters: Vec<usize>,
    /// Timed runs after one warm-up.
    #[arg(long, default_value_t = 3)]
    pub reps: usize,
    /// A checkout of princeton-vl/RAFT-Stereo: also time the official code under PyTorch.
    #[arg(long)]
    pub pytorch: Option<PathBuf>,
    /// Python with torch, scipy, opt_einsum and pillow (for --pytorch).
    #[arg(long, default_value = "python3")]
    pub python: String,
    /// The .pth the PyTorch run loads (default: the path in --model).
    #[arg(long)]
    pub pytorch_weights: Option<PathBuf>,
    /// Internal: measure one configuration on the pair LEFT,RIGHT in this process and print
    /// JSON.
    #[arg(long, hide = true)]
    pub child: Option<String>,
    /// Internal: where the child writes its disparity.
    #[arg(long, hide = true)]
    pub child_out: Option<PathBuf>,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let pairs = a
        .pair
        .iter()
        .map(|p| {
            let (l, r) = p.split_once(',').context("--pair takes LEFT,RIGHT")?;
            Ok((PathBuf::from(l), PathBuf::from(r)))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let child = |spec: &str| -> anyhow::Result<String> {
        let (l, r) = spec.split_once(',').context("--child takes LEFT,RIGHT")?;
        let t = speed::bench_net::child(
            &a.model,
            (Path::new(l), Path::new(r)),
            a.reps,
            a.child_out.as_deref(),
        )?;
        Ok(serde_json::to_string(&t)?)
    };
    if let Some(done) = super::speed::child_mode(a.child.as_deref(), child) {
        return done;
    }
    let o = speed::bench_net::Options {
        model: a.model,
        pairs,
        iters: a.iters,
        reps: a.reps,
        pytorch: a.pytorch.map(|raft_dir| speed::bench_net::PyTorch {
            raft_dir,
            python: a.python,
            weights: a.pytorch_weights,
        }),
    };
    let child = super::speed::child_command("net")?;
    let table = speed::bench_net::run(&assets::base()?, &o, &child)?;
    println!("{}", table.caption);
    print!("{}", table.markdown());
    Ok(())
}
