//! Joint-network speed (SDNet, SSMDNet, FoggyStereo): inference on one pair and a training step
//! (forward, the network's own loss against constant targets, backward, an AdamW update) on a
//! batch, with seeded random weights, in this process, for `fogbench speed joint`.

use crate::error::{BenchError, Result};
use crate::harness::{Phase, read_back, timed_reps, uniform};
use crate::net_speed::NetTiming;
use burn::optim::{AdamWConfig, GradientsParams};
use burn::prelude::*;
use joint::train::{JointBatch, Losses, batch_loss};
use joint::{JointConfig, JointNet};

/// Median of `reps` runs after one warm-up, for `cfg` on `[batch, 3, h, w]` pairs.
pub fn time(
    cfg: &JointConfig,
    phase: Phase,
    (h, w): (usize, usize),
    batch: usize,
    reps: usize,
) -> Result<NetTiming> {
    let network = || cfg.name().to_string();
    cfg.validate().map_err(|source| BenchError::InvalidConfig {
        network: network(),
        source,
    })?;
    let m = cfg.multiple();
    if h % m != 0 || w % m != 0 {
        return Err(BenchError::Size {
            network: network(),
            h,
            w,
            multiple: m,
        });
    }
    let dev = Device::flex();
    dev.seed(0);
    let shape = [batch, 3, h, w];
    let times = match phase {
        Phase::Inference => {
            let net = JointNet::new(cfg, &dev);
            let (l, r) = (uniform(shape, &dev), uniform(shape, &dev));
            timed_reps(reps, || {
                let out = net.forward(l.clone(), r.clone());
                match out.disparities.last().cloned() {
                    Some(d) => read_back(d),
                    None => Ok(()),
                }
            })?
        }
        Phase::TrainStep => {
            let ad = dev.clone().autodiff();
            let mut net = JointNet::new(cfg, &dev).fork(&ad).train();
            let losses =
                Losses::parse(cfg, toml::Table::new()).map_err(|source| BenchError::Joint {
                    network: network(),
                    source: Box::new(source),
                })?;
            let mut optim = AdamWConfig::new().init();
            let one = |c: usize, v: f32| Tensor::<4>::full([batch, c, h, w], v, &ad);
            let b = JointBatch {
                left: uniform(shape, &ad),
                right: uniform(shape, &ad),
                clean: uniform(shape, &ad),
                disp: one(1, 20.0),
                valid: one(1, 1.0),
                transmission: one(1, 0.5),
                airlight: Tensor::full([batch, 3], 0.9, &ad),
            };
            timed_reps(reps, || {
                let (loss, _, _) =
                    batch_loss(&net, &losses, b.clone()).map_err(|source| BenchError::Loss {
                        network: network(),
                        source: Box::new(source),
                    })?;
                let grads = GradientsParams::from_grads(loss.backward(), &net);
                net = optim.step(1e-4, net.clone(), grads);
                Ok(())
            })?
        }
    };
    Ok(NetTiming::from_times(times, [h, w]))
}
