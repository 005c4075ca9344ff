//! `[optim]`: AdamW's settings, the learning-rate schedules (the paper's step decay, RAFT-Stereo's
//! one-cycle, FFA-Net's cosine, constant) and global-norm gradient clipping.

use crate::error::TrainError;
use burn::module::{Module, ModuleVisitor, Param};
use burn::optim::GradientsParams;
use burn::prelude::*;
use serde::{Deserialize, Serialize};

/// How the learning rate moves over a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Schedule {
    /// Multiply by `decay` every `decay_every` steps (the paper).
    #[default]
    Step,
    /// PyTorch's OneCycleLR with linear annealing over steps + 100 (RAFT-Stereo).
    OneCycle,
    /// `0.5·(1 + cos(π·t/T))·lr` (FFA-Net).
    Cosine,
    /// `lr` throughout.
    Constant,
}

/// `[optim]`: AdamW's settings, the learning-rate schedule and clipping.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OptimConfig {
    /// Base learning rate: the start of `step` and `cosine`, the peak of `one-cycle` (default
    /// 4e-4).
    #[serde(default = "default_lr")]
    pub lr: f64,
    /// AdamW's decoupled weight decay (default 1e-5).
    #[serde(default = "default_wd")]
    pub weight_decay: f64,
    /// AdamW's ε (default 1e-8).
    #[serde(default = "default_eps")]
    pub epsilon: f64,
    /// How `lr` moves over the run (default `step`).
    #[serde(default)]
    pub schedule: Schedule,
    /// `step`: steps between decays (default: half the run).
    pub decay_every: Option<usize>,
    /// `step`: factor applied at each decay (default 0.5).
    #[serde(default = "default_decay")]
    pub decay: f64,
    /// `one-cycle`: fraction of the steps (plus 100) spent warming up (default 0.01).
    #[serde(default = "default_pct")]
    pub pct_start: f64,
    /// Global gradient-norm clip (RAFT-Stereo: 1.0); 0 disables.
    #[serde(default = "default_clip")]
    pub clip: f64,
}

fn default_lr() -> f64 {
    4e-4
}
fn default_wd() -> f64 {
    1e-5
}
fn default_eps() -> f64 {
    1e-8
}
fn default_decay() -> f64 {
    0.5
}
fn default_pct() -> f64 {
    0.01
}
fn default_clip() -> f64 {
    1.0
}

impl Default for OptimConfig {
    fn default() -> Self {
        toml::from_str("").expect("defaults parse")
    }
}

impl OptimConfig {
    /// Learning rate of step `step` (0-based) of `total`.
    pub fn lr_at(&self, step: usize, total: usize) -> f64 {
        match self.schedule {
            Schedule::Step => {
                let every = self.decay_every.unwrap_or((total / 2).max(1));
                self.lr * self.decay.powi((step / every.max(1)) as i32)
            }
            Schedule::OneCycle => {
                // PyTorch OneCycleLR, linear annealing, over total + 100 steps as RAFT-Stereo
                // sets it: from lr/25 up to lr at pct_start, then down to lr/25/1e4.
                let n = (total + 100) as f64;
                let (lo, hi) = (self.lr / 25.0, self.lr);
                let end = lo / 1e4;
                let up = self.pct_start * n - 1.0;
                let s = step as f64;
                if s <= up {
                    lo + (hi - lo) * (s / up.max(1e-9))
                } else {
                    hi + (end - hi) * ((s - up) / (n - 1.0 - up))
                }
            }
            Schedule::Cosine => {
                let t = step as f64 / total.max(1) as f64;
                0.5 * (1.0 + (std::f64::consts::PI * t).cos()) * self.lr
            }
            Schedule::Constant => self.lr,
        }
    }

    /// Errs unless `lr` is positive and finite.
    pub(crate) fn check(&self) -> Result<(), TrainError> {
        if !(self.lr > 0.0 && self.lr.is_finite()) {
            return Err(TrainError::Config("optim.lr must be positive".into()));
        }
        Ok(())
    }
}

struct SqNorm<'a> {
    grads: &'a GradientsParams,
    total: Option<Tensor<1>>,
}

impl ModuleVisitor for SqNorm<'_> {
    fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
        if let Some(g) = self.grads.get::<D>(p.id) {
            let s = g.square().sum();
            self.total = Some(match self.total.take() {
                Some(t) => t + s,
                None => s,
            });
        }
    }
}

struct Scale<'a> {
    grads: &'a mut GradientsParams,
    factor: f64,
}

impl ModuleVisitor for Scale<'_> {
    fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
        if let Some(g) = self.grads.remove::<D>(p.id) {
            self.grads.register(p.id, g.mul_scalar(self.factor));
        }
    }
}

/// Scales all gradients so their joint L2 norm is at most `max` (torch's clip_grad_norm_).
/// Returns the norm before clipping.
pub fn clip_global_norm<M: Module>(model: &M, grads: &mut GradientsParams, max: f64) -> f64 {
    let mut v = SqNorm { grads, total: None };
    model.visit(&mut v);
    let norm = v
        .total
        .map_or(0.0, |t| f64::from(t.into_scalar::<f32>()).sqrt());
    if max > 0.0 && norm > max {
        model.visit(&mut Scale {
            grads,
            factor: max / (norm + 1e-6),
        });
    }
    norm
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedules_follow_their_formulas() {
        let c = |schedule| OptimConfig {
            schedule,
            lr: 1.0,
            decay_every: Some(10),
            ..Default::default()
        };
        assert_eq!(c(Schedule::Step).lr_at(25, 100), 0.25);
        assert_eq!(c(Schedule::Constant).lr_at(99, 100), 1.0);
        assert!((c(Schedule::Cosine).lr_at(50, 100) - 0.5).abs() < 1e-12);
        assert_eq!(c(Schedule::Cosine).lr_at(0, 100), 1.0);
        // One-cycle over 200 + 100 steps, warm-up to step 2 (0.01 · 300 − 1).
        let o = c(Schedule::OneCycle);
        assert!((o.lr_at(0, 200) - 0.04).abs() < 1e-12);
        assert!((o.lr_at(2, 200) - 1.0).abs() < 1e-12);
        let bad: Result<OptimConfig, _> = toml::from_str("schedule = \"warm\"");
        assert!(bad.unwrap_err().to_string().contains("warm"));
    }
}
