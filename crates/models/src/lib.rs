//! The model registry: from a name such as `sgm:paths=8`, `dcp+sgm`, `ffa:W+raft-stereo:P`,
//! `preds:DIR`, `cmd:python run.py {left} {right} {out}` or `cfdnet:WEIGHTS` to a ready
//! [`Matcher`], from a training config to the crate that trains it ([`training`]), from a
//! network and an adaptation config to the crate that adapts it ([`adapt`]), and from a network
//! to the crate that writes it as ONNX ([`export`]).
//!
//! It also holds the models defined outside fogbench: predictions computed by another program
//! (`preds:`) and a command run per pair (`cmd:`). The models themselves live in their crates
//! (`baselines`, `cfdnet`, `dehaze`, `joint`); this crate only knows their names and parameters,
//! and which shipped weights a bare name means (`cfdnet` alone: the small student, from the
//! `assets` crate), all of it in one typed table ([`catalogue`]). A model's identity for
//! caches is its name plus the bytes of the files the model itself reports
//! ([`Matcher::files`]), never a guess from the spec's text.
//!
//! [`Matcher`]: matcher::Matcher
//! [`Matcher::files`]: matcher::Matcher::files

#![warn(missing_docs)]

pub mod adapt;
pub mod catalogue;
pub mod export;
mod external;
mod identity;
mod registry;
pub mod training;

pub use catalogue::{Family, Model, describe, known_names};
pub use dehaze::DehazeError;
pub use external::{CommandModel, Predictions};
pub use identity::{identity, on_device};
pub use registry::{DehazeFn, ModelsError, build, build_str, dehazer, dehazer_stage};
