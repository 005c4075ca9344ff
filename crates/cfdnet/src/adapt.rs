//! A student, plain RAFT-Stereo or converted official weights adapted to unlabelled pairs
//! (`fogbench adapt`): the shared loop's self-supervised losses ([`::train::adapt`]) from this
//! network's disparities, its `.cfd` checkpoints, started from the source weights. The network
//! configuration is the source's own, so the result loads as `cfdnet:OUT/model.cfd`.

use crate::checkpoint::{self, Kind, Meta, Network};
use crate::error::CfdError;
use crate::model::RaftStereo;
use ::train::adapt::{AdaptConfig, AdaptPasses, PseudoLabeler, adapt_step, prepare_adaptation};
use ::train::data::HostBatch;
use ::train::{Resumed, Run, Start, StepLog, Summary, Task, Terms, TrainError};
use burn::optim::ModuleOptimizer;
use burn::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The stage name adapted weights record.
pub const STAGE: &str = "adapt";

/// The source network and its configuration: a `.cfd` student (a teacher's inner network) or
/// an official `.pth`.
fn open_source(path: &Path, device: &Device) -> Result<(RaftStereo, Meta), CfdError> {
    if path.extension().is_some_and(|e| e == "pth" || e == "pt") {
        let (net, _) = crate::inference::load_pth(path, false, device)?;
        let meta = Meta::untrained_student(net.config.clone(), STAGE);
        return Ok((net, meta));
    }
    let l = checkpoint::load(path, device)?;
    let net = match l.network {
        Network::Student(s) => s,
        Network::Teacher(_) => {
            return Err(CfdError::Weights {
                path: path.to_path_buf(),
                reason: "holds a CFDNet teacher, which needs the clean pair beside the foggy \
                         one; adapt a student or RAFT-Stereo"
                    .into(),
            });
        }
    };
    let meta = Meta {
        kind: Kind::Student,
        stage: STAGE.into(),
        step: 0,
        ..l.meta
    };
    Ok((net, meta))
}

struct AdaptTask {
    meta: Meta,
    cfg: AdaptConfig,
    source: RaftStereo,
    iters: usize,
    device: Device,
    factor: usize,
}

impl AdaptTask {
    fn student(net: Network, path: Option<&Path>) -> Result<RaftStereo, TrainError> {
        match net {
            Network::Student(s) => Ok(s),
            Network::Teacher(_) => Err(match path {
                Some(p) => TrainError::Checkpoint {
                    path: p.to_path_buf(),
                    reason: "does not hold a student".into(),
                },
                None => TrainError::Config("adapt trains a student".into()),
            }),
        }
    }
}

impl Task for AdaptTask {
    type Model = Network;

    fn columns(&self) -> Vec<&'static str> {
        AdaptConfig::COLUMNS.to_vec()
    }
    fn batch_metric(&self) -> Option<&'static str> {
        Some("photometric")
    }
    fn needs_fog(&self) -> bool {
        self.cfg.fog > 0.0
    }
    fn check(&self, run: &::train::RunConfig) -> Result<(), TrainError> {
        let [h, w] = run.augment.crop;
        let m = 8 * self.factor;
        if h % m != 0 || w % m != 0 {
            return Err(TrainError::Config(format!(
                "augment.crop {h}x{w} must be a multiple of {m} for this network"
            )));
        }
        Ok(())
    }
    /// Every term is a mean over samples' pixels: a part weighs its samples.
    fn share(&self, part: &HostBatch) -> f64 {
        part.batch as f64
    }
    fn init(&self, _init: Option<&Path>, device: &Device) -> Result<Network, TrainError> {
        Ok(Network::Student(self.source.clone().fork(device)))
    }
    fn load(&self, path: &Path, device: &Device) -> Result<Resumed<Network>, TrainError> {
        let l = checkpoint::load(path, device).map_err(TrainError::network)?;
        if l.meta.network != self.meta.network {
            return Err(TrainError::Checkpoint {
                path: path.to_path_buf(),
                reason: "holds another network configuration than the source weights".into(),
            });
        }
        Ok(Resumed {
            model: Network::Student(Self::student(l.network, Some(path))?),
            optimizer: l.optimizer,
            step: l.meta.step,
            config_sha256: l.meta.config_sha256,
        })
    }
    fn save(
        &self,
        path: &Path,
        model: Network,
        step: usize,
        optim: Option<&ModuleOptimizer>,
    ) -> Result<(), TrainError> {
        let meta = Meta {
            step,
            ..self.meta.clone()
        };
        checkpoint::save(path, &meta, model, optim).map_err(TrainError::network)
    }
    fn step(&self, model: &Network, hb: &HostBatch, dev: &Device) -> Result<Terms, TrainError> {
        let Network::Student(net) = model else {
            return Err(TrainError::Config("adapt trains a student".into()));
        };
        let passes = Passes {
            net,
            source: &self.source,
            iters: self.iters,
        };
        Ok(adapt_step(&self.cfg, hb, dev, &self.device, &passes))
    }
}

