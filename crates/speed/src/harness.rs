//! What the network timings share: the [`Phase`] timed (inference or a training step), random
//! inputs, reading a result back to the host so that a timing includes all the work behind it,
//! and timed repetitions after a warm-up: `cfdnet_speed`, `dehaze_speed` and `joint_speed`
//! time their networks with these.

use crate::error::{BenchError, Result};
use burn::prelude::*;

/// What is timed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// A forward pass in test mode, its output read back to the host.
    Inference,
    /// Forward in train mode, the loss, backward and an AdamW update.
    TrainStep,
}

impl Phase {
    /// Both phases, in the order the tables list them.
    pub const ALL: [Phase; 2] = [Phase::Inference, Phase::TrainStep];

    /// The phase's name on the command line and in tables.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Inference => "inference",
            Phase::TrainStep => "train-step",
        }
    }
}

impl std::str::FromStr for Phase {
    type Err = BenchError;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "inference" => Ok(Phase::Inference),
            "train-step" => Ok(Phase::TrainStep),
            _ => Err(BenchError::UnknownPhase(s.to_string())),
        }
    }
}

/// A tensor of `shape` drawn uniformly from 0…1 on `dev` (seeded by the caller).
pub(crate) fn uniform(shape: [usize; 4], dev: &Device) -> Tensor<4> {
    Tensor::<4>::random(shape, burn::tensor::Distribution::Uniform(0.0, 1.0), dev)
}

/// Reads a result back to the host, so that a timing includes all the work behind it.
pub(crate) fn read_back(t: Tensor<4>) -> Result<()> {
    t.into_data()
        .try_to_vec::<f32>()
        .map(|_| ())
        .map_err(BenchError::Tensor)
}

/// Seconds of each of `reps` runs of `f` after one warm-up run.
pub(crate) fn timed_reps(reps: usize, mut f: impl FnMut() -> Result<()>) -> Result<Vec<f64>> {
    let mut times = Vec::new();
    for i in 0..=reps.max(1) {
        let t = std::time::Instant::now();
        f()?;
        if i > 0 {
            times.push(t.elapsed().as_secs_f64());
        }
    }
    Ok(times)
}
