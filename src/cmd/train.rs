//! `fogbench train --config FILE.toml --out DIR`: trains the CFDNet teacher or a student
//! variant (see docs/cfdnet.md for every key); `--resume` continues exactly.

use anyhow::Context;
use cfdnet::train::{Start, Trainer};
use clap::Parser;
use std::path::PathBuf;

#[derive(Parser, Debug)]
pub struct Args {
    /// The training config (TOML). Paths in it are relative to its folder.
    #[arg(long)]
    pub config: PathBuf,
    /// Output folder: checkpoint.cfd (resumable), model.cfd (final weights), log.csv.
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
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let mut sets = a.set.clone();
    if let Some(d) = &a.device {
        sets.push(format!("device={d:?}"));
    }
    let t = Trainer::new(&a.config, &a.out, &sets)?;
    stereo_io::ensure_not_input(&t.weights_path(), &[&a.config])?;
    let start = match (a.resume, a.overwrite) {
        (true, _) => Start::Resume,
        (_, true) => Start::Overwrite,
        _ => Start::Fresh,
    };
    let total = t.cfg.steps as u64;
    let pb = super::progress::bar(total, "train");
    if a.resume && t.checkpoint_path().exists() {
        let m = cfdnet::checkpoint::read_meta(&t.checkpoint_path())?;
        pb.set_position(m.step as u64);
    }
    let mut on_step = |l: &cfdnet::train::StepLog| {
        pb.set_position(l.step as u64);
        let mut msg = format!("loss {:.3} epe {:.2}", l.total, l.epe);
        for (n, v) in [("dist", l.dist), ("cont", l.cont)] {
            if let Some(v) = v {
                msg.push_str(&format!(" {n} {v:.3}"));
            }
        }
        pb.set_message(msg);
    };
    let s = t
        .run(start, a.stop_after, &mut on_step)
        .with_context(|| format!("training with {}", a.config.display()))?;
    pb.finish_and_clear();
    let last = s
        .last
        .as_ref()
        .map(|l| format!(", last loss {:.3}, EPE {:.2} px", l.total, l.epe))
        .unwrap_or_default();
    if s.resumed_from + s.steps_run >= t.cfg.steps {
        println!(
            "trained {} ({} steps, {:.0} s{last}) -> {}",
            t.cfg.stage,
            s.steps_run,
            s.seconds,
            s.weights.display()
        );
    } else {
        println!(
            "stopped at step {} of {} ({:.0} s{last}); continue with --resume",
            s.resumed_from + s.steps_run,
            t.cfg.steps,
            s.seconds
        );
    }
    Ok(())
}
