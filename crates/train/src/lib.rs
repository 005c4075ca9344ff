//! The training loop every fogbench network shares: a TOML config with `--set` overrides,
//! AdamW with the paper's, RAFT-Stereo's and FFA-Net's schedules, global-norm clipping,
//! checkpoints with the optimizer state so `--resume` continues exactly, the data pipeline
//! (FlyingShapes of any scene kind, photo textures and camera effects, or any `stereo-io`
//! layout; fog from `fogsynth` on the fly; RAFT-Stereo's augmentation: scale and stretch,
//! crops, colour jitter, eraser; every random choice from (seed, step, slot)), data-parallel
//! steps over several devices, validation on a held-out set, `log.csv` and `training.png`.
//! For `fogbench adapt` it also reads unlabelled pairs, labelled by a caller's
//! [`adapt::PseudoLabeler`], and holds the self-supervised adaptation losses and step
//! ([`adapt`]), which every network runs the same way from its own passes.
//!
//! A network takes part by implementing [`Task`]: its loss terms for a batch, how its weights
//! are stored, how it is scored. This crate knows no network, no network's own loss and no
//! weight format.
#![warn(missing_docs)]

pub mod adapt;
pub mod augment;
pub mod batch;
pub mod config;
pub mod data;
pub mod error;
pub mod log;
pub mod optim;
mod parallel;
pub mod pool;
pub mod run;
pub mod validate;

pub use config::{DeviceName, RunConfig, read_config, split};
pub use error::TrainError;
pub use log::{StepLog, Values};
pub use optim::{OptimConfig, Schedule, clip_global_norm};
pub use run::{Resumed, Run, Start, Summary, Task, Terms, Trainer, init_network};
pub use validate::{Score, Scores, ValSet, ValidateConfig, stereo_scores};
