//! `fogbench adapt --model SPEC --root DIR --out OUT`: fine-tunes a network on the stereo pairs
//! under DIR without their ground truth (photometric reconstruction, smoothness, confident SGM
//! pseudo-labels, fog consistency, an anchor to the source; docs/adapt.md), into
//! `OUT/model.cfd`, loadable as `cfdnet:OUT/model.cfd`. `--resume` continues exactly.

use clap::Parser;
use std::path::PathBuf;
use train::Start;

#[derive(Parser, Debug)]
pub struct Args {
    /// The network and its weights: cfdnet (the shipped student), cfdnet:W.cfd, cfdnet:realistic,
    /// raft-stereo:W.pth, …
    #[arg(long)]
    pub model: String,
    /// The pairs: any layout `fogbench info` recognises, or a folder with left/ and right/
    /// images of the same names. Ground truth, if there is any, is never read.
    #[arg(long)]
    pub root: PathBuf,
    /// The layout of --root, when detection picks the wrong one (`fogbench info` lists them;
    /// `pairs` is the plain left/ and right/ folder).
    #[arg(long)]
    pub layout: Option<String>,
    /// Output folder: model.cfd (the adapted weights), checkpoint.cfd (resumable), log.csv,
    /// training.png, and adapt.toml (the recipe run, when --config is not given).
    #[arg(long)]
    pub out: PathBuf,
    /// Optimizer steps (the same as --set steps=N; default: the recipe's, 200).
    #[arg(long)]
    pub steps: Option<usize>,
    /// The recipe (TOML: [adapt] loss weights, [data] source = "unlabelled", [augment], [fog],
    /// [optim]); default: benchmarks/adapt/default.toml, built in.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Override a recipe key: --set adapt.pseudo=0 --set optim.lr=1e-5 (TOML values).
    #[arg(long, value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Continue from OUT/checkpoint.cfd (same recipe, weights and pairs required).
    #[arg(long, conflicts_with = "overwrite")]
    pub resume: bool,
    /// Delete an earlier run in OUT and start anew.
    #[arg(long)]
    pub overwrite: bool,
    /// Stop after this many steps of this run (the checkpoint allows --resume later).
    #[arg(long)]
    pub stop_after: Option<usize>,
    /// The burn device: cpu, or wgpu / cuda in builds with that feature.
    #[arg(long)]
    pub device: Option<String>,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    if !a.root.is_dir() {
        anyhow::bail!("--root {}: not a folder of stereo pairs", a.root.display());
    }
    let root = std::fs::canonicalize(&a.root)?;
    let config = match &a.config {
        Some(c) => c.clone(),
        None => {
            // The built-in recipe, written beside the run so that a resume reads the same.
            let path = a.out.join("adapt.toml");
            let same =
                std::fs::read(&path).is_ok_and(|b| b == models::adapt::DEFAULT_CONFIG.as_bytes());
            if !same {
                if path.exists() && a.resume {
                    anyhow::bail!(
                        "{}: the recipe this run started with differs from this fogbench's \
                         built-in one; resume with --config {}",
                        path.display(),
                        path.display()
                    );
                }
                stereo_io::atomic::write_bytes_atomic(
                    &path,
                    models::adapt::DEFAULT_CONFIG.as_bytes(),
                )?;
            }
            path
        }
    };
    // A JSON string is a TOML basic string (the same escapes).
    let mut sets = vec![format!(
        "data.root={}",
        serde_json::to_string(&root.display().to_string())?
    )];
    if let Some(l) = &a.layout {
        sets.push(format!("data.layout={}", serde_json::to_string(l)?));
    }
    if let Some(n) = a.steps {
        sets.push(format!("steps={n}"));
    }
    if let Some(d) = &a.device {
        sets.push(format!("device={d:?}"));
    }
    sets.extend(a.set.iter().cloned());
    let t = models::adapt::adapter(&a.model, &config, &a.out, &sets)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    stereo_io::ensure_not_input(&t.run_config().weights_path(), &[&config, &root])?;
    let start = match (a.resume, a.overwrite) {
        (true, _) => Start::Resume,
        (_, true) => Start::Overwrite,
        _ => Start::Fresh,
    };
    super::train::drive(
        t.as_ref(),
        start,
        a.stop_after,
        &format!("adapting {} on {}", a.model, root.display()),
    )
}
