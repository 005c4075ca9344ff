//! `fogbench bench-cfdnet`: inference and one training step of the CFDNet / RAFT-Stereo
//! presets at fixed sizes with random weights, peak memory included, next to the official
//! PyTorch RAFT-Stereo at the same configuration and thread count (`--pytorch`). Each
//! measurement runs in a fresh process.

use bench::cfdnet_speed::{Phase, measure};
use bench::net_speed::{NetTiming, run_child, run_pytorch};
use bench::perf::table;
use clap::Parser;
use std::path::PathBuf;

#[derive(Parser, Debug)]
pub struct Args {
    #[arg(long, value_delimiter = ',', default_values_t = ["tiny", "cfdnet", "realtime", "raft-stereo"].map(String::from))]
    pub preset: Vec<String>,
    /// Inference input HxW (batch 1).
    #[arg(long, default_value = "256x512", value_parser = parse_hw)]
    pub infer_size: (usize, usize),
    /// Training crop HxW.
    #[arg(long, default_value = "128x256", value_parser = parse_hw)]
    pub train_size: (usize, usize),
    #[arg(long, default_value_t = 2)]
    pub batch: usize,
    #[arg(long, default_value_t = 12)]
    pub iters: usize,
    /// Timed runs after one warm-up.
    #[arg(long, default_value_t = 2)]
    pub reps: usize,
    /// A checkout of princeton-vl/RAFT-Stereo: also time the official code under PyTorch.
    #[arg(long)]
    pub pytorch: Option<PathBuf>,
    #[arg(long, default_value = "python3")]
    pub python: String,
    /// Internal: measure one (preset, phase) in this process and print JSON.
    #[arg(long, hide = true)]
    pub child: Option<String>,
}

fn parse_hw(s: &str) -> Result<(usize, usize), String> {
    let (h, w) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("{s:?} must be HxW"))?;
    Ok((
        h.parse().map_err(|_| format!("bad height in {s:?}"))?,
        w.parse().map_err(|_| format!("bad width in {s:?}"))?,
    ))
}

/// The official code's configuration matching a preset, when there is one.
fn official(preset: &str) -> Option<(&'static str, &'static str)> {
    match preset {
        "raft-stereo" => Some(("raft-stereo", "same")),
        "realtime" => Some(("realtime", "same")),
        "cfdnet" => Some(("cfdnet-backbone", "without the converter")),
        _ => None,
    }
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let phases = [
        (Phase::Inference, "inference"),
        (Phase::TrainStep, "train-step"),
    ];
    let size_batch = |p: Phase| match p {
        Phase::Inference => (a.infer_size, 1),
        Phase::TrainStep => (a.train_size, a.batch),
    };
    if let Some(spec) = &a.child {
        let (preset, phase) = spec.split_once('/').unwrap_or((spec, "inference"));
        let phase: Phase = phase.parse().map_err(anyhow::Error::msg)?;
        let (hw, b) = size_batch(phase);
        let t = measure(preset, phase, hw, b, a.iters, a.reps)?;
        println!("{}", serde_json::to_string(&t)?);
        return Ok(());
    }
    let threads = rayon::current_num_threads();
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("benches/raft_pytorch.py");
    let mut rows = Vec::new();
    for preset in &a.preset {
        for (phase, pname) in phases {
            let ((h, w), b) = size_batch(phase);
            let mut cmd = super::child_process(threads)?;
            cmd.args(["bench-cfdnet"])
                .args(["--child", &format!("{preset}/{pname}")])
                .args([
                    "--iters",
                    &a.iters.to_string(),
                    "--reps",
                    &a.reps.to_string(),
                ])
                .args(["--batch", &a.batch.to_string()])
                .args([
                    "--infer-size",
                    &format!("{}x{}", a.infer_size.0, a.infer_size.1),
                ])
                .args([
                    "--train-size",
                    &format!("{}x{}", a.train_size.0, a.train_size.1),
                ]);
            let ours = run_child(cmd);
            let mut row = vec![preset.clone(), pname.to_string(), format!("{b}×{h}×{w}")];
            match &ours {
                Ok(t) => row.extend([
                    format!("{:.2}", t.median_s),
                    format!("{:.0}", t.peak_rss_mb),
                ]),
                Err(e) => row.extend([format!("failed: {e}"), String::new()]),
            }
            if let Some(dir) = &a.pytorch {
                match official(preset) {
                    None => row.extend([
                        "no equivalent".to_string(),
                        String::new(),
                        String::new(),
                        String::new(),
                        String::new(),
                    ]),
                    Some((cfg, note)) => {
                        let args: Vec<String> = [
                            "--config",
                            cfg,
                            "--mode",
                            pname,
                            "--size",
                            &format!("{h}x{w}"),
                            "--batch",
                            &b.to_string(),
                            "--iters",
                            &a.iters.to_string(),
                            "--reps",
                            &a.reps.to_string(),
                        ]
                        .iter()
                        .map(|s| s.to_string())
                        .collect();
                        let theirs: anyhow::Result<NetTiming> =
                            run_pytorch(&a.python, &script, dir, threads, &args)
                                .map_err(Into::into);
                        match (&ours, theirs) {
                            (Ok(o), Ok(t)) => row.extend([
                                format!("{cfg} ({note})"),
                                format!("{:.2}", t.median_s),
                                format!("{:.0}", t.peak_rss_mb),
                                format!("{:.2}×", o.median_s / t.median_s),
                                format!("{:.2}×", o.peak_rss_mb / t.peak_rss_mb),
                            ]),
                            (_, Err(e)) => row.extend([
                                format!("PyTorch failed: {e:#}"),
                                String::new(),
                                String::new(),
                                String::new(),
                                String::new(),
                            ]),
                            (Err(_), Ok(t)) => row.extend([
                                cfg.to_string(),
                                format!("{:.2}", t.median_s),
                                format!("{:.0}", t.peak_rss_mb),
                                String::new(),
                                String::new(),
                            ]),
                        }
                    }
                }
            }
            rows.push(row);
        }
    }
    let mut header = vec![
        "preset",
        "phase",
        "B×H×W",
        "fogbench s",
        "fogbench peak MiB",
    ];
    if a.pytorch.is_some() {
        header.extend([
            "PyTorch config",
            "PyTorch s",
            "PyTorch peak MiB",
            "time ratio",
            "memory ratio",
        ]);
    }
    println!(
        "{threads} threads, {} iterations, random weights, median of {} runs after a warm-up, each in a fresh process",
        a.iters, a.reps
    );
    print!("{}", table(&header, &rows));
    Ok(())
}
