//! Training a joint network on the shared loop: the foggy pair in; the disparity, the left
//! transmission and the airlight the fog was rendered with, and the clean left view (for the
//! re-hazing term) as targets; validation by EPE and bad-3 on the held-out clean and foggy
//! pairs.
//!
//! Keys besides `crates/train`'s: `network = "sdnet" | "ssmdnet" | "foggystereo"`, `[model]`
//! (`preset` and any field of [`SdNetConfig`](crate::SdNetConfig) or
//! [`FoggyStereoConfig`](crate::FoggyStereoConfig)), `[loss]` ([`LossConfig`], or FoggyStereo's
//! [`FoggyLossConfig`]). The transmission and airlight targets (and FoggyStereo's clean view)
//! exist only for fog rendered on the fly, so a `[fog]` table is required.
//! Colour jitter is applied after the fog and bends `I = J·t + A·(1 − t)`: the shipped configs
//! leave it off.

use crate::checkpoint::{self, Meta};
use crate::config::{JointConfig, PRESETS};
use crate::error::JointError;
use crate::foggystereo::loss::{FoggyLossConfig, FoggyTargets};
use crate::inference::JointMatcher;
use crate::loss::{LossConfig, Targets, loss};
use crate::model::JointNet;
use burn::optim::ModuleOptimizer;
use burn::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;
use train::config::override_fields;
use train::data::HostBatch;
use train::{
    Resumed, Run, RunConfig, Scores, Start, StepLog, Summary, Task, Terms, TrainError, ValSet,
    Values,
};

/// A joint network's keys of a training config.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct JointKeys {
    #[serde(default)]
    pub model: toml::Table,
    /// [`LossConfig`] or [`FoggyLossConfig`], by the network.
    #[serde(default)]
    pub loss: toml::Table,
}

/// The loss of one network's training.
#[derive(Clone, Debug, PartialEq)]
pub enum Losses {
    /// SDNet's and SSMDNet's.
    Sdnet(LossConfig),
    /// FoggyStereo's.
    Foggystereo(FoggyLossConfig),
}

impl Losses {
    /// The `[loss]` table for `network`; unknown keys are errors.
    pub fn parse(network: &JointConfig, table: toml::Table) -> Result<Self, JointError> {
        let e = JointError::LossKeys;
        Ok(match network {
            JointConfig::Foggystereo(_) => Losses::Foggystereo(table.try_into().map_err(e)?),
            _ => Losses::Sdnet(table.try_into().map_err(e)?),
        })
    }

    /// Ground truth at or above this is not supervised.
    pub fn max_disp(&self) -> f32 {
        match self {
            Losses::Sdnet(c) => c.max_disp,
            Losses::Foggystereo(c) => c.max_disp,
        }
    }
}

/// The network a `network` key and `[model]` table describe.
pub fn network_choice(network: &str, model: &toml::Table) -> Result<JointConfig, JointError> {
    let (preset, rest) = train::config::model_preset(network, model)?;
    let base = JointConfig::preset(&preset).ok_or_else(|| {
        JointError::Config(format!(
            "model.preset = {preset:?} (known: {})",
            PRESETS.join(", ")
        ))
    })?;
    if base.name() != network {
        return Err(JointError::Config(format!(
            "model.preset = {preset:?} is not a {network}"
        )));
    }
    let cfg = match &base {
        JointConfig::Sdnet(c) => JointConfig::Sdnet(override_fields(c, rest)?),
        JointConfig::Ssmdnet(c) => JointConfig::Ssmdnet(override_fields(c, rest)?),
        JointConfig::Foggystereo(c) => JointConfig::Foggystereo(override_fields(c, rest)?),
    };
    cfg.validate().map_err(JointError::InvalidConfig)?;
    Ok(cfg)
}

