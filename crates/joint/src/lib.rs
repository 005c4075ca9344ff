//! The paper's joint dehaze-and-match comparison networks on burn, re-implemented (none has
//! official code): SDNet (Song et al., BMVC 2018) and SSMDNet (Song et al., 2020) from the first
//! author's DSSMD code, one file per box of their figures ([`blocks`], [`correlation`],
//! [`encoder`], [`decoder`], [`airlight`], assembled in [`sdnet`] and [`ssmdnet`]; SSMDNet's
//! fusion block is `netcore::attention`'s), with their multi-scale disparity, transmission,
//! airlight and re-hazing losses ([`loss`]); and FoggyStereo (Yao & Yu, CVPR 2022) from its
//! supplement and poster, its boxes and losses in [`foggystereo`]. They train on the shared loop (`crates/train`, [`train`]), are stored as
//! `.cfd` files of their own family ([`checkpoint`]) and run as stereo matchers that also return
//! their transmission and airlight estimates ([`inference`]); [`adapt`] fine-tunes their disparity
//! on unlabelled pairs (`fogbench adapt`).
//!
//! It holds no training loop, no dehaze-then-match pipeline (`crates/dehaze`) and no metric.
#![warn(missing_docs)]

pub mod adapt;
pub mod airlight;
pub mod blocks;
pub mod checkpoint;
pub mod config;
pub mod correlation;
pub mod decoder;
pub mod encoder;
pub mod error;
pub mod export;
pub mod foggystereo;
pub mod inference;
pub mod loss;
pub mod model;
pub mod sdnet;
pub mod ssmdnet;
pub mod train;

pub use config::{FoggyStereoConfig, JointConfig, SdNetConfig};
pub use error::JointError;
pub use model::{JointNet, JointOutput};
pub use netcore::ConfigError;
pub use sdnet::SdNet;
