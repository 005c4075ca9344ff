//! The loop: a [`Task`] (what a network computes for a batch, its loss terms, how its weights
//! are stored and scored) driven through AdamW steps with clipping, checkpoints every
//! `checkpoint_every` steps with the optimizer state so `--resume` continues exactly, validation
//! every `validate.every` steps, `log.csv` and `training.png`.

use crate::config::RunConfig;
use crate::data::{HostBatch, Pool, Sampler, fog_plan};
use crate::error::TrainError;
use crate::log::{self, StepLog, Values};
use crate::optim::clip_global_norm;
use crate::validate::ValSet;
use burn::module::Module;
use burn::optim::{AdamWConfig, ModuleOptimizer, OptimizerRecord};
use burn::prelude::*;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The loss of one batch: the total to differentiate and the values to log (in the order of
/// [`Task::columns`]).
pub struct Terms {
    /// The scalar loss (shape `[1]`) the gradients are taken of.
    pub total: Tensor<1>,
    /// The logged columns; `None` is an empty cell.
    pub values: Values,
}

/// A checkpoint read back.
pub struct Resumed<M> {
    /// The network, on the device it was loaded to.
    pub model: M,
    /// AdamW's state; `None` for weights saved without it, which cannot resume exactly.
    pub optimizer: Option<OptimizerRecord>,
    /// Steps trained when the checkpoint was written.
    pub step: usize,
    /// SHA-256 of the config the checkpoint was trained under.
    pub config_sha256: String,
}

impl<N, M> From<netcore::family::Loaded<N, M>> for Resumed<M> {
    fn from(l: netcore::family::Loaded<N, M>) -> Self {
        Resumed {
            model: l.network,
            optimizer: l.optimizer,
            step: l.meta.step,
            config_sha256: l.meta.config_sha256,
        }
    }
}

/// The network of an `init` file, which must hold the configuration being trained.
pub fn init_network<N: PartialEq, M>(
    l: netcore::family::Loaded<N, M>,
    want: &N,
    path: &Path,
) -> Result<M, TrainError> {
    if l.meta.network != *want {
        return Err(TrainError::Checkpoint {
            path: path.to_path_buf(),
            reason: "init: holds another network configuration".into(),
        });
    }
    Ok(l.network)
}

/// What a network implements to be trained by [`Run`].
pub trait Task: Sync {
    /// The module trained (forked onto the autodiff device during training).
    type Model: Module + Clone + Send + Sync;

    /// Per-step columns of `log.csv` (loss terms, a score on the batch), in order.
    fn columns(&self) -> Vec<&'static str>;
    /// Validation columns, `val_MEASURE_CONDITION` or `val_MEASURE`.
    fn val_columns(&self) -> Vec<&'static str> {
        vec![]
    }
    /// The batch column drawn beside the loss in `training.png`.
    fn batch_metric(&self) -> Option<&'static str> {
        None
    }
    /// Whether batches need foggy views (a `[fog]` table or pre-rendered fog).
    fn needs_fog(&self) -> bool;
    /// Ground truth at or above this is not supervised.
    fn gt_limit(&self) -> Option<f32> {
        None
    }
    /// Checks the run's settings against the network (crop multiples, …).
    fn check(&self, _run: &RunConfig) -> Result<(), TrainError> {
        Ok(())
    }
    /// A new network: a seeded initialisation, or the `init` weights.
    fn init(&self, init: Option<&Path>, device: &Device) -> Result<Self::Model, TrainError>;
    /// A checkpoint written by [`Task::save`].
    fn load(&self, path: &Path, device: &Device) -> Result<Resumed<Self::Model>, TrainError>;
    /// Writes weights at `step`, with the optimizer state for a resumable checkpoint.
    fn save(
        &self,
        path: &Path,
        model: Self::Model,
        step: usize,
        optimizer: Option<&ModuleOptimizer>,
    ) -> Result<(), TrainError>;
    /// The loss terms of one batch.
    fn step(
        &self,
        model: &Self::Model,
        batch: &HostBatch,
        device: &Device,
    ) -> Result<Terms, TrainError>;
    /// The weight of a part of a batch in data-parallel training: its share of what the loss
    /// averages over (default: its samples; a loss that is a mean over pixels returns them),
    /// so that the parts' weighted gradients sum to the whole batch's.
    fn share(&self, part: &HostBatch) -> f64 {
        part.batch as f64
    }
    /// Scores on the held-out set, in the order of [`Task::val_columns`].
    fn validate(
        &self,
        _model: Self::Model,
        _set: &ValSet,
        _device: &Device,
    ) -> Result<Values, TrainError> {
        Ok(vec![])
    }
    /// What "best" minimises (default: the mean of the validation values).
    fn val_key(&self, val: &Values) -> Option<f32> {
        let v: Vec<f32> = val.iter().filter_map(|(_, v)| *v).collect();
        (!v.is_empty()).then(|| v.iter().sum::<f32>() / v.len() as f32)
    }
}

