//! CFDNet on the shared loop: one [`Task`] for the teacher and every student variant. A batch
//! becomes the four views and the ground truth, the stage's losses are computed (the frozen
//! teacher's fused features entering the student's graph as constants), and `.cfd` checkpoints
//! and EPE / bad-3 validation are CFDNet's own.

use crate::checkpoint::{self, Meta, Network};
use crate::error::CfdError;
use crate::student::{LossTerms, LossWeights, Stage, Target, student_losses, teacher_loss};
use crate::teacher::{Quad, Teacher};
use ::train::data::HostBatch;
use ::train::{Resumed, Task, Terms, TrainError, ValSet, Values};
use burn::optim::ModuleOptimizer;
use burn::prelude::*;
use std::path::Path;

/// The stage being trained and what its losses need.
pub(crate) struct CfdTask {
    /// Written into every checkpoint (its `step` set at save).
    pub meta: Meta,
    pub stage: Stage,
    pub weights: LossWeights,
    /// GRU iterations while training.
    pub iters: usize,
    /// Ground truth at or above this is not supervised.
    pub max_disp: Option<f32>,
    /// The frozen teacher, for the distilling variants, on `device` (no autodiff).
    pub teacher: Option<Teacher>,
    pub device: Device,
}

const COLUMNS: [&str; 5] = ["disp_clean", "disp_fog", "dist", "cont", "epe"];

fn quad(hb: &HostBatch, dev: &Device) -> Quad {
    Quad {
        clean_left: hb.images(&hb.clean_left, dev),
        clean_right: hb.images(&hb.clean_right, dev),
        fog_left: hb.images(&hb.fog_left, dev),
        fog_right: hb.images(&hb.fog_right, dev),
    }
}

fn target(hb: &HostBatch, dev: &Device) -> Target {
    let (disp, valid) = hb.disparity(dev);
    Target { disp, valid }
}

fn scalar(t: &Tensor<1>) -> f32 {
    t.clone().into_scalar()
}

/// A network error as the shared training loop reports it.
fn net_error(e: CfdError) -> TrainError {
    TrainError::network(e)
}

fn kind_error(path: Option<&Path>, want: &str) -> TrainError {
    match path {
        Some(p) => TrainError::Checkpoint {
            path: p.to_path_buf(),
            reason: format!("does not hold a {want}"),
        },
        None => TrainError::Config(format!("this stage trains a {want}")),
    }
}

impl CfdTask {
    fn want(&self) -> &'static str {
        match self.stage {
            Stage::Teacher => "teacher",
            Stage::Student(_) => "student",
        }
    }

    /// `net` if it is of the stage's kind.
    fn check_kind(&self, net: Network, path: Option<&Path>) -> Result<Network, TrainError> {
        match (&net, self.stage) {
            (Network::Teacher(_), Stage::Teacher) | (Network::Student(_), Stage::Student(_)) => {
                Ok(net)
            }
            _ => Err(kind_error(path, self.want())),
        }
    }
}

impl Task for CfdTask {
    type Model = Network;

    fn columns(&self) -> Vec<&'static str> {
        COLUMNS.to_vec()
    }
    fn val_columns(&self) -> Vec<&'static str> {
        ::train::Scores::COLUMNS.to_vec()
    }
    fn batch_metric(&self) -> Option<&'static str> {
        Some("epe")
    }
    fn needs_fog(&self) -> bool {
        match self.stage {
            Stage::Teacher => true,
            Stage::Student(v) => v.fog || v.dist || v.cont,
        }
    }
    fn gt_limit(&self) -> Option<f32> {
        self.max_disp
    }
    /// L_disp is a mean over the supervised pixels, so a part weighs its pixels; L_dist and
    /// L_cont are means over samples, so a stage with them weighs samples (exact when the
    /// parts' pixel counts are in proportion, as on fully supervised crops).
    fn share(&self, part: &HostBatch) -> f64 {
        match self.stage {
            Stage::Student(v) if v.dist || v.cont => part.batch as f64,
            _ => part.valid.iter().filter(|&&v| v > 0.0).count() as f64,
        }
    }
    fn init(&self, init: Option<&Path>, device: &Device) -> Result<Network, TrainError> {
        let net = Network::init(&self.meta, device);
        let net = match init {
            Some(p) => crate::inference::init_from(net, p, device).map_err(net_error)?,
            None => net,
        };
        self.check_kind(net, None)
    }
    fn load(&self, path: &Path, device: &Device) -> Result<Resumed<Network>, TrainError> {
        let l = checkpoint::load(path, device).map_err(net_error)?;
        Ok(Resumed {
            model: self.check_kind(l.network, Some(path))?,
            optimizer: l.optimizer,
            step: l.meta.step,
            config_sha256: l.meta.config_sha256,
        })
    }
    fn save(
        &self,
        path: &Path,
        model: Network,
        step: usize,
        optim: Option<&ModuleOptimizer>,
    ) -> Result<(), TrainError> {
        let meta = Meta {
            step,
            ..self.meta.clone()
        };
        checkpoint::save(path, &meta, model, optim).map_err(net_error)
    }
    fn step(&self, model: &Network, hb: &HostBatch, dev: &Device) -> Result<Terms, TrainError> {
        let q = quad(hb, dev);
        let tgt = target(hb, dev);
        let t: LossTerms = match (model, self.stage) {
            (Network::Teacher(m), Stage::Teacher) => {
                teacher_loss(m, &q, &tgt, &self.weights, self.iters)
            }
            (Network::Student(m), Stage::Student(variant)) => {
                let fused = self.teacher.as_ref().map(|t| {
                    let tf = t.fused_features(&quad(hb, &self.device));
                    Tensor::from_data(tf.into_data(), dev)
                });
                student_losses(m, &q, &tgt, variant, fused, &self.weights, self.iters)
            }
            _ => return Err(kind_error(None, self.want())),
        };
        let values = vec![
            (COLUMNS[0], t.disp_clean.as_ref().map(scalar)),
            (COLUMNS[1], t.disp_fog.as_ref().map(scalar)),
            (COLUMNS[2], t.dist.as_ref().map(scalar)),
            (COLUMNS[3], t.cont.as_ref().map(scalar)),
            (COLUMNS[4], Some(hb.epe(t.last.detach()))),
        ];
        Ok(Terms {
            total: t.total,
            values,
        })
    }
    fn validate(&self, model: Network, set: &ValSet, dev: &Device) -> Result<Values, TrainError> {
        let s = crate::validate::score(model, set, self.meta.network.iters, self.max_disp, dev)
            .map_err(net_error)?;
        Ok(s.values())
    }
    fn val_key(&self, val: &Values) -> Option<f32> {
        ::train::validate::mean_epe(val)
    }
}
