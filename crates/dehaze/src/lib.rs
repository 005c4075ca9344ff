//! Learned single-image dehazing on burn, for the paper's dehaze-then-match rows: AOD-Net (Li et
//! al., ICCV 2017) and FFA-Net (Qin et al., AAAI 2020) as their official code builds them, one
//! file per box of their figures ([`aod`]; [`ffa`], whose feature attention SSMDNet shares and
//! `netcore::attention` holds), trained on the shared loop (`crates/train`) with the clean image
//! as target, stored as `.cfd` files of their own family,
//! and run on both views before any stereo model ([`inference`]); FFA-Net's official PyTorch
//! weights load too ([`official`]); both write themselves as ONNX ([`export`]).
//!
//! It holds no stereo matching and no training loop; PSNR and SSIM come from `metrics`.

#![warn(missing_docs)]

pub mod aod;
pub mod checkpoint;
pub mod config;
pub mod error;
pub mod export;
pub mod ffa;
pub mod inference;
pub mod model;
pub mod official;
pub mod train;

pub use config::{DehazeConfig, FfaConfig};
pub use error::{DehazeError, DetectError};
pub use model::DehazeNet;
pub use netcore::ConfigError;