/// How a run treats what its output folder already holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Start {
    /// A new run; an earlier run's files in the folder are an error (never replaced silently).
    Fresh,
    /// Continue from the checkpoint, which must exist.
    Resume,
    /// Delete an earlier run's checkpoint, weights, log and curves, then start anew.
    Overwrite,
    /// Continue when there is a checkpoint, else start anew (the benchmark runner's cache).
    ResumeOrFresh,
}

/// What a finished (or stopped) run left behind.
#[derive(Clone, Debug)]
pub struct Summary {
    /// `model.cfd`, written only if the run reached its last step.
    pub weights: PathBuf,
    /// Steps this invocation trained.
    pub steps_run: usize,
    /// Step the invocation started from (0 unless resumed).
    pub resumed_from: usize,
    /// Wall time of this invocation's training loop, in seconds.
    pub seconds: f64,
    /// Log of the last step trained; `None` if none was.
    pub last: Option<StepLog>,
    /// The validated step with the lowest [`Task::val_key`] and its scores (`best.cfd`).
    pub best: Option<(usize, Values)>,
}

/// A prepared run: its settings, output folder and config hash.
pub struct Run {
    /// The shared keys, checked.
    pub cfg: RunConfig,
    /// The output folder: checkpoint, weights, log and curves.
    pub out: PathBuf,
    /// The config file's folder, against which its paths resolve.
    pub base: PathBuf,
    /// SHA-256 (hex) of the config text and its `--set` overrides; checkpoints record it.
    pub config_sha256: String,
    /// The pseudo-labels of an `unlabelled` data source (`fogbench adapt`), set by the caller:
    /// the loop names no model.
    pub labeler: Option<std::sync::Arc<dyn crate::adapt::PseudoLabeler>>,
}

impl Run {
    /// A run of the config file at `config_path` (read with `--set` applied, its shared keys
    /// split off and checked) writing to `out`, and the rest of the config: the network's own
    /// keys. Errors name the file.
    pub fn prepare(
        config_path: &Path,
        out: &Path,
        sets: &[String],
    ) -> Result<(Run, toml::Table), TrainError> {
        let text = crate::read_config(config_path, sets)?;
        let in_file = |e: TrainError| match e {
            TrainError::RunKeys(source) => TrainError::in_config(config_path, source),
            e => TrainError::ConfigFile {
                path: config_path.to_path_buf(),
                reason: match e {
                    TrainError::Config(reason) => reason,
                    other => other.to_string(),
                },
            },
        };
        let (cfg, rest) = crate::split(&text.table).map_err(in_file)?;
        cfg.check().map_err(in_file)?;
        let run = Run {
            cfg,
            out: out.to_path_buf(),
            base: config_path
                .parent()
                .map(Path::to_path_buf)
                .unwrap_or_default(),
            config_sha256: text.sha256(),
            labeler: None,
        };
        Ok((run, rest))
    }