/// The student's passes: every iteration's disparity, the last its answer.
struct Passes<'a> {
    net: &'a RaftStereo,
    source: &'a RaftStereo,
    iters: usize,
}

fn answer(mut d: Vec<Tensor<4>>) -> Tensor<4> {
    d.pop().expect("at least one iteration")
}

impl AdaptPasses for Passes<'_> {
    fn trained(&self, left: Tensor<4>, right: Tensor<4>) -> Vec<Tensor<4>> {
        self.net.forward(left, right, self.iters, false).disparities
    }
    fn detached(&self, left: Tensor<4>, right: Tensor<4>) -> Tensor<4> {
        let inner = self.net.clone().valid();
        answer(inner.forward(left, right, self.iters, true).disparities)
    }
    fn source(&self, left: Tensor<4>, right: Tensor<4>) -> Tensor<4> {
        answer(
            self.source
                .forward(left, right, self.iters, true)
                .disparities,
        )
    }
}

/// `fogbench adapt` for this family: a run of an adaptation config (`[adapt]` and an
/// `unlabelled` data source) from the source weights.
pub struct Adapter {
    run: Run,
    source_path: PathBuf,
    iters: Option<usize>,
}

impl Adapter {
    /// A prepared run of `config` (read with `sets`) adapting the weights at `source` into
    /// `out`, labelled by `labeler`; errors name the file.
    pub fn new(
        config: &Path,
        out: &Path,
        sets: &[String],
        source: &Path,
        labeler: Option<Arc<dyn PseudoLabeler>>,
    ) -> Result<Self, CfdError> {
        // Fail on bad weights now, before any pair is read.
        checkpoint_kind(source)?;
        let (run, rest) = prepare_adaptation(config, out, sets, source, labeler)?;
        let mut iters = None;
        for (k, v) in &rest {
            match (k.as_str(), v.as_integer()) {
                ("iters", Some(n)) if n >= 1 => iters = Some(n as usize),
                _ => {
                    return Err(CfdError::ConfigFile {
                        path: config.to_path_buf(),
                        reason: format!(
                            "{k}: not a key of an adaptation config (iters = N ≥ 1 is CFDNet's one)"
                        ),
                    });
                }
            }
        }
        Ok(Adapter {
            run,
            source_path: source.to_path_buf(),
            iters,
        })
    }

    /// Adapts; `start` and `stop_after` as for training.
    pub fn run(
        &self,
        start: Start,
        stop_after: Option<usize>,
        on_step: &mut dyn FnMut(&StepLog),
    ) -> Result<Summary, CfdError> {
        let device = crate::device::device(self.run.cfg.device.as_str())?;
        let (source, mut meta) = open_source(&self.source_path, &device)?;
        meta.seed = self.run.cfg.seed;
        meta.config_sha256 = self.run.config_sha256.clone();
        let task = AdaptTask {
            iters: self.iters.unwrap_or(meta.network.iters),
            factor: meta.network.factor(),
            cfg: self.run.cfg.adapt.clone().unwrap_or_default(),
            source,
            meta,
            device,
        };
        Ok(self.run.run(&task, start, stop_after, on_step)?)
    }
}

/// A readable student or `.pth` at `path`, or the error naming it.
fn checkpoint_kind(path: &Path) -> Result<(), CfdError> {
    if path.extension().is_some_and(|e| e == "pth" || e == "pt") {
        if !path.is_file() {
            return Err(CfdError::Weights {
                path: path.to_path_buf(),
                reason: "no such file".into(),
            });
        }
        return Ok(());
    }
    match checkpoint::read_meta(path)?.kind {
        Kind::Student => Ok(()),
        Kind::Teacher => Err(CfdError::Weights {
            path: path.to_path_buf(),
            reason: "holds a CFDNet teacher; adapt a student or RAFT-Stereo".into(),
        }),
    }
}

impl ::train::Trainer for Adapter {
    fn run_config(&self) -> &Run {
        &self.run
    }
    fn label(&self) -> String {
        STAGE.into()
    }
    fn train(
        &self,
        start: Start,
        stop_after: Option<usize>,
        on_step: &mut dyn FnMut(&StepLog),
    ) -> Result<Summary, Box<dyn std::error::Error + Send + Sync>> {
        Ok(self.run(start, stop_after, on_step)?)
    }
}
