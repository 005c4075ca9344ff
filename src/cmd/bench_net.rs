//! `fogbench bench-net`: a network's inference time and peak memory on real pairs at the
//! sizes of the RAFT-Stereo paper, next to the official PyTorch code with the same weights and
//! threads. Each measurement runs in a fresh process (this command's hidden child mode). The
//! pairs and measurements are `speed::bench_net`.

use anyhow::Context;
use clap::Parser;
use std::path::PathBuf;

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
    /// Internal: measure one configuration in this process and print JSON.
    #[arg(long, hide = true)]
    pub child: bool,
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
    // The child finds the samples only when given no pair: unpacking the embedded files
    // would count in its peak memory.
    if a.child {
        let (l, r) = match pairs.first() {
            Some(p) => p.clone(),
            None => speed::bench_net::default_pairs(&assets::base()?).remove(0),
        };
        let t = speed::bench_net::child(&a.model, (&l, &r), a.reps, a.child_out.as_deref())?;
        println!("{}", serde_json::to_string(&t)?);
        return Ok(());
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
    let child = super::child_command("bench-net")?;
    let table = speed::bench_net::run(&assets::base()?, &o, &child)?;
    println!("{}", table.caption);
    print!("{}", table.markdown());
    Ok(())
}
