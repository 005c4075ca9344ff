//! Speed and memory measurements of fogbench itself and of models, with medians and ratios
//! against a baseline run in the same process or script (numpy, OpenCV, PyTorch).
//!
//! It is not where models, metrics or fog live, nor the benchmark tables (`suite` crate); it
//! only times and measures them.

pub mod cfdnet_speed;
pub mod dehaze_speed;
pub mod error;
pub mod eval_speed;
pub mod joint_speed;
pub mod model_speed;
pub mod net_speed;
pub mod perf;
pub mod synth_speed;
