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
    /// Which scores choose `best.cfd` (default: all of them).
    #[serde(default, skip_serializing_if = "Best::is_all")]
    pub best: Best,
}

/// `[validate] best`: the scores `best.cfd` is chosen on. A network trained on fog only (the
/// joint dehaze-and-match models) is chosen on its foggy pairs: its clean scores say how far it
/// transfers, and averaged in they would pick the step that transfers best.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Best {
    /// Every score the network logs (a stereo network: the mean EPE of clean and foggy pairs).
    #[default]
    All,
    /// The scores of the clean pairs (columns ending in `_clean`).
    Clean,
    /// The scores of the foggy pairs (columns ending in `_fog`).
    Fog,
}

impl Best {
    fn is_all(&self) -> bool {
        *self == Best::All
    }

    /// The column suffix this choice keeps (`None`: every column).
    fn suffix(self) -> Option<&'static str> {
        match self {
            Best::All => None,
            Best::Clean => Some("_clean"),
            Best::Fog => Some("_fog"),
        }
    }

    /// The scores this choice compares.
    pub fn select(self, val: &crate::log::Values) -> crate::log::Values {
        match self.suffix() {
            None => val.clone(),
            Some(s) => val
                .iter()
                .filter(|(n, _)| n.ends_with(s))
                .copied()
                .collect(),
        }
    }

    /// Errs when the network logs no score this choice could compare (a dehazer's PSNR has
    /// neither a clean nor a foggy half).
    pub fn check(self, columns: &[&str], network: &str) -> Result<(), TrainError> {
        match self.suffix() {
            Some(s) if !columns.iter().any(|c| c.ends_with(s)) => Err(TrainError::Config(format!(
                "validate.best = \"{}\": {network}'s validation logs no such scores (it logs {})",
                &s[1..],
                columns.join(", ")
            ))),
            _ => Ok(()),
        }
    }
}

/// Held-out scenes at most (the set is decoded and kept in memory).
pub const MAX_HELD_OUT: usize = 1024;

impl ValidateConfig {
    /// Errs on `every = 0` or more than [`MAX_HELD_OUT`] FlyingShapes scenes.
    pub(crate) fn check(&self) -> Result<(), TrainError> {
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
    /// The sample's id in the validation data.
    pub id: String,
    /// Clean (left, right) pair.
    pub clean: (Image, Image),
    /// Foggy (left, right) pair, pre-rendered or fogged once; `None` for a set without fog.
    pub fog: Option<(Image, Image)>,
    /// Left-view ground-truth disparity in pixels; non-finite where unknown.
    pub gt: DisparityMap,
}

/// The held-out set, decoded and fogged once.
pub struct ValSet {
    /// The held-out samples, in the validation data's order.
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
        let pool = Pool::load(&data, None)?;
        let plan = match cfg.fog.as_ref().or(run_fog) {
            // The fog's seed is the validation data's, so it never follows the training seed.
            Some(s) => Some(s.plan_for(data.seed, pool.camera)?),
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
        if cfg.best == Best::Fog && items.iter().all(|h| h.fog.is_none()) {
            return Err(TrainError::Config(
                "validate.best = \"fog\" but the held-out pairs have no fog: add [fog], validate.fog or validate.data.fog_root".into(),
            ));
        }
        Ok(ValSet {
            items,
            iters: cfg.iters,
        })
    }

    /// Number of held-out samples.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// Whether the set holds no sample.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }
}

/// EPE and bad-3 (%) of one condition over every supervised pixel of the set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Score {
    /// Mean absolute disparity error, in pixels.
    pub epe: f32,
    /// Share of pixels off by more than 3 px, in percent (0–100).
    pub bad3: f32,
}

/// One validation of a stereo network: the clean pairs, and the foggy ones where the set has
/// fog.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Scores {
    /// Score on the clean pairs; `None` if no pixel was supervised.
    pub clean: Option<Score>,
    /// Score on the foggy pairs; `None` if the set has no fog or no supervised pixel.
    pub fog: Option<Score>,
}

impl Scores {
    /// The four `val_{epe,bad3}_{clean,fog}` columns of a stereo network's log.
    pub const COLUMNS: [&'static str; 4] = [
        "val_epe_clean",
        "val_bad3_clean",
        "val_epe_fog",
        "val_bad3_fog",
    ];

    /// The values of [`Scores::COLUMNS`], in order.
    pub fn values(&self) -> crate::log::Values {
        let c = self.clean;
        let f = self.fog;
        vec![
            (Self::COLUMNS[0], c.map(|s| s.epe)),
            (Self::COLUMNS[1], c.map(|s| s.bad3)),
            (Self::COLUMNS[2], f.map(|s| s.epe)),
            (Self::COLUMNS[3], f.map(|s| s.bad3)),
        ]
    }
}

