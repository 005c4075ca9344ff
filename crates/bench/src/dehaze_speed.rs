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
    Inference,
    TrainStep,
}

/// Median of `reps` runs after one warm-up, for `cfg` on `[batch, 3, h, w]`.
pub fn time(
    cfg: &DehazeConfig,
    mode: Mode,
    (h, w): (usize, usize),
    batch: usize,
    reps: usize,
) -> Result<NetTiming> {
    cfg.validate().map_err(BenchError::Other)?;
    let dev = Device::flex();
    dev.seed(0);
    let x = |d: &Device| {
        Tensor::<4>::random(
            [batch, 3, h, w],
            burn::tensor::Distribution::Uniform(0.0, 1.0),
            d,
        )
    };
    let mut times = Vec::new();
    match mode {
        Mode::Inference => {
            let net = DehazeNet::new(cfg, &dev);
            let input = x(&dev);
            for i in 0..=reps.max(1) {
                let t = std::time::Instant::now();
                let _: Vec<f32> = net
                    .forward(input.clone())
                    .into_data()
                    .try_to_vec()
                    .map_err(|e| BenchError::Other(format!("{e:?}")))?;
                if i > 0 {
                    times.push(t.elapsed().as_secs_f64());
                }
            }
        }
        Mode::TrainStep => {
            let ad = dev.clone().autodiff();
            let mut net = DehazeNet::new(cfg, &dev).fork(&ad).train();
            let mut optim = AdamWConfig::new().init();
            let (input, target) = (x(&ad), x(&ad));
            for i in 0..=reps.max(1) {
                let t = std::time::Instant::now();
                let loss = (net.forward(input.clone()) - target.clone()).abs().mean();
                let _: f32 = loss.clone().into_scalar();
                let grads = GradientsParams::from_grads(loss.backward(), &net);
                net = optim.step(1e-4, net, grads);
                if i > 0 {
                    times.push(t.elapsed().as_secs_f64());
                }
            }
        }
    }
    Ok(NetTiming::from_times(times, [h, w]))
}
