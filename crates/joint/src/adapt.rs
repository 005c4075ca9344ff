//! SDNet, SSMDNet or FoggyStereo adapted to unlabelled pairs (`fogbench adapt`): the shared
//! loop's self-supervised losses ([`::train::adapt`]) on the network's disparities, started from
//! its weights, saved as a file of the same family (`sdnet:OUT/model.cfd`, …). Only the
//! disparity is adapted: the dehazing heads (transmission, airlight) have no unlabelled target
//! here and move only through the layers they share.

use crate::blocks::upsample2;
use crate::checkpoint::{self, Meta};
use crate::error::JointError;
use crate::model::{JointNet, SCALES};
use ::train::adapt::{AdaptConfig, AdaptPasses, PseudoLabeler, adapt_step, prepare_adaptation};
use ::train::batch::HostBatch;
use ::train::{Resumed, Run, Start, StepLog, Summary, Task, Terms, TrainError};
use burn::optim::ModuleOptimizer;
use burn::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// `[B, 1, H/s, W/s]` disparity in pixels of its scale → `[B, 1, H, W]` in full-resolution
/// pixels (bilinear, `s` a power of two).
fn to_full(mut d: Tensor<4>, s: usize) -> Tensor<4> {
    let mut k = 1;
    while k < s {
        d = upsample2(d);
        k *= 2;
    }
    d.mul_scalar(s as f32)
}

/// Every scale's disparity at full resolution, coarse to fine (SDNet, SSMDNet: 1/8 … 1/1;
/// FoggyStereo: its one full-resolution answer). Views 0–255.
fn disparities(net: &JointNet, left: Tensor<4>, right: Tensor<4>) -> Vec<Tensor<4>> {
    let out = net.forward(left.div_scalar(255.0), right.div_scalar(255.0));
    let n = out.disparities.len();
    out.disparities
        .into_iter()
        .enumerate()
        .map(|(i, d)| match n {
            1 => d,
            _ => to_full(d, SCALES[SCALES.len() - n + i]),
        })
        .collect()
}

fn answer(mut d: Vec<Tensor<4>>) -> Tensor<4> {
    d.pop()
        .expect("a joint network gives at least one disparity")
}

struct Passes<'a> {
    net: &'a JointNet,
    source: &'a JointNet,
}

impl AdaptPasses for Passes<'_> {
    fn trained(&self, left: Tensor<4>, right: Tensor<4>) -> Vec<Tensor<4>> {
        disparities(self.net, left, right)
    }
    fn detached(&self, left: Tensor<4>, right: Tensor<4>) -> Tensor<4> {
        answer(disparities(&self.net.clone().valid(), left, right))
    }
    fn source(&self, left: Tensor<4>, right: Tensor<4>) -> Tensor<4> {
        answer(disparities(self.source, left, right))
    }
}

struct AdaptTask {
    meta: Meta,
    cfg: AdaptConfig,
    source: JointNet,
    device: Device,
}

impl Task for AdaptTask {
    type Model = JointNet;

    fn columns(&self) -> Vec<&'static str> {
        AdaptConfig::COLUMNS.to_vec()
    }
    fn batch_metric(&self) -> Option<&'static str> {
        Some("photometric")
    }
    fn needs_fog(&self) -> bool {
        self.cfg.fog > 0.0
    }
    fn check(&self, run: &::train::RunConfig) -> Result<(), TrainError> {
        let [h, w] = run.augment.crop;
        let multiple = self.meta.network.multiple();
        if h % multiple != 0 || w % multiple != 0 {
            return Err(TrainError::network(JointError::Crop {
                crop: [h, w],
                network: self.meta.network.name(),
                multiple,
            }));
        }
        Ok(())
    }
    /// Every term is a mean over samples' pixels: a part weighs its samples.
    fn share(&self, part: &HostBatch) -> f64 {
        part.batch as f64
    }
    fn init(&self, _init: Option<&Path>, device: &Device) -> Result<JointNet, TrainError> {
        Ok(self.source.clone().fork(device))
    }
    fn load(&self, path: &Path, device: &Device) -> Result<Resumed<JointNet>, TrainError> {
        let l = checkpoint::load(path, device).map_err(TrainError::network)?;
        if l.meta.network != self.meta.network {
            return Err(TrainError::Checkpoint {
                path: path.to_path_buf(),
                reason: "holds another network configuration than the source weights".into(),
            });
        }
        Ok(l.into())
    }
    fn save(
        &self,
        path: &Path,
        model: JointNet,
        step: usize,
        optim: Option<&ModuleOptimizer>,
    ) -> Result<(), TrainError> {
        let meta = Meta {
            step,
            ..self.meta.clone()
        };
        checkpoint::save(path, &meta, &model, optim).map_err(TrainError::network)
    }
    fn step(&self, model: &JointNet, hb: &HostBatch, dev: &Device) -> Result<Terms, TrainError> {
        let passes = Passes {
            net: model,
            source: &self.source,
        };
        Ok(adapt_step(&self.cfg, hb, dev, &self.device, &passes))
    }
}

