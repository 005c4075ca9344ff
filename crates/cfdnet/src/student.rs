//! The student (paper §III-D) and the seven training regimes of the ablation (Table I): one
//! network for either domain; trained on clean and/or foggy pairs, optionally distilled from the
//! teacher's fused features and regularised by the triplet contrast.

use crate::loss::{SequenceWeights, distillation_loss, sequence_loss, triplet_loss};
use crate::model::{RaftStereo, normalize};
use crate::teacher::{Quad, Teacher};
use burn::prelude::*;

/// Which losses a student trains with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Variant {
    /// L_disp on the clean pair.
    pub clean: bool,
    /// L_disp on the foggy pair.
    pub fog: bool,
    /// λ1·L_dist against the teacher.
    pub dist: bool,
    /// λ2·L_cont.
    pub cont: bool,
}

/// What a training run trains.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// The fusion teacher, trained on clean and foggy pairs together.
    Teacher,
    /// A student with the losses its variant selects.
    Student(Variant),
}

/// The rows of the paper's Table I, in its order.
pub const STAGES: [&str; 7] = [
    "student-c",
    "student-f",
    "student-mix",
    "teacher",
    "student-dist",
    "student-cont",
    "student-dist-cont",
];

impl Stage {
    /// The stage a [`STAGES`] name means; `None` for any other name (`raft-stereo` is a
    /// student-c that the training config tells apart).
    pub fn parse(name: &str) -> Option<Self> {
        let v = |clean, fog, dist, cont| {
            Stage::Student(Variant {
                clean,
                fog,
                dist,
                cont,
            })
        };
        Some(match name {
            "teacher" => Stage::Teacher,
            "student-c" => v(true, false, false, false),
            "student-f" => v(false, true, false, false),
            "student-mix" => v(true, true, false, false),
            "student-dist" => v(true, true, true, false),
            "student-cont" => v(true, true, false, true),
            "student-dist-cont" => v(true, true, true, true),
            _ => return None,
        })
    }

    pub(crate) fn needs_teacher(&self) -> bool {
        matches!(self, Stage::Student(v) if v.dist)
    }
}

/// The weights of the loss terms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LossWeights {
    pub(crate) sequence: SequenceWeights,
    pub(crate) lambda_dist: f64,
    pub(crate) lambda_cont: f64,
    pub(crate) margin: f64,
}

impl Default for LossWeights {
    fn default() -> Self {
        LossWeights {
            sequence: SequenceWeights::default(),
            lambda_dist: 0.1,
            lambda_cont: 0.1,
            margin: 1.0,
        }
    }
}

/// Ground truth of a batch: disparity `[B, 1, H, W]` (0 where invalid) and its validity mask.
#[derive(Clone, Debug)]
pub struct Target {
    /// In pixels, of the left view.
    pub disp: Tensor<4>,
    /// 1 where supervised; 0 where the ground truth is missing or at or above `max_disp` (when
    /// set).
    pub valid: Tensor<4>,
}

/// Every loss term of one step (absent terms are `None`) and their weighted sum.
pub struct LossTerms {
    /// The sequence loss on the clean pair, for variants with `clean`.
    pub disp_clean: Option<Tensor<1>>,
    /// The sequence loss on the foggy pair, for variants with `fog`.
    pub disp_fog: Option<Tensor<1>>,
    /// L_dist before λ1: the clean and the foggy features each against the teacher's, summed.
    pub dist: Option<Tensor<1>>,
    /// L_cont before λ2.
    pub cont: Option<Tensor<1>>,
    /// What is back-propagated, `[1]`; zero when no term applies.
    pub total: Tensor<1>,
    /// The last iteration's full-resolution disparity of each trained domain, `[B', 1, H, W]`.
    pub last: Tensor<4>,
}

fn add(total: Option<Tensor<1>>, t: Tensor<1>) -> Option<Tensor<1>> {
    Some(match total {
        Some(s) => s + t,
        None => t,
    })
}

