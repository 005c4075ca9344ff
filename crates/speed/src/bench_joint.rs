//! The `fogbench speed joint` experiment: the joint networks' inference on one pair and training
//! step on a batch, with random weights, beside CFDNet's `small` and `tiny` presets timed the
//! same way in the same process (its preset's iterations), so the table compares them in one
//! sitting.

use crate::cfdnet_speed::measure;
use crate::error::BenchError;
use crate::harness::Phase;
use crate::report::Streamed;

/// What `speed joint` measures (sizes are height × width).
#[derive(Clone, Debug)]
pub struct Options {
    /// Joint-network presets (sdnet, sdnet-tiny, ssmdnet, ssmdnet-tiny, foggystereo,
    /// foggystereo-tiny).
    pub presets: Vec<String>,
    /// CFDNet presets timed beside them (empty names are skipped).
    pub cfdnet: Vec<String>,
    /// The inference pair.
    pub size: (usize, usize),
    /// The training crops.
    pub crop: (usize, usize),
    /// Crops in the training step's batch.
    pub batch: usize,
    /// Timed runs after one warm-up (the median is reported).
    pub reps: usize,
}

/// The joint presets timed by default.
pub const DEFAULT_PRESETS: [&str; 3] = ["sdnet-tiny", "ssmdnet-tiny", "foggystereo-tiny"];
/// The CFDNet presets timed beside them by default.
pub const DEFAULT_CFDNET: [&str; 2] = ["small", "tiny"];

/// The experiment's table; each row (a joint preset, then a CFDNet preset) is measured as it is
/// read.
pub fn run(o: &Options) -> Streamed<'_> {
    let (infer, crop) = (o.size, o.crop);
    let joint = o.presets.iter().map(move |p| {
        let cfg = joint::JointConfig::preset(p).ok_or_else(|| BenchError::UnknownPreset {
            kind: "joint",
            preset: p.clone(),
            known: joint::config::PRESETS.to_vec(),
        })?;
        let i = crate::joint_speed::time(&cfg, Phase::Inference, infer, 1, o.reps)?;
        let t = crate::joint_speed::time(&cfg, Phase::TrainStep, crop, o.batch, o.reps)?;
        Ok(vec![
            p.clone(),
            format!("{:.3}", i.median_s),
            format!("{:.3}", t.median_s),
            format!("{:.0}", t.peak_rss_mb),
        ])
    });
    let cfdnet = o.cfdnet.iter().filter(|p| !p.is_empty()).map(move |p| {
        let iters = cfdnet::RaftStereoConfig::preset(p)
            .ok_or_else(|| BenchError::UnknownPreset {
                kind: "cfdnet",
                preset: p.clone(),
                known: cfdnet::config::PRESETS.to_vec(),
            })?
            .iters;
        let i = measure(p, Phase::Inference, infer, 1, iters, o.reps)?;
        let t = measure(p, Phase::TrainStep, crop, o.batch, iters, o.reps)?;
        Ok(vec![
            format!("cfdnet {p} ({iters} iterations)"),
            format!("{:.3}", i.median_s),
            format!("{:.3}", t.median_s),
            format!("{:.0}", t.peak_rss_mb),
        ])
    });
    Streamed {
        caption: format!(
            "{} threads; inference on one {}x{} pair, training step on {} crops of {}x{}",
            rayon::current_num_threads(),
            infer.0,
            infer.1,
            o.batch,
            crop.0,
            crop.1
        ),
        header: vec!["network", "inference s", "training step s", "peak MB"],
        numbers_from: 1,
        rows: Box::new(joint.chain(cfdnet)),
    }
}
