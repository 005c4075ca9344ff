//! Physically based fog for stereo pairs and whole datasets.
//!
//! The atmospheric scattering model `I = J·T + L∞·(1 − T)` with Beer–Lambert transmission
//! `T = exp(−∫β dz)`, depth from dense or densified disparity (`Z = f·B/(d + doffs)`), each view
//! fogged with its own depth so the pair stays consistent, and every realism option of the
//! published pipelines (ray distance, linear light, guided-filtered transmission, height and
//! noise fog), all off by default so that the default reproduces the CFDNet first author's
//! protocol. Whole datasets are fogged in parallel, resumably, deterministically from a seed,
//! with a manifest of parameters and output hashes. Beside it, for contrast, ImageNet-C's
//! depth-agnostic fog (`imagenet_c`), byte for byte the `imagecorruptions` package's.
//!
//! It is not a dehazer and estimates no fog. Depth comes from the data or from [`densify`], which
//! fills sparse ground truth by the KITTI devkit's interpolation, an edge-aware fill, or any
//! stereo model it is handed through the `matcher` interface (the paper fogs KITTI with a
//! network's dense prediction): this crate runs such a model but builds none.
#![warn(missing_docs)]

pub mod densify;
pub mod error;
pub mod imagenet_c;
pub mod manifest;
pub mod pair;
pub mod params;
pub mod params_list;
pub mod plan;
pub mod render;
pub mod spec;
pub mod synth;
mod synth_guard;
pub mod transmission;
pub mod warp;

pub use error::{FogError, ParseError, Result};
pub use pair::{FoggedPair, FoggedPair8, PairInput, RightDisparity, fog_pair, fog_pair_u8};
pub use params::{BetaProfile, Distance, FogOptions, FogParams, SkyPolicy};
pub use plan::{FogPlan, preset};

/// Output version of the physical fog (transmission, blending, the heterogeneous profiles and
/// the images' encoding; golden test: crates/fogsynth/tests/output_versions.rs). Bump it with
/// the hash whenever fogged bytes change for the same parameters: the manifest records it and
/// `synth` refogs rows of another version.
pub const FOG_OUTPUT: matcher::OutputVersion = matcher::OutputVersion {
    family: "fog",
    version: 1,
    golden: "bf74f9c352317ab4690128c6eaff69774025e39672fd84cd9e0b4fa214a07f20",
    file: file!(),
};

/// Output version of ImageNet-C's fog, as [`FOG_OUTPUT`] is the physical fog's.
pub const IMAGENET_C_OUTPUT: matcher::OutputVersion = matcher::OutputVersion {
    family: "imagenet-c",
    version: 1,
    golden: "072689309af20a49d3f244a44ba126c8aa63c7312faef123b2e93b3a84eb7ad8",
    file: file!(),
};

/// Output version of the classical densifiers (background, edge-aware), as [`FOG_OUTPUT`] is the
/// fog's; a model's own versions cover densifying with a model.
pub const DENSIFY_OUTPUT: matcher::OutputVersion = matcher::OutputVersion {
    family: "densify",
    version: 1,
    golden: "1471007766a5c3b460d91113c7dfbe9c0174f99c8d5f6428512fc168b9d881f8",
    file: file!(),
};
pub use spec::FogSpec;
