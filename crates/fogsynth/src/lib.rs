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
pub mod transmission;
pub mod warp;

pub use error::{FogError, ParseError, Result};
pub use pair::{FoggedPair, FoggedPair8, PairInput, RightDisparity, fog_pair, fog_pair_u8};
pub use params::{BetaProfile, Distance, FogOptions, FogParams, SkyPolicy};
pub use plan::{FogPlan, preset};
pub use spec::FogSpec;