/// What "best" minimises for a stereo network: the mean EPE of the conditions scored (bad-3 is
/// logged, not compared).
pub fn mean_epe(val: &crate::log::Values) -> Option<f32> {
    let v: Vec<f32> = val
        .iter()
        .filter(|(n, _)| n.starts_with("val_epe"))
        .filter_map(|(_, v)| *v)
        .collect();
    (!v.is_empty()).then(|| v.iter().sum::<f32>() / v.len() as f32)
}

/// Supervised pixels: finite ground truth below `max_disp` (the training loss's mask).
fn accumulate(pred: &DisparityMap, gt: &DisparityMap, max_disp: Option<f32>, acc: &mut [f64; 3]) {
    for (p, g) in pred.data.iter().zip(&gt.data) {
        if g.is_finite() && max_disp.is_none_or(|m| *g < m) {
            let e = f64::from((p - g).abs());
            acc[0] += e;
            acc[1] += f64::from(u8::from(e > 3.0));
            acc[2] += 1.0;
        }
    }
}

fn finish(acc: [f64; 3]) -> Option<Score> {
    (acc[2] > 0.0).then(|| Score {
        epe: (acc[0] / acc[2]) as f32,
        bad3: (100.0 * acc[1] / acc[2]) as f32,
    })
}

/// Scores a stereo network on the set: `predict(left, right, clean pair)` gives the left
/// disparity of one input pair (the clean pair is there for teachers that see it).
pub fn stereo_scores<E>(
    set: &ValSet,
    max_disp: Option<f32>,
    mut predict: impl FnMut(&Image, &Image, &(Image, Image)) -> Result<DisparityMap, E>,
) -> Result<Scores, E> {
    let (mut clean, mut fog) = ([0.0f64; 3], [0.0f64; 3]);
    let mut any_fog = false;
    for h in &set.items {
        let p = predict(&h.clean.0, &h.clean.1, &h.clean)?;
        accumulate(&p, &h.gt, max_disp, &mut clean);
        if let Some((fl, fr)) = &h.fog {
            any_fog = true;
            let p = predict(fl, fr, &h.clean)?;
            accumulate(&p, &h.gt, max_disp, &mut fog);
        }
    }
    Ok(Scores {
        clean: finish(clean),
        fog: if any_fog { finish(fog) } else { None },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scores_count_only_supervised_pixels() {
        let gt = DisparityMap::from_vec(4, 1, vec![1.0, 2.0, f32::INFINITY, 300.0]);
        let pred = DisparityMap::from_vec(4, 1, vec![1.5, 6.0, 0.0, 0.0]);
        let mut acc = [0.0; 3];
        accumulate(&pred, &gt, Some(192.0), &mut acc);
        // Two pixels: errors 0.5 and 4 → EPE 2.25, one of two past 3 px.
        let s = finish(acc).unwrap();
        assert_eq!((s.epe, s.bad3), (2.25, 50.0));
        assert_eq!(finish([0.0; 3]), None);
    }

    #[test]
    fn best_compares_only_the_pairs_it_names() {
        let val = Scores {
            clean: Some(Score {
                epe: 30.0,
                bad3: 95.0,
            }),
            fog: Some(Score {
                epe: 4.0,
                bad3: 30.0,
            }),
        }
        .values();
        // Over every pair a step that transfers well to clean pairs wins; on fog, the foggy EPE.
        assert_eq!(mean_epe(&Best::All.select(&val)), Some(17.0));
        assert_eq!(mean_epe(&Best::Fog.select(&val)), Some(4.0));
        assert_eq!(mean_epe(&Best::Clean.select(&val)), Some(30.0));
        let cols = Scores::COLUMNS;
        assert!(Best::Fog.check(&cols, "sdnet").is_ok());
        // A dehazer logs neither half.
        let e = Best::Fog
            .check(&["val_psnr", "val_ssim"], "ffa")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("validate.best = \"fog\"") && e.contains("val_psnr"),
            "{e}"
        );
        assert!(Best::All.check(&["val_psnr"], "ffa").is_ok());
    }

    #[test]
    fn best_reads_from_the_config_and_defaults_to_all() {
        let parse = |t: &str| toml::from_str::<ValidateConfig>(t);
        let data = "[data]\ncount = 2\nseed = 1\n";
        let cfg = parse(&format!("every = 5\nbest = \"fog\"\n{data}")).unwrap();
        assert_eq!(cfg.best, Best::Fog);
        let cfg = parse(&format!("every = 5\n{data}")).unwrap();
        assert_eq!(cfg.best, Best::All);
        assert!(parse(&format!("every = 5\nbest = \"foggy\"\n{data}")).is_err());
    }
}
