//! Stereo data in and out: images, disparity maps, calibration and dataset layouts.
//!
//! This crate is what the other fogbench crates read stereo data through. It reads and writes
//! the files stereo researchers exchange (PNG/JPEG/WebP images; PFM, KITTI and Middlebury PNG,
//! uint16 PNG at other scales, NumPy and OpenEXR disparity), parses every calibration format of
//! the supported datasets, and enumerates the samples of SceneFlow, KITTI 2012/2015, Middlebury
//! 2006/2014, ETH3D, PixelAccurateDepth, DrivingStereo (train/test and its weather sets) and
//! FlyingShapes from a root folder. Every writer is atomic (temporary
//! file, then rename) and every error names the file and what is wrong. It also keeps the
//! records that make resuming safe (`provenance`: who made each output from which inputs),
//! checks memory estimates before large buffers are allocated (`memory`), and owns the
//! project's deterministic randomness (`seed`: per-sample seeds from (run seed, sample id) and
//! a generator fixed by this code), because every crate that draws numbers already reads data
//! through this one and must draw them the same way. For the same reason it holds the two
//! small rules that several crates must apply alike: which samples a `--shard K/N` takes
//! (`shard`), how a SHA-256 is written (`hash`) and how processes writing one folder at once
//! take turns (`lock`).
//!
//! It is not for processing: fog, metrics and matching live in their own crates.
#![warn(missing_docs)]

pub mod atomic;
pub mod bounded;
pub mod calib;
pub mod csv;
pub mod descriptor;
pub mod disparity;
pub mod error;
pub mod fog_estimate;
pub mod formats;
pub mod hash;
pub mod image;
pub mod info;
pub mod layout;
pub mod lock;
pub mod memory;
pub mod provenance;
pub mod seed;
pub mod shard;

pub use atomic::{ensure_not_input, write_atomic};
pub use calib::Calibration;
pub use disparity::{
    DispFormat, DisparityMap, read_disparity, write_disparity, write_disparity_bytes,
};
pub use error::{IoError, ParseError, Result};
pub use image::{BitDepth, Image, read_image, write_image};
pub use layout::{Dataset, LayoutKind, LayoutOptions, Sample, discover};
pub use shard::Shard;
