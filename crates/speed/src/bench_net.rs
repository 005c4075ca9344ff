//! The `fogbench speed net` experiment: a network's inference time and peak memory on real pairs
//! at the sizes of the RAFT-Stereo paper (KITTI 1242×375 → 1248×384, SceneFlow 960×540 →
//! 960×544), next to the official PyTorch code with the same weights and threads. Each
//! measurement runs in a fresh process.

use crate::error::{BenchError, Result};
use crate::net_speed::{NetTiming, run_pytorch, time_in_process};
use crate::process::run_child;
use crate::report::Table;
use crate::scratch::tempdir;
use std::path::{Path, PathBuf};
use std::process::Command;
use stereo_io::{read_disparity, read_image};

/// The official code to time beside fogbench.
#[derive(Clone, Debug)]
pub struct PyTorch {
    /// A checkout of princeton-vl/RAFT-Stereo.
    pub raft_dir: PathBuf,
    /// Python with torch, scipy, opt_einsum and pillow.
    pub python: String,
    /// The .pth it loads (default: the file the model spec names).
    pub weights: Option<PathBuf>,
}

/// What `speed net` measures.
#[derive(Clone, Debug)]
pub struct Options {
    /// The network as a model spec; `{iters}` is replaced per run
    /// (e.g. `raft-stereo:W.pth,iters={iters}`).
    pub model: String,
    /// Left and right images (none: [`default_pairs`]).
    pub pairs: Vec<(PathBuf, PathBuf)>,
    /// Recurrent iterations, each substituted for `{iters}` in `model`; one row per value and
    /// pair.
    pub iters: Vec<usize>,
    /// Timed runs after one warm-up.
    pub reps: usize,
    /// None leaves out the PyTorch columns.
    pub pytorch: Option<PyTorch>,
}

/// The KITTI 2015 and SceneFlow samples under `base`.
pub fn default_pairs(base: &Path) -> Vec<(PathBuf, PathBuf)> {
    let root = base.join("datasets/samples");
    vec![
        (
            root.join("kitti2015/training/image_2/000046_10.png"),
            root.join("kitti2015/training/image_3/000046_10.png"),
        ),
        (
            root.join("sceneflow/RGB_cleanpass/left/A-0032-0006.png"),
            root.join("sceneflow/RGB_cleanpass/right/A-0032-0006.png"),
        ),
    ]
}

/// The child mode: times `model` on the pair `reps` times after a warm-up in this process,
/// writing its last disparity to `out`.
pub fn child(
    model: &str,
    (l, r): (&Path, &Path),
    reps: usize,
    out: Option<&Path>,
) -> Result<NetTiming> {
    let m = models::build_str(model)?;
    let (li, ri) = (read_image(l)?, read_image(r)?);
    let (t, d) = time_in_process(m.as_ref(), &li, &ri, reps)?;
    if let Some(out) = out {
        stereo_io::write_disparity(out, &d, None)?;
    }
    Ok(t)
}

/// The child mode's arguments: `--child LEFT,RIGHT --model SPEC --reps N --child-out OUT`.
fn child_args(spec: &str, reps: usize, (l, r): (&Path, &Path), out: &Path) -> Vec<String> {
    vec![
        "--child".into(),
        format!("{},{}", l.display(), r.display()),
        "--model".into(),
        spec.into(),
        "--reps".into(),
        reps.to_string(),
        "--child-out".into(),
        out.display().to_string(),
    ]
}

/// The largest disagreement between two disparity files (none when they cannot be compared).
fn max_abs_diff(ours: &Path, theirs: &Path) -> Option<f64> {
    let a = read_disparity(ours, None).ok()?;
    let b = read_disparity(theirs, None).ok()?;
    ((a.width, a.height) == (b.width, b.height)).then(|| {
        a.data
            .iter()
            .zip(&b.data)
            .map(|(x, y)| f64::from((x - y).abs()))
            .fold(0.0, f64::max)
    })
}

/// The weights file of a model spec (`name:FILE,…`).
fn spec_weights(spec: &str) -> Option<PathBuf> {
    let arg = spec.split_once(':')?.1;
    Some(PathBuf::from(arg.split(',').next()?))
}

/// Runs the experiment: each (pair, iterations) in a fresh process made by `child` (the program
/// and its sub-command; the child mode's flags are added here), and under PyTorch through
/// `benches/raft_pytorch.py` of `base` when asked.
pub fn run(base: &Path, o: &Options, child: &dyn Fn() -> Command) -> Result<Table> {
    let threads = rayon::current_num_threads();
    let weights = o
        .pytorch
        .as_ref()
        .and_then(|p| p.weights.clone())
        .or_else(|| spec_weights(&o.model));
    let script = base.join("benches/raft_pytorch.py");
    let pairs = if o.pairs.is_empty() {
        default_pairs(base)
    } else {
        o.pairs.clone()
    };
    let tmp = tempdir()?;
    let mut rows = Vec::new();
    for (l, r) in &pairs {
        let name = l
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        for &iters in &o.iters {
            let spec = o.model.replace("{iters}", &iters.to_string());
            let ours_out = tmp.path().join(format!("{name}-{iters}.pfm"));
            let mut cmd = child();
            cmd.args(child_args(&spec, o.reps, (l, r), &ours_out));
            let ours: NetTiming = run_child(cmd).map_err(|e| BenchError::Measuring {
                what: format!("fogbench on {name}"),
                source: Box::new(e),
            })?;
            // PyTorch's timing and the largest disagreement between the two outputs.
            let theirs = o.pytorch.as_ref().map(|p| {
                let w = weights.as_ref().ok_or(BenchError::NoPytorchWeights)?;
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
                    o.reps.to_string(),
                    "--out".into(),
                    npy.display().to_string(),
                ];
                let t = run_pytorch(&p.python, &script, &p.raft_dir, threads, &args)?;
                Ok::<_, BenchError>((t, max_abs_diff(&ours_out, &npy)))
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
                    diff.map_or_else(|| "-".into(), |d| format!("{d:.1e}")),
                ]),
                // The reason in the first PyTorch column, the other four empty: rows stay as
                // long as the header.
                Some(Err(e)) => row.extend([
                    format!("PyTorch failed: {}", e.with_causes()),
                    "-".into(),
                    "-".into(),
                    "-".into(),
                    "-".into(),
                ]),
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
    if o.pytorch.is_some() {
        header.extend([
            "PyTorch s",
            "PyTorch peak MiB",
            "time ratio",
            "memory ratio",
            "max abs Δd (px)",
        ]);
    }
    Ok(Table {
        caption: format!(
            "{threads} threads, median of {} runs after a warm-up, each configuration in a fresh process",
            o.reps
        ),
        header: header.into_iter().map(String::from).collect(),
        rows,
    })
}
