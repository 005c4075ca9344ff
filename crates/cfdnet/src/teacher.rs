//! The teacher (paper §III-C): clean and foggy pairs through one shared extractor, each
//! converted by the attentive converter, fused by addition, F̃_fusion = FC(F̃_clean) + FC(F̃_fog)
//! with FC the converter, and matched. Its fused features supervise the student.

use crate::config::{ConverterKind, RaftStereoConfig};
use crate::converter::Converter;
use crate::model::{Features, RaftStereo, Refined, normalize};
use burn::prelude::*;
use serde::{Deserialize, Serialize};

/// Which left image the teacher's context encoder sees (the paper fuses only the matching
/// features and does not say).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ContextSource {
    /// The clean left view (default: the GRU starts from the undegraded scene).
    Clean,
    /// The foggy left view.
    Fog,
}

/// The fusion teacher: a RAFT-Stereo matched on the sum of converted clean and foggy features.
#[derive(Module, Debug)]
pub struct Teacher {
    /// The shared extractor, converter (of the clean features, and of the foggy ones unless
    /// `fog_converter`), context encoder and update operator.
    pub net: RaftStereo,
    /// A second converter for the foggy features; `None` shares the network's converter.
    pub fog_converter: Option<Converter>,
    /// Not in the weights: restored from the file's [`Meta`](crate::checkpoint::Meta).
    #[module(skip)]
    pub context: ContextSource,
}

/// Four views, 0…255, `[B, 3, H, W]` each.
#[derive(Clone, Debug)]
pub struct Quad {
    /// The left view without fog.
    pub clean_left: Tensor<4>,
    /// The right view without fog.
    pub clean_right: Tensor<4>,
    /// The left view with fog (what a student sees at test time).
    pub fog_left: Tensor<4>,
    /// The right view with fog.
    pub fog_right: Tensor<4>,
}

/// The teacher's forward pass: its fused features for distillation, and its disparities.
pub struct TeacherOutput {
    /// F̃_fusion of the left views then the right views, `[2B, F, h, w]`.
    pub fused: Tensor<4>,
    /// Matched on `fused`.
    pub refined: Refined,
}

impl Teacher {
    /// Fresh weights; `separate_converters` gives the foggy features a converter of their own
    /// when `cfg` has one.
    pub fn new(
        cfg: &RaftStereoConfig,
        context: ContextSource,
        separate_converters: bool,
        device: &Device,
    ) -> Self {
        let fog_converter = if separate_converters && cfg.converter != ConverterKind::None {
            Converter::new(
                cfg.converter,
                cfg.feature_dim,
                cfg.converter_reduction,
                device,
            )
        } else {
            None
        };
        Teacher {
            net: RaftStereo::new(cfg, device),
            fog_converter,
            context,
        }
    }

    /// Raw features of the four views and the fused ones, `[2B, F, h, w]` each side.
    fn fuse(&self, q: &Quad) -> (Features, Tensor<4>) {
        let b = q.clean_left.dims()[0];
        let views = Tensor::cat(
            vec![
                normalize(q.clean_left.clone()),
                normalize(q.clean_right.clone()),
                normalize(q.fog_left.clone()),
                normalize(q.fog_right.clone()),
            ],
            0,
        );
        let feats = self.net.features(views);
        let clean = feats.converted.clone().narrow(0, 0, 2 * b);
        let fog = match &self.fog_converter {
            Some(c) => c.forward(feats.raw.clone().narrow(0, 2 * b, 2 * b)),
            None => feats.converted.clone().narrow(0, 2 * b, 2 * b),
        };
        (feats, clean + fog)
    }

    /// F̃_fusion only (what distillation needs), `[2B, F, h, w]`, left views first.
    pub fn fused_features(&self, q: &Quad) -> Tensor<4> {
        self.fuse(q).1
    }

    /// Disparity from the fused features, the GRUs started from the `context` view;
    /// `test_mode` as in [`RaftStereo::refine`].
    pub fn forward(&self, q: &Quad, iters: usize, test_mode: bool) -> TeacherOutput {
        let b = q.clean_left.dims()[0];
        let (_, fused) = self.fuse(q);
        let ctx_img = match self.context {
            ContextSource::Clean => q.clean_left.clone(),
            ContextSource::Fog => q.fog_left.clone(),
        };
        let ctx = self.net.context(normalize(ctx_img));
        let f1 = fused.clone().narrow(0, 0, b);
        let f2 = fused.clone().narrow(0, b, b);
        let refined = self.net.refine(f1, f2, ctx, iters, test_mode);
        TeacherOutput { fused, refined }
    }
}
