//! The stereo-model interface: what a model is to the rest of fogbench.
//!
//! Every model — classical (SGM, block matching), dehaze-then-match compositions, external
//! predictions or commands, CFDNet — implements [`Matcher`]. Commands, `densify` and the
//! benchmark runner see only this trait, and models are named by a [`ModelSpec`] string such as
//! `sgm`, `sgm:paths=8,p1=8,p2=32`, `dcp+sgm` or `cmd:python run.py {left} {right} {out}`.
//! It lives in its own crate so that the CFDNet crate can implement it without depending on the
//! baselines. The registry that turns names into models is the `models` crate; this crate holds
//! no model.

#![warn(missing_docs)]

mod rescale;
mod spec;
mod version;

pub use rescale::{RESCALE_OUTPUT, Rescaled, scaled_size};
pub use version::{OutputVersion, output_tag};

pub use spec::{ModelSpec, SpecError, StageKind};

use stereo_io::{DisparityMap, Image, IoError};

/// One stereo pair to match, with what the model may need besides the two views.
#[derive(Clone, Copy, Debug)]
pub struct StereoInput<'a> {
    /// The view disparity is predicted for.
    pub left: &'a Image,
    /// The other view, shifted left by the disparity.
    pub right: &'a Image,
    /// The clean pair behind a foggy one, for models that need both (the CFDNet teacher).
    pub clean: Option<(&'a Image, &'a Image)>,
    /// Sample id, for models that look predictions up (`preds:`).
    pub id: Option<&'a str>,
    /// Largest disparity worth searching, if known (KITTI 192, SceneFlow 192, …).
    pub max_disp: Option<usize>,
}

impl<'a> StereoInput<'a> {
    /// A bare pair: no clean pair, id or disparity bound.
    pub fn new(left: &'a Image, right: &'a Image) -> Self {
        StereoInput {
            left,
            right,
            clean: None,
            id: None,
            max_disp: None,
        }
    }

    /// Fails unless both views have the same size.
    pub fn check_sizes(&self) -> Result<(), MatchError> {
        if (self.left.width, self.left.height) != (self.right.width, self.right.height) {
            return Err(MatchError::SizeMismatch {
                left: (self.left.width, self.left.height),
                right: (self.right.width, self.right.height),
            });
        }
        Ok(())
    }
}

