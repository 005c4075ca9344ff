//! Dehazer speed: inference on one image and a training step (forward, L1, backward, AdamW) on
//! a batch, with random weights, in this process; `benches/ffa_pytorch.py` times the official
//! FFA-Net code the same way.

use crate::error::{BenchError, Result};
use crate::harness::{Phase, read_back, timed_reps, uniform};
use crate::net_speed::NetTiming;
use burn::optim::{AdamWConfig, GradientsParams};
use burn::prelude::*;
use dehaze::{DehazeConfig, DehazeNet};

/// Median of `reps` runs after one warm-up, for `cfg` on `[batch, 3, h, w]`: inference, or a
/// training step with an L1 loss against a random target.
pub fn time(
    cfg: &DehazeConfig,
    phase: Phase,
    (h, w): (usize, usize),
    batch: usize,
    reps: usize,
) -> Result<NetTiming> {
    cfg.validate().map_err(|source| BenchError::InvalidConfig {
        network: cfg.name().into(),
        source,
    })?;
    let dev = Device::flex();
    dev.seed(0);
    let times = match phase {
        Phase::Inference => {
            let net = DehazeNet::new(cfg, &dev);
            let input = uniform([batch, 3, h, w], &dev);
            timed_reps(reps, || read_back(net.forward(input.clone())))?
        }
        Phase::TrainStep => {
            let ad = dev.clone().autodiff();
            let mut net = DehazeNet::new(cfg, &dev).fork(&ad).train();
            let mut optim = AdamWConfig::new().init();
            let shape = [batch, 3, h, w];
            let (input, target) = (uniform(shape, &ad), uniform(shape, &ad));
            timed_reps(reps, || {
                let loss = (net.forward(input.clone()) - target.clone()).abs().mean();
                let _: f32 = loss.clone().into_scalar();
                let grads = GradientsParams::from_grads(loss.backward(), &net);
                net = optim.step(1e-4, net.clone(), grads);
                Ok(())
            })?
        }
    };
    Ok(NetTiming::from_times(times, [h, w]))
}
