//! `fogbench bench-net`: a network's inference time and peak memory on real pairs at the
//! sizes of the RAFT-Stereo paper (KITTI 1242×375 → 1248×384, SceneFlow 960×540 → 960×544),
//! next to the official PyTorch code with the same weights and threads. Each measurement runs
//! in a fresh process.

use anyhow::Context;
use bench::net_speed::{NetTiming, run_child, run_pytorch, time_in_process};
use bench::perf::table;
use clap::Parser;
use std::path::PathBuf;
use stereo_io::{read_disparity, read_image};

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

fn pairs(a: &Args) -> anyhow::Result<Vec<(PathBuf, PathBuf)>> {
    if a.pair.is_empty() {
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("datasets/samples");
        return Ok(vec![
            (
                root.join("kitti2015/training/image_2/000046_10.png"),
                root.join("kitti2015/training/image_3/000046_10.png"),
            ),
            (
                root.join("sceneflow/RGB_cleanpass/left/A-0032-0006.png"),
                root.join("sceneflow/RGB_cleanpass/right/A-0032-0006.png"),
            ),
        ]);
    }
    a.pair
        .iter()
        .map(|p| {
            let (l, r) = p.split_once(',').context("--pair takes LEFT,RIGHT")?;
            Ok((PathBuf::from(l), PathBuf::from(r)))
        })
        .collect()
}

fn child(a: &Args) -> anyhow::Result<()> {
    let (l, r) = pairs(a)?.remove(0);
    let m = super::models::build(&a.model)?;
    let (li, ri) = (read_image(&l)?, read_image(&r)?);
    let (t, d) = time_in_process(m.as_ref(), &li, &ri, a.reps)?;
    if let Some(out) = &a.child_out {
        stereo_io::write_disparity(out, &d, None)?;
    }
    println!("{}", serde_json::to_string(&t)?);
    Ok(())
}

fn max_abs_diff(ours: &std::path::Path, theirs: &std::path::Path) -> anyhow::Result<f64> {
    let a = read_disparity(ours, None)?;
    let b = read_disparity(theirs, None)?;
    anyhow::ensure!(
        (a.width, a.height) == (b.width, b.height),
        "outputs differ in size"
    );
    Ok(a.data
        .iter()
        .zip(&b.data)
        .map(|(x, y)| (x - y).abs() as f64)
        .fold(0.0, f64::max))
}

pub fn run(a: Args) -> anyhow::Result<()> {
    if a.child {
        return child(&a);
    }
    let threads = rayon::current_num_threads();
    let weights = a.pytorch_weights.clone().or_else(|| {
        let arg = a.model.split_once(':')?.1;
        Some(PathBuf::from(arg.split(',').next()?))
    });
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("benches/raft_pytorch.py");
    let tmp = tempfile::tempdir()?;
    let mut rows = Vec::new();
    for (l, r) in pairs(&a)? {
        let name = l
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        for &iters in &a.iters {
            let spec = a.model.replace("{iters}", &iters.to_string());
            let ours_out = tmp.path().join(format!("{name}-{iters}.pfm"));
            let mut cmd = super::child_process(threads)?;
            cmd.args(["bench-net", "--child"])
                .args(["--model", &spec, "--reps", &a.reps.to_string()])
                .arg("--pair")
                .arg(format!("{},{}", l.display(), r.display()))
                .arg("--child-out")
                .arg(&ours_out);
            let ours = run_child(cmd).with_context(|| format!("fogbench on {name}"))?;
            // PyTorch's timing and the largest disagreement between the two outputs.
            let theirs: Option<anyhow::Result<(NetTiming, Option<f64>)>> =
                a.pytorch.as_ref().map(|dir| {
                    let w = weights.as_ref().context("give --pytorch-weights")?;
                    let npy = tmp.path().join(format!("{name}-{iters}.npy"));
                    let args: Vec<String> = vec![
                        "--weights".into(),
                        w.display().to_string(),
                        "--left".into(),
                        l.display().to_string(),
                        "--right".into(),
                        r.display().to_string(),
                        "--iters".into(),
                        iters.to_string(),
                        "--reps".into(),
                        a.reps.to_string(),
                        "--out".into(),
                        npy.display().to_string(),
                    ];
                    let t = run_pytorch(&a.python, &script, dir, threads, &args)?;
                    Ok((t, max_abs_diff(&ours_out, &npy).ok()))
                });
            let mut row = vec![
                name.clone(),
                format!("{}×{}", ours.padded[1], ours.padded[0]),
                iters.to_string(),
                format!("{:.2}", ours.median_s),
                format!("{:.0}", ours.peak_rss_mb),
            ];
            match theirs {
                Some(Ok((t, diff))) => row.extend([
                    format!("{:.2}", t.median_s),
                    format!("{:.0}", t.peak_rss_mb),
                    format!("{:.2}×", ours.median_s / t.median_s),
                    format!("{:.2}×", ours.peak_rss_mb / t.peak_rss_mb),
                    diff.map(|d| format!("{d:.1e}"))
                        .unwrap_or_else(|| "-".into()),
                ]),
                Some(Err(e)) => row.push(format!("PyTorch failed: {e:#}")),
                None => {}
            }
            rows.push(row);
        }
    }
    let mut header = vec![
        "pair",
        "padded W×H",
        "iters",
        "fogbench s",
        "fogbench peak MiB",
    ];
    if a.pytorch.is_some() {
        header.extend([
            "PyTorch s",
            "PyTorch peak MiB",
            "time ratio",
            "memory ratio",
            "max abs Δd (px)",
        ]);
    }
    println!(
        "{} threads, median of {} runs after a warm-up, each configuration in a fresh process",
        threads, a.reps
    );
    print!("{}", table(&header, &rows));
    Ok(())
}