/// `fogbench adapt` for the joint networks: a run of an adaptation config from a joint
/// network's weight file.
pub struct Adapter {
    run: Run,
    source_path: PathBuf,
}

impl Adapter {
    /// A prepared run of `config` (read with `sets`) adapting the joint-network file at `source`,
    /// which must hold a `network` (`sdnet`, `ssmdnet`, `foggystereo`), into `out`, labelled by
    /// `labeler`; errors name the file.
    pub fn new(
        network: &str,
        config: &Path,
        out: &Path,
        sets: &[String],
        source: &Path,
        labeler: Option<Arc<dyn PseudoLabeler>>,
    ) -> Result<Self, JointError> {
        // Fail on bad weights (another family, a damaged file) now, before any pair is read.
        let held = checkpoint::load(source, &Device::flex())?
            .meta
            .network
            .name();
        if held != network {
            return Err(JointError::Weights {
                path: source.to_path_buf(),
                reason: format!("holds {held} weights, not {network}"),
            });
        }
        let (run, rest) = prepare_adaptation(config, out, sets, source, labeler)?;
        if let Some(k) = rest.keys().next() {
            return Err(JointError::Train(TrainError::ConfigFile {
                path: config.to_path_buf(),
                reason: format!("{k}: not a key of a joint network's adaptation config"),
            }));
        }
        Ok(Adapter {
            run,
            source_path: source.to_path_buf(),
        })
    }

    /// Adapts; `start` and `stop_after` as for training.
    pub fn run(
        &self,
        start: Start,
        stop_after: Option<usize>,
        on_step: &mut dyn FnMut(&StepLog),
    ) -> Result<Summary, JointError> {
        let device = netcore::device::device(self.run.cfg.device.as_str())?;
        let l = checkpoint::load(&self.source_path, &device)?;
        let meta = Meta {
            step: 0,
            seed: self.run.cfg.seed,
            config_sha256: self.run.config_sha256.clone(),
            ..l.meta
        };
        let task = AdaptTask {
            cfg: self.run.cfg.adapt.clone().unwrap_or_default(),
            source: l.network,
            meta,
            device,
        };
        Ok(self.run.run(&task, start, stop_after, on_step)?)
    }
}

impl ::train::Trainer for Adapter {
    fn run_config(&self) -> &Run {
        &self.run
    }
    fn label(&self) -> String {
        "adapt".into()
    }
    fn train(
        &self,
        start: Start,
        stop_after: Option<usize>,
        on_step: &mut dyn FnMut(&StepLog),
    ) -> Result<Summary, Box<dyn std::error::Error + Send + Sync>> {
        Ok(self.run(start, stop_after, on_step)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::JointConfig;

    #[test]
    fn coarse_disparities_come_to_full_resolution_in_full_resolution_pixels() {
        let dev = Device::flex();
        // 2 px at 1/4 scale is 8 px at full resolution, everywhere (bilinear keeps a constant).
        let d = Tensor::<4>::full([1, 1, 3, 5], 2.0, &dev);
        let v: Vec<f32> = to_full(d, 4).into_data().try_to_vec().unwrap();
        assert_eq!(v.len(), 12 * 20);
        assert!(v.iter().all(|x| (*x - 8.0).abs() < 1e-6), "{:?}", &v[..4]);
        // A ramp along x keeps its slope in full-resolution pixels per pixel.
        let ramp = Tensor::<4>::from_data(
            TensorData::new(vec![0.0f32, 1.0, 2.0, 3.0], [1, 1, 1, 4]),
            &dev,
        );
        let r: Vec<f32> = to_full(ramp, 2).into_data().try_to_vec().unwrap();
        assert_eq!(r.len(), 2 * 8);
        // Interior samples of the upsampled ramp step by half a coarse pixel, × 2.
        for x in 1..6 {
            assert!((r[x + 1] - r[x] - 1.0).abs() < 1e-6, "{r:?}");
        }
        // Every scale of SDNet reaches the views' size.
        let net = JointNet::new(&JointConfig::preset("sdnet-tiny").unwrap(), &dev);
        let x = Tensor::<4>::full([1, 3, 64, 128], 128.0, &dev);
        let dims: Vec<[usize; 4]> = disparities(&net, x.clone(), x)
            .iter()
            .map(Tensor::dims)
            .collect();
        assert_eq!(dims, vec![[1, 1, 64, 128]; 4]);
    }
}