    /// Resolves a path of the config relative to the config file's folder.
    pub fn resolve(&self, p: &Path) -> PathBuf {
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.base.join(p)
        }
    }

    /// The resumable checkpoint: weights and optimizer state, every `checkpoint_every` steps
    /// and at the last step of each invocation.
    pub fn checkpoint_path(&self) -> PathBuf {
        self.out.join("checkpoint.cfd")
    }
    /// The weights exported when the run reaches its last step.
    pub fn weights_path(&self) -> PathBuf {
        self.out.join("model.cfd")
    }
    /// The weights of the best validated step so far.
    pub fn best_path(&self) -> PathBuf {
        self.out.join("best.cfd")
    }
    /// `log.csv`, one row per step.
    pub(crate) fn log_path(&self) -> PathBuf {
        self.out.join("log.csv")
    }
    /// `training.png`; the SVG lies beside it.
    pub(crate) fn curves_path(&self) -> PathBuf {
        self.out.join("training.png")
    }

    /// Which of this run's output files `out` already holds.
    pub(crate) fn existing_outputs(&self) -> Vec<PathBuf> {
        [
            self.checkpoint_path(),
            self.weights_path(),
            self.log_path(),
            self.best_path(),
            self.curves_path(),
            self.curves_path().with_extension("svg"),
        ]
        .into_iter()
        .filter(|p| p.exists())
        .collect()
    }

    /// Checks `start` against what `out` holds, and clears an earlier run for
    /// [`Start::Overwrite`] (so that a kill right after cannot leave its checkpoint to resume).
    fn prepare_out(&self, start: Start) -> Result<bool, TrainError> {
        let existing = self.existing_outputs();
        let has_checkpoint = self.checkpoint_path().exists();
        let names = || {
            existing
                .iter()
                .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
                .collect::<Vec<_>>()
                .join(", ")
        };
        match start {
            Start::Fresh if !existing.is_empty() => Err(TrainError::Output {
                path: self.out.clone(),
                reason: format!(
                    "already holds a training run ({}); pass --resume to continue it, \
                     --overwrite to replace it, or choose another --out",
                    names()
                ),
            }),
            // A run that stopped before its first checkpoint (killed, the disk full) has
            // nothing to continue from but is this run: it starts again from step 0 (the log
            // is rewritten from there, the weights of a finished run are never there).
            Start::Resume
                if !has_checkpoint
                    && !existing.is_empty()
                    && !self.weights_path().exists()
                    && self.log_path().exists() =>
            {
                Ok(false)
            }
            Start::Resume if !has_checkpoint => Err(TrainError::Output {
                path: self.out.clone(),
                reason: format!(
                    "--resume: no checkpoint.cfd to continue from{}",
                    if existing.is_empty() {
                        String::new()
                    } else {
                        format!(" (it holds {})", names())
                    }
                ),
            }),
            Start::Overwrite => {
                for p in &existing {
                    std::fs::remove_file(p).map_err(|e| TrainError::File {
                        path: p.clone(),
                        source: e,
                    })?;
                }
                Ok(false)
            }
            Start::ResumeOrFresh => Ok(has_checkpoint),
            Start::Fresh => Ok(false),
            Start::Resume => Ok(true),
        }
    }

    /// Redraws `training.png` and `training.svg` from `log.csv`.
    pub fn draw_curves(&self, batch_metric: Option<&str>) -> Result<(), TrainError> {
        let text = std::fs::read_to_string(self.log_path()).map_err(|e| TrainError::File {
            path: self.log_path(),
            source: e,
        })?;
        log::write_curves(&self.curves_path(), &log::rows(&text), batch_metric)
    }

    /// Trains `task`. `start` says whether to continue from `checkpoint.cfd`; `stop_after` ends
    /// the run after that many steps of this invocation (as an interruption would) without
    /// exporting the weights.
    pub fn run<T: Task>(
        &self,
        task: &T,
        start: Start,
        stop_after: Option<usize>,
        on_step: &mut dyn FnMut(&StepLog),
    ) -> Result<Summary, TrainError> {
        task.check(&self.cfg)?;
        let device = match self.cfg.devices.first() {
            Some(d) => netcore::device::device(d)?,
            None => netcore::device::device(self.cfg.device.as_str())?,
        };
        // Data-parallel devices after the first (the CPU's one device may repeat: the parts
        // then run one after another, which tests the summation).
        let others = self
            .cfg
            .devices
            .iter()
            .skip(1)
            .map(|d| netcore::device::device(d).map(Device::autodiff))
            .collect::<Result<Vec<_>, _>>()?;
        let mut data = self.cfg.data.clone();
        for p in [&mut data.root, &mut data.fog_root, &mut data.textures]
            .into_iter()
            .flatten()
        {
            *p = self.resolve(p);
        }
        let pool = Pool::load(&data, self.labeler.as_deref())?;
        let sampler = Sampler {
            fog: fog_plan(self.cfg.fog.as_ref(), self.cfg.seed, pool.camera)?,
            pool,
            augment: self.cfg.augment.clone(),
            batch: self.cfg.batch,
            seed: self.cfg.seed,
            max_disp: task.gt_limit(),
        };
        if task.needs_fog()
            && sampler.fog.is_none()
            && sampler.pool.items.iter().any(|i| i.fog.is_none())
        {
            return Err(TrainError::Config(
                "this stage trains on foggy pairs: add a [fog] table or data.fog_root".into(),
            ));
        }
        let valset = match &self.cfg.validate {
            Some(v) => {
                let mut vd = v.data.clone();
                for p in [&mut vd.root, &mut vd.fog_root, &mut vd.textures]
                    .into_iter()
                    .flatten()
                {
                    *p = self.resolve(p);
                }
                let network = self.cfg.network.as_deref().unwrap_or("this network");
                v.best.check(&task.val_columns(), network)?;
                Some(ValSet::build(v, vd, self.cfg.fog.as_ref())?)
            }
            None => None,
        };
        // Only once the config, network and data are known to work is the folder touched.
        let resume = self.prepare_out(start)?;
        std::fs::create_dir_all(&self.out).map_err(|e| TrainError::File {
            path: self.out.clone(),
            source: e,
        })?;

        // The photo folder is part of the data: a resumed run must see the same files.
        let stamp = self.out.join("textures.sha256");
        if let Some(sha) = &sampler.pool.textures_sha256 {
            match std::fs::read_to_string(&stamp) {
                Ok(old) if resume && old.trim() != sha => {
                    return Err(TrainError::Config(format!(
                        "data.textures: the photo folder changed since this run started (sha256 {sha}, {} recorded in {}); restore it or start a new --out",
                        old.trim(),
                        stamp.display()
                    )));
                }
                _ => stereo_io::atomic::write_bytes_atomic(&stamp, sha.as_bytes())?,
            }
        }

        // Initial state: a checkpoint to resume, given weights, or a seeded initialisation.
        device.seed(self.cfg.seed);
        let (model, optim_record, start) = if resume {
            let r = task.load(&self.checkpoint_path(), &device)?;
            if r.config_sha256 != self.config_sha256 {
                return Err(TrainError::Checkpoint {
                    path: self.checkpoint_path(),
                    reason: "was written under a different config; resume with the same config or start a new --out".into(),
                });
            }
            (r.model, r.optimizer, r.step)
        } else {
            let init = self.cfg.init.as_ref().map(|p| self.resolve(p));
            (task.init(init.as_deref(), &device)?, None, 0)
        };
        let (columns, val_columns) = (task.columns(), task.val_columns());
        // What `best.cfd` is chosen on: the task's key over the scores `[validate] best` keeps.
        let choice = self
            .cfg
            .validate
            .as_ref()
            .map(|v| v.best)
            .unwrap_or_default();
        let key_of = |v: &Values| task.val_key(&choice.select(v));
        // The best validation so far, as the kept rows of the log say (a resumed run goes on
        // comparing with it).
        let mut best = if start > 0 {
            std::fs::read_to_string(self.log_path()).ok().and_then(|t| {
                let rows: Vec<_> = log::rows(&t)
                    .into_iter()
                    .filter(|r| r.step <= start)
                    .collect();
                let key = |r: &log::Row| key_of(&r.val(&val_columns));
                let step = log::best(&rows, &key)?;
                let r = rows.iter().find(|r| r.step == step)?;
                Some((step, r.val(&val_columns)))
            })
        } else {
            None
        };
        let header = log::header(&columns, &val_columns);
        let mut log_file = log::open(&self.log_path(), &header, start)?;
        let ad = device.clone().autodiff();
        let optim_cfg = AdamWConfig::new()
            .with_weight_decay(self.cfg.optim.weight_decay as f32)
            .with_epsilon(self.cfg.optim.epsilon as f32);
        let mut optim = optim_cfg.init();
        if let Some(r) = optim_record {
            optim = optim.load_record(r);
        }
        let started = Instant::now();
        let total_steps = self.cfg.steps;
        let end = match stop_after {
            Some(n) => (start + n).min(total_steps),
            None => total_steps,
        };
        let mut last = None;
        let mut model = model.fork(&ad).train();
        for step in start..end {
            let t0 = Instant::now();
            let hb = sampler.batch(step)?;
            let lr = self.cfg.optim.lr_at(step, total_steps);
            let (optim_ref, ad_ref, hb_ref, others_ref) = (&mut optim, &ad, &hb, &others);
            // A backend that cannot run an op panics inside burn; that becomes an error naming
            // the device and the step, and the last checkpoint stays as it was.
            let stepped = std::panic::catch_unwind(std::panic::AssertUnwindSafe(
                move || -> Result<(T::Model, Terms, f32), TrainError> {
                    let (terms, total, mut grads) =
                        crate::parallel::gradients(task, &model, hb_ref, ad_ref, others_ref)?;
                    if !total.is_finite() {
                        return Err(TrainError::Data(format!(
                            "the loss became {total} at step {} (lower optim.lr?)",
                            step + 1
                        )));
                    }
                    clip_global_norm(&model, &mut grads, self.cfg.optim.clip);
                    Ok((optim_ref.step(lr, model, grads), terms, total))
                },
            ));
            let (stepped_model, terms, total) = match stepped {
                Ok(r) => r?,
                Err(payload) => {
                    let why = payload
                        .downcast_ref::<String>()
                        .cloned()
                        .or_else(|| {
                            payload
                                .downcast_ref::<&str>()
                                .map(std::string::ToString::to_string)
                        })
                        .unwrap_or_else(|| "unknown panic".into());
                    // The devices the step ran on: the `devices` list when given.
                    let on = if self.cfg.devices.is_empty() {
                        self.cfg.device.as_str().to_string()
                    } else {
                        self.cfg.devices.join(", ")
                    };
                    return Err(TrainError::Device(
                        on,
                        format!("the backend failed in training step {}: {why}", step + 1),
                    ));
                }
            };
            model = stepped_model;
            let done = step + 1;
            let validates = self
                .cfg
                .validate
                .as_ref()
                .is_some_and(|v| done % v.every == 0 || done == total_steps);
            let val = match (&valset, validates) {
                (Some(set), true) => {
                    let v = task.validate(model.clone().valid(), set, &device)?;
                    let better = match (key_of(&v), best.as_ref().and_then(|b| key_of(&b.1))) {
                        (Some(k), Some(b)) => k < b,
                        (Some(_), None) => true,
                        _ => false,
                    };
                    if better {
                        task.save(&self.best_path(), model.clone().valid(), done, None)?;
                        best = Some((done, v.clone()));
                    }
                    v
                }
                _ => vec![],
            };
            let rec = StepLog {
                step: done,
                lr,
                total,
                values: terms.values,
                val,
                ms: t0.elapsed().as_secs_f64() * 1000.0,
            };
            let ferr = |e| TrainError::File {
                path: self.log_path(),
                source: e,
            };
            writeln!(log_file, "{}", log::row(&rec, &val_columns)).map_err(ferr)?;
            if rec.validated() {
                log_file.flush().map_err(ferr)?;
                self.draw_curves(task.batch_metric())?;
            }
            on_step(&rec);
            last = Some(rec);
            if done % self.cfg.checkpoint_every.max(1) == 0 || done == end {
                task.save(
                    &self.checkpoint_path(),
                    model.clone().valid(),
                    done,
                    Some(&optim),
                )?;
            }
        }
        let finished = end >= total_steps;
        if finished {
            task.save(&self.weights_path(), model.valid(), end, None)?;
        }
        Ok(Summary {
            weights: self.weights_path(),
            steps_run: end - start,
            resumed_from: start,
            seconds: started.elapsed().as_secs_f64(),
            last,
            best,
        })
    }
}

/// A prepared run of some network, as the binary and the benchmark runner drive it without
/// knowing which network it is.
pub trait Trainer {
    /// The shared settings and output paths.
    fn run_config(&self) -> &Run;
    /// What trains (`teacher`, `student-dist-cont`, `aod-net`, …), for messages.
    fn label(&self) -> String;
    /// Trains (see [`Run::run`]).
    fn train(
        &self,
        start: Start,
        stop_after: Option<usize>,
        on_step: &mut dyn FnMut(&StepLog),
    ) -> Result<Summary, Box<dyn std::error::Error + Send + Sync>>;
}