/// A training batch of a joint network: the foggy pair and everything the losses compare with.
#[derive(Clone, Debug)]
pub struct JointBatch {
    /// `[B, 3, H, W]` foggy left view, 0…1.
    pub left: Tensor<4>,
    /// `[B, 3, H, W]` foggy right view, 0…1.
    pub right: Tensor<4>,
    /// `[B, 3, H, W]` clean left view, 0…1: re-hazed and compared with `left` (SDNet, SSMDNet);
    /// the render terms' target (FoggyStereo).
    pub clean: Tensor<4>,
    /// `[B, 1, H, W]` left disparity, pixels.
    pub disp: Tensor<4>,
    /// `[B, 1, H, W]` 1 where `disp` is supervised, else 0.
    pub valid: Tensor<4>,
    /// `[B, 1, H, W]` left transmission of the rendered fog, 0…1.
    pub transmission: Tensor<4>,
    /// `[B, 3]` RGB airlight of the rendered fog, 0…1.
    pub airlight: Tensor<2>,
}

/// A batch's loss: its total, the named terms as the log's columns, and the full-resolution
/// disparity.
pub type BatchLoss = (Tensor<1>, Vec<(&'static str, Option<f32>)>, Tensor<4>);

/// The loss of `model` on `b`; [`JointError::LossOfAnotherNetwork`] when `losses` is of another
/// network.
pub fn batch_loss(
    model: &JointNet,
    losses: &Losses,
    b: JointBatch,
) -> Result<BatchLoss, JointError> {
    let scalar = |t: &Tensor<1>| Some(t.clone().into_scalar());
    match (losses, model) {
        (Losses::Foggystereo(cfg), JointNet::Foggystereo(net)) => {
            let out = net.forward(b.left.clone(), b.right);
            let targets = FoggyTargets {
                disp: b.disp,
                valid: b.valid,
                clean: b.clean,
                foggy: b.left,
                airlight: b.airlight,
            };
            let l = crate::foggystereo::loss::loss(&out, &targets, cfg, net.max_optical_depth);
            let values = vec![
                ("disp", scalar(&l.disparity)),
                ("render", scalar(&l.render)),
                ("render_grey", scalar(&l.render_grey)),
                ("air", scalar(&l.airlight)),
            ];
            Ok((l.total, values, out.disparity))
        }
        (Losses::Sdnet(cfg), JointNet::Sdnet(_) | JointNet::Ssmdnet(_)) => {
            let out = model.forward(b.left.clone(), b.right);
            let targets = Targets {
                disp: b.disp,
                valid: b.valid,
                transmission: b.transmission,
                airlight: b.airlight,
                clean: b.clean,
                foggy: b.left,
            };
            let l = loss(&out, &targets, cfg);
            let values = vec![
                ("disp", scalar(&l.disparity)),
                ("trans", scalar(&l.transmission)),
                ("air", scalar(&l.airlight)),
                ("rehaze", scalar(&l.rehaze)),
            ];
            let last = out
                .disparities
                .last()
                .cloned()
                .ok_or(JointError::NoDisparity)?;
            Ok((l.total, values, last))
        }
        _ => Err(JointError::LossOfAnotherNetwork),
    }
}

/// A prepared joint-network training run.
pub struct Trainer {
    pub(crate) run: Run,
    pub(crate) network: JointConfig,
    pub(crate) loss: Losses,
}

impl Trainer {
    /// Checks the config (before any data is loaded); errors name the file.
    pub fn new(config_path: &Path, out: &Path, sets: &[String]) -> Result<Self, JointError> {
        let (run, rest) = Run::prepare(config_path, out, sets)?;
        let in_file = |e: JointError| JointError::Train(TrainError::in_config(config_path, e));
        let keys =
            JointKeys::deserialize(rest).map_err(|e| TrainError::in_config(config_path, e))?;
        let name = run.cfg.network.clone().unwrap_or_default();
        let network = network_choice(&name, &keys.model)
            .map_err(|e| TrainError::in_config(config_path, e))?;
        check_run(&run.cfg, &network).map_err(in_file)?;
        let loss = Losses::parse(&network, keys.loss).map_err(in_file)?;
        Ok(Trainer { run, network, loss })
    }

    /// Trains, fresh or resumed as `start` says; `stop_after` ends it after that many steps of
    /// this call (without exporting the weights), and `on_step` sees every step's log.
    pub fn run(
        &self,
        start: Start,
        stop_after: Option<usize>,
        on_step: &mut dyn FnMut(&StepLog),
    ) -> Result<Summary, JointError> {
        let task = JointTask {
            meta: Meta {
                format: checkpoint::FORMAT,
                network: self.network.clone(),
                step: 0,
                seed: self.run.cfg.seed,
                config_sha256: self.run.config_sha256.clone(),
            },
            loss: self.loss.clone(),
        };
        Ok(self.run.run(&task, start, stop_after, on_step)?)
    }
}

/// Crops that the network's strides divide, and fog it can learn transmission from.
fn check_run(cfg: &RunConfig, network: &JointConfig) -> Result<(), JointError> {
    let m = network.multiple();
    let [h, w] = cfg.augment.crop;
    if h % m != 0 || w % m != 0 {
        return Err(JointError::Crop {
            crop: [h, w],
            network: network.name(),
            multiple: m,
        });
    }
    if cfg.fog.is_none() {
        return Err(JointError::NeedsFog {
            network: network.name(),
        });
    }
    Ok(())
}

struct JointTask {
    meta: Meta,
    loss: Losses,
}

fn net_error(e: JointError) -> TrainError {
    TrainError::network(e)
}

impl Task for JointTask {
    type Model = JointNet;

    fn columns(&self) -> Vec<&'static str> {
        match self.loss {
            Losses::Sdnet(_) => vec!["disp", "trans", "air", "rehaze", "epe"],
            Losses::Foggystereo(_) => vec!["disp", "render", "render_grey", "air", "epe"],
        }
    }
    fn val_columns(&self) -> Vec<&'static str> {
        Scores::COLUMNS.to_vec()
    }
    fn batch_metric(&self) -> Option<&'static str> {
        Some("epe")
    }
    fn needs_fog(&self) -> bool {
        true
    }
    fn gt_limit(&self) -> Option<f32> {
        Some(self.loss.max_disp())
    }
    fn init(&self, init: Option<&Path>, device: &Device) -> Result<JointNet, TrainError> {
        match init {
            None => Ok(JointNet::new(&self.meta.network, device)),
            Some(p) => {
                let l = checkpoint::load(p, device).map_err(net_error)?;
                train::init_network(l, &self.meta.network, p)
            }
        }
    }
    fn load(&self, path: &Path, device: &Device) -> Result<Resumed<JointNet>, TrainError> {
        Ok(checkpoint::load(path, device).map_err(net_error)?.into())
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
        checkpoint::save(path, &meta, &model, optim).map_err(net_error)
    }
    fn step(&self, model: &JointNet, hb: &HostBatch, dev: &Device) -> Result<Terms, TrainError> {
        let (transmission, airlight) = hb.fog_truth(dev).ok_or_else(|| {
            TrainError::Config(format!(
                "{}: a batch without rendered fog (pre-fogged data has no transmission); use a [fog] table",
                self.meta.network.name()
            ))
        })?;
        let (disp, valid) = hb.disparity(dev);
        let batch = JointBatch {
            left: hb.images(&hb.fog_left, dev) / 255.0,
            right: hb.images(&hb.fog_right, dev) / 255.0,
            clean: hb.images(&hb.clean_left, dev) / 255.0,
            disp,
            valid,
            transmission,
            airlight,
        };
        let (total, mut values, last) = batch_loss(model, &self.loss, batch).map_err(|e| {
            net_error(JointError::Step {
                network: self.meta.network.name(),
                source: Box::new(e),
            })
        })?;
        values.push(("epe", Some(hb.epe(last.detach()))));
        Ok(Terms { values, total })
    }
    fn validate(&self, model: JointNet, set: &ValSet, dev: &Device) -> Result<Values, TrainError> {
        let m = JointMatcher::from_network(model, self.meta.network.clone(), dev);
        let s = train::stereo_scores(set, Some(self.loss.max_disp()), |l, r, _| {
            m.estimate(l, r).map(|e| e.disparity)
        })
        .map_err(net_error)?;
        Ok(s.values())
    }
    fn val_key(&self, val: &Values) -> Option<f32> {
        train::validate::mean_epe(val)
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
