//! `fogbench export --model SPEC --out FILE.onnx [--height H --width W | --dynamic]`: writes a
//! network (RAFT-Stereo, a CFDNet student, a joint network, a dehazer) as ONNX (opset 17,
//! iterations unrolled), loadable by `onnx:FILE.onnx`, onnxruntime or any ONNX runtime
//! (docs/onnx.md).

use clap::Parser;
use std::path::PathBuf;

#[derive(Parser, Debug)]
pub struct Args {
    /// The network and its weights: cfdnet (the shipped student), cfdnet:realistic,
    /// cfdnet:W.cfd, raft-stereo:W.pth (iters=N unrolls N iterations; default: the weights'),
    /// a joint network: sdnet, ssmdnet:W, foggystereo, or a dehazer: ffa:W, ffa:tiny, aod:W,
    /// aod:realistic.
    #[arg(long)]
    pub model: String,
    /// The ONNX file to write (written whole or not at all).
    #[arg(long)]
    pub out: PathBuf,
    /// Input height the graph declares (a multiple of 32 for RAFT-Stereo and the students, of 64
    /// for SDNet and SSMDNet; with --width).
    #[arg(long, requires = "width", conflicts_with = "dynamic")]
    pub height: Option<usize>,
    /// Input width the graph declares (as --height; with --height).
    #[arg(long, requires = "height", conflicts_with = "dynamic")]
    pub width: Option<usize>,
    /// Symbolic sides (`height`, `width`): one file for every size (the default).
    #[arg(long)]
    pub dynamic: bool,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let size = a.height.zip(a.width);
    let e = models::export::export(&a.model, size).map_err(|e| anyhow::anyhow!("{e}"))?;
    stereo_io::atomic::ensure_not_input(&a.out, &[e.weights.as_path()])?;
    stereo_io::atomic::write_bytes_atomic(&a.out, &e.bytes)?;
    let sides = match size {
        Some((h, w)) => format!("{w}x{h}"),
        None => "dynamic sides".into(),
    };
    let unrolled = match e.iters {
        None => String::new(),
        Some(n) => format!(", {n} iterations unrolled"),
    };
    println!(
        "{}: {} from {} ({:.1} MB, ONNX opset {}{unrolled}, {sides}); {}",
        a.out.display(),
        a.model,
        e.weights.display(),
        e.bytes.len() as f64 / 1e6,
        e.opset,
        e.interface,
    );
    Ok(())
}