/// Why a model could not produce a disparity map.
#[derive(Debug, thiserror::Error)]
pub enum MatchError {
    /// The two views differ in size.
    #[error("left image is {}x{} but right image is {}x{}", left.0, left.1, right.0, right.1)]
    SizeMismatch {
        /// Left view's (width, height) in pixels.
        left: (usize, usize),
        /// Right view's (width, height) in pixels.
        right: (usize, usize),
    },
    /// The image is not wider than the disparity range the model searches.
    #[error("image width {width} is too narrow for a disparity range of {max_disp}")]
    TooNarrow {
        /// Image width in pixels.
        width: usize,
        /// Disparity range searched, in pixels.
        max_disp: usize,
    },
    /// The model (the CFDNet teacher) was given no clean pair.
    #[error("model {model} needs the clean pair as well as the foggy one")]
    NeedsCleanPair {
        /// The model's name.
        model: String,
    },
    /// A model that failed for a reason it states in words.
    #[error("model {model}: {reason}")]
    Model {
        /// The model's name.
        model: String,
        /// What went wrong.
        reason: String,
    },
    /// A model that failed with an error of its own (a network's, a dehazer's).
    #[error("model {model}: {source}")]
    Failed {
        /// The model's name.
        model: String,
        /// The model's own error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// Reading an input or writing an output failed.
    #[error(transparent)]
    Io(#[from] IoError),
}

/// A stereo model: left and right view in, left-view disparity out (NaN where invalid).
pub trait Matcher: Send + Sync {
    /// A name that identifies the model and its parameters (used for caching and tables).
    fn name(&self) -> String;

    /// The files the model's output depends on besides its name: weights, and the scripts and
    /// data a command declares. Caches hash their bytes, so retrained weights or an edited
    /// script never pass for the old ones.
    fn files(&self) -> Vec<std::path::PathBuf> {
        vec![]
    }

    /// The output versions of the code that makes this model's maps, its own family's and those
    /// of its stages (a dehazer in front, a rescaling): caches key on them, so maps made by older
    /// code are never served after an upgrade. Empty only for models whose output is not made
    /// by fogbench's code (`cmd:`, `preds:`), whose files are hashed instead. No default: a new
    /// family does not compile until it declares one.
    fn output_versions(&self) -> Vec<OutputVersion>;

    /// Whether a cache may keep the model's output. False for models that read results another
    /// program may rewrite at any time (`preds:DIR`), which are read afresh every run.
    fn cacheable(&self) -> bool {
        true
    }

    /// Whether the model needs the clean pair besides the foggy one (a teacher, not a student).
    fn needs_clean_pair(&self) -> bool {
        false
    }

    /// Disparity of the left view, same size as the input, positive, NaN where invalid.
    fn predict(&self, input: &StereoInput) -> Result<DisparityMap, MatchError>;

    /// Several pairs at once; models that batch (networks) override it.
    fn predict_batch(&self, inputs: &[StereoInput]) -> Vec<Result<DisparityMap, MatchError>> {
        inputs.iter().map(|i| self.predict(i)).collect()
    }

    /// Whether [`Matcher::predict_with_fog`] returns fog estimates (the joint networks).
    fn estimates_fog(&self) -> bool {
        false
    }

    /// The disparity with the fog estimates of models that make them (the joint networks'
    /// transmission and airlight); other models return none.
    fn predict_with_fog(
        &self,
        input: &StereoInput,
    ) -> Result<(DisparityMap, Option<FogEstimate>), MatchError> {
        Ok((self.predict(input)?, None))
    }
}

/// What a model estimates of the fog of the left view.
#[derive(Clone, Debug, PartialEq)]
pub struct FogEstimate {
    /// Transmission, the left view's size (`DisparityMap` as a plain float map).
    pub transmission: Option<DisparityMap>,
    /// Airlight per channel, 0…1.
    pub airlight: Option<[f32; 3]>,
}

/// Mirrors an image left–right.
pub fn flip_image(img: &Image) -> Image {
    let mut out = img.clone();
    let c = img.channels;
    for y in 0..img.height {
        let row = &img.data[y * img.width * c..(y + 1) * img.width * c];
        let dst = &mut out.data[y * img.width * c..(y + 1) * img.width * c];
        for x in 0..img.width {
            let s = (img.width - 1 - x) * c;
            dst[x * c..x * c + c].copy_from_slice(&row[s..s + c]);
        }
    }
    out
}

/// Mirrors a disparity map left–right.
pub fn flip_disparity(d: &DisparityMap) -> DisparityMap {
    let mut out = d.clone();
    for y in 0..d.height {
        let row = d.row(y);
        for x in 0..d.width {
            out.data[y * d.width + x] = row[d.width - 1 - x];
        }
    }
    out
}

/// The right view's disparity by the mirror trick: flip both views, swap them, match, flip back
/// (the RAFT-Stereo maintainers' recipe, princeton-vl/RAFT-Stereo#50).
pub fn predict_right(m: &dyn Matcher, input: &StereoInput) -> Result<DisparityMap, MatchError> {
    let (fl, fr) = (flip_image(input.right), flip_image(input.left));
    let clean = input.clean.map(|(l, r)| (flip_image(r), flip_image(l)));
    let mut flipped = StereoInput::new(&fl, &fr);
    flipped.max_disp = input.max_disp;
    flipped.id = input.id;
    flipped.clean = clean.as_ref().map(|(a, b)| (a, b));
    Ok(flip_disparity(&m.predict(&flipped)?))
}
