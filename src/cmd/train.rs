//! `fogbench train --config FILE.toml --out DIR`: trains the network the config names
//! (`network`: the CFDNet teacher or a student variant by default, `aod-net`, `ffa-net`; see
//! docs/cfdnet.md and docs/baselines.md for every key); `--resume` continues exactly.

use anyhow::Context;
use clap::Parser;
use std::path::PathBuf;
use train::Start;

#[derive(Parser, Debug)]
pub struct Args {
    /// The training config (TOML). Paths in it are relative to its folder.
    #[arg(long)]
    pub config: PathBuf,
    /// Output folder: checkpoint.cfd (resumable), model.cfd (final weights), log.csv, and with
    /// a [validate] table best.cfd (the best validated step) and training.png (the curves).
    #[arg(long)]
    pub out: PathBuf,
    /// Continue from OUT/checkpoint.cfd (same config required; an error if there is none).
    #[arg(long, conflicts_with = "overwrite")]
    pub resume: bool,
    /// Delete an earlier run in OUT (checkpoint, weights, log) and start anew. Without it or
    /// --resume, a folder that holds a run is an error.
    #[arg(long)]
    pub overwrite: bool,
    /// Stop after this many steps of this run (the checkpoint allows --resume later).
    #[arg(long)]
    pub stop_after: Option<usize>,
    /// Override a config key: --set stage=student-c --set optim.lr=1e-3 (TOML values).
    #[arg(long, value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// The burn device to train on: cpu (burn-flex), or wgpu / cuda in builds with that
    /// feature; the same as --set device=NAME.
    #[arg(long)]
    pub device: Option<String>,
    /// Data-parallel training: the batch split over these devices, gradients summed on the
    /// first (`--devices wgpu:0,wgpu:1`; `cpu,cpu` splits on the one CPU device); the same as
    /// --set devices=[...].
    #[arg(long, value_delimiter = ',')]
    pub devices: Vec<String>,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let mut sets = a.set.clone();
    if let Some(d) = &a.device {
        sets.push(format!("device={d:?}"));
    }
    if !a.devices.is_empty() {
        let list: Vec<String> = a.devices.iter().map(|d| format!("{d:?}")).collect();
        sets.push(format!("devices=[{}]", list.join(", ")));
    }
    let t = models::training::trainer(&a.config, &a.out, &sets).map_err(|e| anyhow::anyhow!(e))?;
    stereo_io::ensure_not_input(&t.run_config().weights_path(), &[&a.config])?;
    let start = match (a.resume, a.overwrite) {
        (true, _) => Start::Resume,
        (_, true) => Start::Overwrite,
        _ => Start::Fresh,
    };
    drive(
        t.as_ref(),
        start,
        a.stop_after,
        &format!("training with {}", a.config.display()),
    )
}

/// Runs a prepared training (or adaptation) with a progress bar, and says where it stopped.
pub(crate) fn drive(
    t: &dyn train::Trainer,
    start: Start,
    stop_after: Option<usize>,
    context: &str,
) -> anyhow::Result<()> {
    let r = t.run_config();
    let steps = r.cfg.steps;
    let pb = super::progress::bar(steps as u64, "train");
    let mut on_step = |l: &train::StepLog| {
        pb.set_position(l.step as u64);
        let mut msg = format!("loss {:.3}", l.total);
        for (n, v) in &l.values {
            if let Some(v) = v {
                msg.push_str(&format!(" {n} {v:.3}"));
            }
        }
        if l.validated() {
            pb.println(format!("step {}: validation {}", l.step, scores(&l.val)));
        }
        pb.set_message(msg);
    };
    let s = t
        .train(start, stop_after, &mut on_step)
        .map_err(|e| anyhow::anyhow!(e))
        .with_context(|| context.to_string())?;
    pb.finish_and_clear();
    let last = s
        .last
        .as_ref()
        .map(|l| {
            let epe = l
                .get("epe")
                .map(|e| format!(", EPE {e:.2} px"))
                .unwrap_or_default();
            let psnr = l
                .get("psnr")
                .map(|e| format!(", PSNR {e:.2} dB"))
                .unwrap_or_default();
            format!(", last loss {:.4}{epe}{psnr}", l.total)
        })
        .unwrap_or_default();
    if s.resumed_from + s.steps_run >= steps {
        // An adaptation's label is its stage, `adapt`.
        let what = match t.label().as_str() {
            "adapt" => "adapted".to_string(),
            l => format!("trained {l}"),
        };
        println!(
            "{what} ({} steps, {:.0} s{last}) -> {}",
            s.steps_run,
            s.seconds,
            s.weights.display()
        );
    } else {
        println!(
            "stopped at step {} of {steps} ({:.0} s{last}); continue with --resume",
            s.resumed_from + s.steps_run,
            s.seconds
        );
    }
    if let Some((step, v)) = &s.best {
        println!(
            "best validation at step {step}: {} -> {}",
            scores(v),
            r.best_path().display()
        );
    }
    Ok(())
}

/// "val_epe_clean 1.23, val_bad3_clean 4.5, …" with the `val_` prefix dropped.
fn scores(v: &train::Values) -> String {
    v.iter()
        .filter_map(|(n, x)| x.map(|x| format!("{} {x:.3}", n.trim_start_matches("val_"))))
        .collect::<Vec<_>>()
        .join(", ")
}
