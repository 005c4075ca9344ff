//! Training a dehazer on the shared loop: the foggy views in, the clean views as target (both
//! views of every pair are samples), L1 (FFA-Net) or MSE (AOD-Net), PSNR on the batch, and
//! PSNR / SSIM of the held-out foggy left views against their clean originals.
//!
//! Keys besides `crates/train`'s: `network = "aod-net" | "ffa-net"`, `[model]` (`preset` and
//! any FFA-Net field: `groups`, `blocks`, `dim`, `normalize_input`), `[loss] kind = "l1" | "mse"`.
//! FFA-Net's optional perceptual loss needs VGG16 weights and is left out.

use crate::checkpoint::{self, Meta};
use crate::config::{DehazeConfig, PRESETS};
use crate::error::DehazeError;
use crate::inference::Dehazer;
use crate::model::DehazeNet;
use burn::optim::ModuleOptimizer;
use burn::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use train::data::HostBatch;
use train::{Resumed, Run, Start, StepLog, Summary, Task, Terms, TrainError, ValSet, Values};

/// The per-pixel loss.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LossKind {
    /// FFA-Net's.
    L1,
    /// AOD-Net's (Caffe's EuclideanLoss).
    Mse,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
/// The `[loss]` table of a dehazer training config.
pub struct LossConfig {
    /// Default: the network's own (l1 for FFA-Net, mse for AOD-Net).
    pub kind: Option<LossKind>,
}

/// The dehazer's keys of a training config.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DehazeKeys {
    #[serde(default)]
    pub(crate) model: toml::Table,
    #[serde(default)]
    pub(crate) loss: LossConfig,
}

/// The network a `network` key and `[model]` table describe.
pub fn network_choice(network: &str, model: &toml::Table) -> Result<DehazeConfig, DehazeError> {
    let (preset, rest) = train::config::model_preset(network, model)?;
    let base = DehazeConfig::preset(&preset).ok_or_else(|| {
        DehazeError::Config(format!(
            "model.preset = {preset:?} (known: {})",
            PRESETS.join(", ")
        ))
    })?;
    if base.name() != network {
        return Err(DehazeError::Config(format!(
            "model.preset = {preset:?} is not a {network}"
        )));
    }
    let cfg = match base {
        DehazeConfig::AodNet => {
            if let Some(k) = rest.keys().next() {
                return Err(DehazeError::Config(format!(
                    "model.{k}: AOD-Net has no options"
                )));
            }
            DehazeConfig::AodNet
        }
        DehazeConfig::FfaNet(f) => DehazeConfig::FfaNet(train::config::override_fields(&f, rest)?),
    };
    cfg.validate().map_err(DehazeError::InvalidConfig)?;
    Ok(cfg)
}

/// A prepared dehazer training run.
pub struct Trainer {
    pub(crate) run: Run,
    pub(crate) network: DehazeConfig,
    pub(crate) loss: LossKind,
}

impl Trainer {
    /// Checks the config (before any data is loaded); errors name the file.
    pub fn new(config_path: &Path, out: &Path, sets: &[String]) -> Result<Self, DehazeError> {
        let (run, rest) = Run::prepare(config_path, out, sets)?;
        let keys =
            DehazeKeys::deserialize(rest).map_err(|e| TrainError::in_config(config_path, e))?;
        let name = run.cfg.network.clone().unwrap_or_default();
        let network = network_choice(&name, &keys.model)
            .map_err(|e| TrainError::in_config(config_path, e))?;
        let loss = keys.loss.kind.unwrap_or(match network {
            DehazeConfig::AodNet => LossKind::Mse,
            DehazeConfig::FfaNet(_) => LossKind::L1,
        });
        Ok(Trainer { run, network, loss })
    }

    pub(crate) fn run(
        &self,
        start: Start,
        stop_after: Option<usize>,
        on_step: &mut dyn FnMut(&StepLog),
    ) -> Result<Summary, DehazeError> {
        let task = DehazeTask {
            meta: Meta {
                format: checkpoint::FORMAT,
                network: self.network.clone(),
                step: 0,
                seed: self.run.cfg.seed,
                config_sha256: self.run.config_sha256.clone(),
            },
            loss: self.loss,
        };
        Ok(self.run.run(&task, start, stop_after, on_step)?)
    }
}

