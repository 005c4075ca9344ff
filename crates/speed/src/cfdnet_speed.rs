//! CFDNet / RAFT-Stereo configurations timed with random weights on a synthetic pair: one
//! inference (test mode) and one training step (forward in train mode with every iteration's
//! disparity, the sequence loss, backward, an AdamW update), for `fogbench speed cfdnet`.
//! One configuration per process, so the peak memory is that configuration's.

use crate::error::{BenchError, Result};
use crate::harness::{Phase, read_back};
use crate::net_speed::NetTiming;
use burn::optim::{AdamWConfig, GradientsParams};
use burn::prelude::*;
use cfdnet::loss::{SequenceWeights, sequence_loss};
use cfdnet::{RaftStereo, RaftStereoConfig};

/// A smooth 0…255 pattern `[b, 3, h, w]`, shifted by `phase` (the right view).
fn pattern(b: usize, h: usize, w: usize, phase: f32, device: &Device) -> Tensor<4> {
    let v: Vec<f32> = (0..b * 3 * h * w)
        .map(|i| {
            let x = (i % w) as f32;
            let y = ((i / w) % h) as f32;
            127.5 + 100.0 * ((x + phase) * 0.21).sin() * (y * 0.13).cos()
        })
        .collect();
    Tensor::<4>::from_data(TensorData::new(v, [b, 3, h, w]), device)
}

/// Median seconds of `reps` runs of `phase` after one warm-up, with the peak memory: inference
/// reads the last disparity back; a training step is the sequence loss on every iteration's
/// disparity.
pub fn measure(
    preset: &str,
    phase: Phase,
    (h, w): (usize, usize),
    batch: usize,
    iters: usize,
    reps: usize,
) -> Result<NetTiming> {
    let cfg = RaftStereoConfig::preset(preset).ok_or_else(|| BenchError::UnknownPreset {
        kind: "cfdnet",
        preset: preset.to_string(),
        known: cfdnet::config::PRESETS.to_vec(),
    })?;
    let f = 32.max(cfg.factor() * 8);
    if h % f != 0 || w % f != 0 {
        return Err(BenchError::Size {
            network: preset.to_string(),
            h,
            w,
            multiple: f,
        });
    }
    if iters == 0 {
        return Err(BenchError::Config {
            network: preset.to_string(),
            reason: "0 iterations".into(),
        });
    }
    let dev = cfdnet::device::device("cpu")?;
    dev.seed(0);
    let mut times = Vec::new();
    match phase {
        Phase::Inference => {
            let net = RaftStereo::new(&cfg, &dev);
            let (l, r) = (
                pattern(batch, h, w, 0.0, &dev),
                pattern(batch, h, w, 7.0, &dev),
            );
            for k in 0..=reps.max(1) {
                let t = std::time::Instant::now();
                let out = net.forward(l.clone(), r.clone(), iters, true);
                if let Some(d) = out.disparities.last().cloned() {
                    read_back(d)?;
                }
                if k > 0 {
                    times.push(t.elapsed().as_secs_f64());
                }
            }
        }
        Phase::TrainStep => {
            let ad = dev.clone().autodiff();
            let mut net = RaftStereo::new(&cfg, &dev).fork(&ad).train();
            let mut optim = AdamWConfig::new().init();
            let (l, r) = (
                pattern(batch, h, w, 0.0, &ad),
                pattern(batch, h, w, 7.0, &ad),
            );
            let gt = Tensor::<4>::full([batch, 1, h, w], 7.0, &ad);
            let valid = Tensor::<4>::ones([batch, 1, h, w], &ad);
            for k in 0..=reps.max(1) {
                let t = std::time::Instant::now();
                let out = net.forward(l.clone(), r.clone(), iters, false);
                let loss = sequence_loss(&out.disparities, &gt, &valid, SequenceWeights::default());
                let grads = GradientsParams::from_grads(loss.backward(), &net);
                net = optim.step(1e-4, net, grads);
                if k > 0 {
                    times.push(t.elapsed().as_secs_f64());
                }
            }
        }
    }
    Ok(NetTiming::from_times(times, [h, w]))
}
