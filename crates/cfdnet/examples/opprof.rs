//! Time per layer kind of one RAFT-Stereo / CFDNet pass, forward and backward, so the next
//! bottleneck is visible: `cargo run --release -p cfdnet --example opprof -- PRESET MODE
//! [HxW] [ITERS] [CONV]` with MODE `infer` (batch 1, default 256x512) or `train` (batch 2,
//! default 128x256), CONV `burn`, `f2` (default) or `f4`. Prints a Markdown table.
//!
//! Forward times are measured in the pass itself (burn-flex runs each op when called). The
//! backward column replays each recorded convolution alone at its shapes (forward + backward
//! minus forward, median of 3) and scales by its calls: an estimate, next to the measured
//! backward pass as a whole.
use burn::prelude::*;
use cfdnet::model::normalize;
use cfdnet::{RaftStereo, RaftStereoConfig};
use netcore::conv::{CpuConv, set_cpu_conv};
use netcore::profile;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let preset = args.get(1).map_or("raft-stereo", String::as_str);
    let train = args.get(2).map(String::as_str) == Some("train");
    let (h, w) = args
        .get(3)
        .and_then(|s| s.split_once('x'))
        .and_then(|(h, w)| Some((h.parse().ok()?, w.parse().ok()?)))
        .unwrap_or(if train { (128, 256) } else { (256, 512) });
    let iters: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(12);
    set_cpu_conv(match args.get(5).map(String::as_str) {
        Some("burn") => CpuConv::Burn,
        Some("f4") => CpuConv::WinogradF4,
        _ => CpuConv::WinogradF2,
    });
    let b = if train { 2 } else { 1 };
    let dev = Device::flex();
    let run_dev = if train {
        dev.clone().autodiff()
    } else {
        dev.clone()
    };
    let cfg = RaftStereoConfig::preset(preset).expect("preset");
    let net = RaftStereo::new(&cfg, &dev).fork(&run_dev);
    let net = if train { net.train() } else { net };
    let img = |s: f32| {
        let v: Vec<f32> = (0..b * 3 * h * w)
            .map(|i| 127.0 + 100.0 * ((i % w) as f32 * 0.21 + s).sin())
            .collect();
        Tensor::<4>::from_data(TensorData::new(v, [b, 3, h, w]), &run_dev)
    };
    // One pass: (forward time, backward time).
    let pass = || {
        let t0 = Instant::now();
        let (ctx, feats) = net.encode(normalize(img(0.0)), normalize(img(7.0)));
        let f1 = feats.converted.clone().narrow(0, 0, b);
        let f2 = feats.converted.narrow(0, b, b);
        let out = net.refine(f1, f2, ctx, iters, !train);
        let loss = out
            .disparities
            .iter()
            .fold(Tensor::<1>::zeros([1], &run_dev), |a, d| {
                a + d.clone().abs().mean()
            });
        let _: f32 = loss.clone().into_scalar();
        let t1 = Instant::now();
        if train {
            drop(loss.backward());
        }
        (t1 - t0, t1.elapsed())
    };
    pass();
    profile::start();
    let (fwd, bwd) = pass();
    let records = profile::stop();

    let mut replayed: BTreeMap<String, Duration> = BTreeMap::new();
    if train {
        let mut seen: BTreeMap<(String, [usize; 4], [usize; 4]), usize> = BTreeMap::new();
        for r in &records {
            *seen.entry((r.kind.clone(), r.input, r.conv)).or_default() += 1;
        }
        for ((kind, input, conv), n) in seen {
            let r = profile::Record {
                kind: kind.clone(),
                input,
                conv,
                elapsed: Duration::ZERO,
            };
            if let Some((f, both)) = profile::replay_conv(&r, &dev.clone().autodiff(), 3) {
                *replayed.entry(kind).or_default() += both.saturating_sub(f) * n as u32;
            }
        }
    }
    println!(
        "{preset}, {} {b}×{h}×{w}, {iters} iterations, {} threads: forward {:.0} ms{}",
        if train { "training step" } else { "inference" },
        rayon::current_num_threads(),
        ms(fwd),
        if train {
            format!(", backward {:.0} ms", ms(bwd))
        } else {
            String::new()
        }
    );
    println!();
    println!(
        "| layer kind | calls | forward ms | share of forward |{}",
        if train {
            " backward ms (replayed) |"
        } else {
            ""
        }
    );
    println!("|---|---:|---:|---:|{}", if train { "---:|" } else { "" });
    let mut counted = Duration::ZERO;
    for (kind, n, t) in profile::by_kind(&records) {
        counted += t;
        let back = replayed
            .get(&kind)
            .map_or(String::new(), |d| format!(" {:.0} |", ms(*d)));
        println!(
            "| {kind} | {n} | {:.0} | {:.0} % |{}",
            ms(t),
            100.0 * t.as_secs_f64() / fwd.as_secs_f64(),
            if train && back.is_empty() {
                " |".to_string()
            } else {
                back
            }
        );
    }
    let rest = fwd.saturating_sub(counted);
    println!(
        "| everything else (activations, correlation, lookup, upsampling, copies) | | {:.0} | {:.0} % |{}",
        ms(rest),
        100.0 * rest.as_secs_f64() / fwd.as_secs_f64(),
        if train { " |" } else { "" }
    );
}