struct DehazeTask {
    meta: Meta,
    loss: LossKind,
}

fn net_error(e: DehazeError) -> TrainError {
    TrainError::network(e)
}

/// Both views of the batch, 0…1: `[2B, 3, H, W]`.
fn views(hb: &HostBatch, a: &[f32], b: &[f32], dev: &Device) -> Tensor<4> {
    Tensor::cat(vec![hb.images(a, dev), hb.images(b, dev)], 0) / 255.0
}

impl Task for DehazeTask {
    type Model = DehazeNet;

    fn columns(&self) -> Vec<&'static str> {
        vec!["l1", "mse", "psnr"]
    }
    fn val_columns(&self) -> Vec<&'static str> {
        vec!["val_psnr", "val_ssim"]
    }
    fn batch_metric(&self) -> Option<&'static str> {
        Some("psnr")
    }
    fn needs_fog(&self) -> bool {
        true
    }
    fn init(&self, init: Option<&Path>, device: &Device) -> Result<DehazeNet, TrainError> {
        match init {
            None => Ok(DehazeNet::new(&self.meta.network, device)),
            Some(p) => {
                let l = checkpoint::load(p, device).map_err(net_error)?;
                train::init_network(l, &self.meta.network, p)
            }
        }
    }
    fn load(&self, path: &Path, device: &Device) -> Result<Resumed<DehazeNet>, TrainError> {
        Ok(checkpoint::load(path, device).map_err(net_error)?.into())
    }
    fn save(
        &self,
        path: &Path,
        model: DehazeNet,
        step: usize,
        optim: Option<&ModuleOptimizer>,
    ) -> Result<(), TrainError> {
        let meta = Meta {
            step,
            ..self.meta.clone()
        };
        checkpoint::save(path, &meta, &model, optim).map_err(net_error)
    }
    fn step(&self, model: &DehazeNet, hb: &HostBatch, dev: &Device) -> Result<Terms, TrainError> {
        let x = views(hb, &hb.fog_left, &hb.fog_right, dev);
        let y = views(hb, &hb.clean_left, &hb.clean_right, dev);
        let d = model.forward(x) - y;
        let l1 = d.clone().abs().mean();
        let mse = d.square().mean();
        let (l1v, msev): (f32, f32) = (l1.clone().into_scalar(), mse.clone().into_scalar());
        let psnr = 10.0 * (1.0 / f64::from(msev).max(1e-12)).log10();
        Ok(Terms {
            total: match self.loss {
                LossKind::L1 => l1,
                LossKind::Mse => mse,
            },
            values: vec![
                ("l1", Some(l1v)),
                ("mse", Some(msev)),
                ("psnr", Some(psnr as f32)),
            ],
        })
    }
    fn validate(&self, model: DehazeNet, set: &ValSet, dev: &Device) -> Result<Values, TrainError> {
        let d = Dehazer {
            network: model,
            device: dev.clone(),
            path: PathBuf::new(),
        };
        let mut means = metrics::quality::QualityMeans::default();
        for h in &set.items {
            let Some((fl, _)) = &h.fog else { continue };
            let out = d.dehaze(fl).map_err(net_error)?;
            let psnr = metrics::quality::psnr(&out, &h.clean.0).map_err(|e| net_error(e.into()))?;
            let ssim = metrics::quality::ssim(&out, &h.clean.0, Default::default())
                .map_err(|e| net_error(e.into()))?;
            means.add(psnr, ssim);
        }
        let Some((psnr, ssim)) = means.means() else {
            return Err(TrainError::Config(
                "validating a dehazer needs foggy held-out pairs: a [fog] or [validate.fog] table"
                    .into(),
            ));
        };
        Ok(vec![
            ("val_psnr", Some(psnr as f32)),
            ("val_ssim", Some(ssim as f32)),
        ])
    }
    /// Higher PSNR is better.
    fn val_key(&self, val: &Values) -> Option<f32> {
        val.iter()
            .find(|(n, _)| *n == "val_psnr")
            .and_then(|(_, v)| v.map(|p| -p))
    }
}

impl train::Trainer for Trainer {
    fn run_config(&self) -> &Run {
        &self.run
    }
    fn label(&self) -> String {
        self.network.name().to_string()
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
