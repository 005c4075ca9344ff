//! Dehazer speed: inference on one image and a training step (forward, L1, backward, AdamW) on
//! a batch, with random weights, in this process; `benches/ffa_pytorch.py` times the official
//! FFA-Net code the same way.

use crate::error::{BenchError, Result};
use crate::net_speed::NetTiming;
use burn::optim::{AdamWConfig, GradientsParams};
use burn::prelude::*;
use dehaze::{DehazeConfig, DehazeNet};

/// What is timed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// A forward pass, read back to the host.
    Inference,
    /// Forward, L1 loss against a random target, backward and an AdamW update.
    TrainStep,
}

/// A tensor of `shape` drawn uniformly from 0…1 on `dev` (seeded by the caller).
pub(crate) fn uniform(shape: [usize; 4], dev: &Device) -> Tensor<4> {
    Tensor::<4>::random(shape, burn::tensor::Distribution::Uniform(0.0, 1.0), dev)
}

/// Reads a result back to the host, so that a timing includes all the work behind it.
pub(crate) fn read_back(t: Tensor<4>) -> Result<()> {
    t.into_data()
        .try_to_vec::<f32>()
        .map(|_| ())
        .map_err(BenchError::Tensor)
}

/// Seconds of each of `reps` runs of `f` after one warm-up run.
pub(crate) fn timed_reps(reps: usize, mut f: impl FnMut() -> Result<()>) -> Result<Vec<f64>> {
    let mut times = Vec::new();
    for i in 0..=reps.max(1) {
        let t = std::time::Instant::now();
        f()?;
        if i > 0 {
            times.push(t.elapsed().as_secs_f64());
        }
    }
    Ok(times)
}

/// Median of `reps` runs after one warm-up, for `cfg` on `[batch, 3, h, w]`.
pub fn time(
    cfg: &DehazeConfig,
    mode: Mode,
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
    let times = match mode {
        Mode::Inference => {
            let net = DehazeNet::new(cfg, &dev);
            let input = uniform([batch, 3, h, w], &dev);
            timed_reps(reps, || read_back(net.forward(input.clone())))?
        }
        Mode::TrainStep => {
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
