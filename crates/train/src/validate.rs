//! Validation during training (`[validate]`): every `every` steps the network in training is
//! scored on a fixed held-out set (clean pairs and their foggy versions, ground truth), and its
//! scores go into `log.csv`, so under-training and over-fitting show while the run goes on. What
//! a score is (EPE and bad-3, PSNR and SSIM) is the network's business.
//!
//! The held-out pairs and their fog are drawn once from the validation data's own seed, never
//! from the training step, so every validation of a run (and of a resumed run) sees the same
//! pixels.

use crate::data::{DataConfig, Pool};
use crate::error::TrainError;
use fogsynth::FogSpec;
use serde::{Deserialize, Serialize};
use stereo_io::{DisparityMap, Image};

/// `[validate]`: how often and on what.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ValidateConfig {
    /// Steps between validations (and after the last step).
    pub every: usize,
    /// The held-out pairs, as `[data]` describes training pairs. Required: a default could
    /// silently coincide with the training scenes.
    pub data: DataConfig,
    /// Fog of the foggy half (default: the run's `[fog]`; neither: clean pairs only).
    pub fog: Option<FogSpec>,
    /// Refinement iterations, for networks that iterate (default: the network's).
    pub iters: Option<usize>,
}

/// Held-out scenes at most (the set is decoded and kept in memory).
pub const MAX_HELD_OUT: usize = 1024;

impl ValidateConfig {
    pub fn check(&self) -> Result<(), TrainError> {
        if self.every == 0 {
            return Err(TrainError::Config(
                "validate.every must be at least 1".into(),
            ));
        }
        if self.data.source == "flyingshapes" && self.data.count > MAX_HELD_OUT {
            return Err(TrainError::Config(format!(
                "validate.data.count = {}: at most {MAX_HELD_OUT} held-out scenes",
                self.data.count
            )));
        }
        Ok(())
    }
}

/// One held-out sample.
pub struct Held {
    pub id: String,
    pub clean: (Image, Image),
    pub fog: Option<(Image, Image)>,
    pub gt: DisparityMap,
}

/// The held-out set, decoded and fogged once.
pub struct ValSet {
    pub items: Vec<Held>,
    /// `[validate] iters`.
    pub iters: Option<usize>,
}

impl ValSet {
    /// Loads the held-out pairs and renders their fog (`run_fog` is the run's `[fog]`).
    pub fn build(
        cfg: &ValidateConfig,
        data: DataConfig,
        run_fog: Option<&FogSpec>,
    ) -> Result<Self, TrainError> {
        cfg.check()?;
        let pool = Pool::load(&data)?;
        let plan = match cfg.fog.as_ref().or(run_fog) {
            // The fog's seed is the validation data's, so it never follows the training seed.
            Some(s) => Some(s.plan(data.seed)?),
            None => None,
        };
        let mut items = Vec::with_capacity(pool.items.len());
        for it in pool.items {
            let fog = match (&it.fog, &plan) {
                (Some(f), _) => Some(f.clone()),
                (None, Some(p)) => {
                    let f = p.fog(
                        &format!("validate/{}", it.id),
                        &it.clean.0,
                        &it.clean.1,
                        &it.disp_left,
                        it.disp_right.as_ref(),
                        it.calib.clone(),
                    )?;
                    Some((f.left, f.right))
                }
                (None, None) => None,
            };
            if !it.disp_left.data.iter().any(|v| v.is_finite()) {
                return Err(TrainError::Data(format!(
                    "validation sample {} has no valid ground-truth pixel",
                    it.id
                )));
            }
            items.push(Held {
                id: it.id,
                clean: it.clean,
                fog,
                gt: it.disp_left,
            });
        }
        Ok(ValSet {
            items,
            iters: cfg.iters,
        })
    }

    pub fn len(&self) -> usize {
        self.items.len()
    }

    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }
}