/// The student's losses on one batch. `teacher_fused` is the frozen teacher's F̃_fusion for the
/// same batch (left views then right), required when the variant distils.
pub fn student_losses(
    net: &RaftStereo,
    q: &Quad,
    target: &Target,
    variant: Variant,
    teacher_fused: Option<Tensor<4>>,
    weights: &LossWeights,
    iters: usize,
) -> LossTerms {
    let b = q.clean_left.dims()[0];
    let needs_both = variant.dist || variant.cont || (variant.clean && variant.fog);
    // Views in the order [clean L, clean R, fog L, fog R], only the domains in use.
    let (mut views, mut lefts) = (vec![], vec![]);
    let (use_clean, use_fog) = (variant.clean || needs_both, variant.fog || needs_both);
    if use_clean {
        views.extend([
            normalize(q.clean_left.clone()),
            normalize(q.clean_right.clone()),
        ]);
        lefts.push(normalize(q.clean_left.clone()));
    }
    if use_fog {
        views.extend([
            normalize(q.fog_left.clone()),
            normalize(q.fog_right.clone()),
        ]);
        lefts.push(normalize(q.fog_left.clone()));
    }
    let domains = lefts.len();
    let feats = net.features(Tensor::cat(views, 0));
    // Per domain d: left at 2d·B, right at (2d+1)·B.
    let side = |t: &Tensor<4>, d: usize, right: bool| {
        t.clone().narrow(0, (2 * d + usize::from(right)) * b, b)
    };
    let f1 = Tensor::cat(
        (0..domains)
            .map(|d| side(&feats.converted, d, false))
            .collect(),
        0,
    );
    let f2 = Tensor::cat(
        (0..domains)
            .map(|d| side(&feats.converted, d, true))
            .collect(),
        0,
    );
    let ctx = net.context(Tensor::cat(lefts, 0));
    let refined = net.refine(f1, f2, ctx, iters, false);

    let mut total = None;
    let mut terms = LossTerms {
        disp_clean: None,
        disp_fog: None,
        dist: None,
        cont: None,
        total: Tensor::zeros([1], &q.clean_left.device()),
        last: refined
            .disparities
            .last()
            .cloned()
            .unwrap_or_else(|| Tensor::zeros([1, 1, 1, 1], &q.clean_left.device())),
    };
    let domain_loss = |d: usize| {
        let preds: Vec<Tensor<4>> = refined
            .disparities
            .iter()
            .map(|p| p.clone().narrow(0, d * b, b))
            .collect();
        sequence_loss(&preds, &target.disp, &target.valid, weights.sequence)
    };
    let fog_domain = usize::from(use_clean);
    if variant.clean {
        let l = domain_loss(0);
        total = add(total, l.clone());
        terms.disp_clean = Some(l);
    }
    if variant.fog {
        let l = domain_loss(fog_domain);
        total = add(total, l.clone());
        terms.disp_fog = Some(l);
    }
    let both = |t: &Tensor<4>, d: usize| Tensor::cat(vec![side(t, d, false), side(t, d, true)], 0);
    if variant.dist
        && let Some(tf) = teacher_fused
    {
        let l = distillation_loss(&tf, &both(&feats.converted, 0))
            + distillation_loss(&tf, &both(&feats.converted, fog_domain));
        total = add(total, l.clone().mul_scalar(weights.lambda_dist));
        terms.dist = Some(l);
    }
    if variant.cont {
        let l = triplet_loss(
            both(&feats.converted, fog_domain),
            both(&feats.converted, 0),
            both(&feats.raw, fog_domain),
            weights.margin,
        );
        total = add(total, l.clone().mul_scalar(weights.lambda_cont));
        terms.cont = Some(l);
    }
    if let Some(t) = total {
        terms.total = t;
    }
    terms
}

/// The teacher's loss: the sequence loss of its fused-feature disparities.
pub fn teacher_loss(
    teacher: &Teacher,
    q: &Quad,
    target: &Target,
    weights: &LossWeights,
    iters: usize,
) -> LossTerms {
    let out = teacher.forward(q, iters, false);
    let l = sequence_loss(
        &out.refined.disparities,
        &target.disp,
        &target.valid,
        weights.sequence,
    );
    let last = out.refined.disparities.last().cloned();
    LossTerms {
        disp_clean: None,
        disp_fog: None,
        dist: None,
        cont: None,
        total: l,
        last: last.unwrap_or_else(|| Tensor::zeros([1, 1, 1, 1], &q.clean_left.device())),
    }
}
