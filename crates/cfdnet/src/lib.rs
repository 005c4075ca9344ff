//! CFDNet on burn: a configurable RAFT-Stereo, the attentive feature converter, the teacher that
//! fuses clean and foggy features and the student trained with contrastive feature
//! distillation; training from a TOML config and inference behind fogbench's `Matcher` trait.
//!
//! One file per part of the architecture figure: [`extractor`], [`converter`], [`corr`],
//! [`update`], [`upsample`], [`model`], [`teacher`], [`student`], [`loss`], and around them the
//! training stages on the shared loop ([`train`], [`task`], [`validate`], and [`adapt`] for
//! unlabelled pairs), checkpoints and the PyTorch
//! weight reader. It holds no training loop, data pipeline or dataset code of its own: those are
//! `crates/train`'s, samples come from `stereo-io` layouts or the FlyingShapes generator, fog
//! from `fogsynth`.
#![warn(missing_docs)]

pub mod adapt;
pub mod checkpoint;
pub mod config;
pub use netcore::conv;
pub mod converter;
pub mod corr;
pub mod error;
pub mod export;
pub mod extractor;
pub mod inference;
pub mod loss;
pub mod model;
pub mod norm;
pub use netcore::paths;
pub use netcore::pth;
pub mod student;
pub mod task;
pub mod teacher;
pub mod train;
pub mod update;
pub mod upsample;
pub mod validate;
pub mod weights;

pub use config::{ConverterKind, NormKind, RaftStereoConfig};
pub use error::{CfdError, DetectError};
pub use model::RaftStereo;
pub use netcore::ConfigError;
/// Device selection lives in the shared training crate; re-exported for callers of this crate.
pub use netcore::device;
