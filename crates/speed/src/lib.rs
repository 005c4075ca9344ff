//! The speed experiments behind `fogbench speed synth`, `speed eval`, `speed sgm`, `speed net`,
//! `speed cfdnet`, `speed dehaze` and `speed joint`: their cases (samples, calibrations, β,
//! sizes, model lists), the measurements (medians, peak memory, each network configuration in a
//! fresh process), the scoring, and the rows of the tables they print, with ratios against a
//! reference run in the same invocation (numpy, OpenCV, PyTorch scripts under `benches/`).
//!
//! Each `bench_*` module is one command's experiment: an `Options` struct and a `run` function
//! returning a [`report::Report`], a [`report::Table`] or a [`report::Streamed`] table (rows
//! measured as they are read); the `*_speed` modules time one thing, with what the network
//! timings share (the [`harness::Phase`] timed, warm-up and repetitions) in [`harness`]. Where
//! an experiment reads the samples or runs a reference script it takes the folder holding
//! `datasets/samples` and `benches` from the caller. Experiments that measure memory in a
//! fresh process take the command that starts it from the caller (who knows its own program);
//! the child side is each module's `child` function. Those that measure this process's peak
//! memory (dehaze, joint) should be run before anything large is loaded (finding the embedded
//! assets pages them in). Errors are [`error::BenchError`]: a kind per failure, with the cause
//! as its source.
//!
//! It is not where models, metrics or fog live, nor the accuracy benchmarks of models (`suite`
//! crate, `fogbench bench`). Nor is it the command line: the `fogbench` binary parses the
//! flags, finds the data (the `assets` crate), makes the command of its own child processes and
//! prints what comes back; this crate only knows the flags each child mode takes, which it adds
//! to that command. It prints nothing.
#![warn(missing_docs)]

pub mod bench_cfdnet;
pub mod bench_dehaze;
pub mod bench_eval;
pub mod bench_joint;
pub mod bench_net;
pub mod bench_sgm;
pub mod bench_synth;
pub mod cfdnet_speed;
pub mod dehaze_speed;
pub mod error;
pub mod eval_speed;
pub mod harness;
pub mod joint_speed;
pub mod model_speed;
pub mod net_speed;
pub mod perf;
pub mod process;
pub mod report;
pub mod scratch;
pub mod synth_speed;

pub use error::{BenchError, Result};
