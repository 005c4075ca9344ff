//! Training from a TOML config: the teacher or any student variant, AdamW with step decay (the
//! paper) or one-cycle (RAFT-Stereo), global-norm gradient clipping, checkpoints with the
//! optimizer state so `--resume` continues exactly, and a CSV log of every loss term.

use crate::checkpoint::{self, Kind, Meta, Network};
use crate::config::RaftStereoConfig;
use crate::data::{AugmentConfig, DataConfig, Pool, Sampler, fog_plan};
use crate::error::CfdError;
use crate::loss::SequenceWeights;
use crate::model::RaftStereo;
use crate::student::{LossTerms, LossWeights, Stage, student_losses, teacher_loss};
use crate::teacher::{ContextSource, Teacher};
use burn::module::{Module, ModuleVisitor, Param};
use burn::optim::{AdamWConfig, GradientsParams, ModuleOptimizer};
use burn::prelude::*;
use fogsynth::FogSpec;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// `[loss]`
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LossConfig {
    /// `plain` (the paper, γ = 0.95) or `raft-adjusted` (RAFT-Stereo's code, γ = 0.9).
    #[serde(default = "default_sequence")]
    pub sequence: String,
    pub gamma: Option<f64>,
    /// Ground truth at or above this is not supervised (RAFT-Stereo: 700).
    pub max_disp: Option<f32>,
    #[serde(default = "default_lambda")]
    pub lambda_dist: f64,
    #[serde(default = "default_lambda")]
    pub lambda_cont: f64,
    #[serde(default = "default_margin")]
    pub margin: f64,
}

fn default_sequence() -> String {
    "plain".into()
}
fn default_lambda() -> f64 {
    0.1
}
fn default_margin() -> f64 {
    1.0
}

impl Default for LossConfig {
    fn default() -> Self {
        toml::from_str("").expect("defaults parse")
    }
}

impl LossConfig {
    fn weights(&self) -> Result<LossWeights, CfdError> {
        let sequence = match self.sequence.as_str() {
            "plain" => SequenceWeights::Plain {
                gamma: self.gamma.unwrap_or(0.95),
            },
            "raft-adjusted" => SequenceWeights::RaftAdjusted {
                gamma: self.gamma.unwrap_or(0.9),
            },
            o => {
                return Err(CfdError::Config(format!(
                    "loss.sequence = {o:?}: plain or raft-adjusted"
                )));
            }
        };
        Ok(LossWeights {
            sequence,
            lambda_dist: self.lambda_dist,
            lambda_cont: self.lambda_cont,
            margin: self.margin,
        })
    }
}

/// `[optim]`
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OptimConfig {
    #[serde(default = "default_lr")]
    pub lr: f64,
    #[serde(default = "default_wd")]
    pub weight_decay: f64,
    #[serde(default = "default_eps")]
    pub epsilon: f64,
    /// `step` (multiply by `decay` every `decay_every` steps; the paper), `one-cycle`
    /// (RAFT-Stereo: linear warm-up over `pct_start`, linear decay) or `constant`.
    #[serde(default = "default_schedule")]
    pub schedule: String,
    pub decay_every: Option<usize>,
    #[serde(default = "default_decay")]
    pub decay: f64,
    #[serde(default = "default_pct")]
    pub pct_start: f64,
    /// Global gradient-norm clip (RAFT-Stereo: 1.0); 0 disables.
    #[serde(default = "default_clip")]
    pub clip: f64,
}

fn default_lr() -> f64 {
    4e-4
}
fn default_wd() -> f64 {
    1e-5
}
fn default_eps() -> f64 {
    1e-8
}
fn default_schedule() -> String {
    "step".into()
}
fn default_decay() -> f64 {
    0.5
}
fn default_pct() -> f64 {
    0.01
}
fn default_clip() -> f64 {
    1.0
}

impl Default for OptimConfig {
    fn default() -> Self {
        toml::from_str("").expect("defaults parse")
    }
}

impl OptimConfig {
    /// Learning rate of step `step` (0-based) of `total`.
    pub fn lr_at(&self, step: usize, total: usize) -> f64 {
        match self.schedule.as_str() {
            "step" => {
                let every = self.decay_every.unwrap_or((total / 2).max(1));
                self.lr * self.decay.powi((step / every.max(1)) as i32)
            }
            "one-cycle" => {
                // PyTorch OneCycleLR, linear annealing, over total + 100 steps as RAFT-Stereo
                // sets it: from lr/25 up to lr at pct_start, then down to lr/25/1e4.
                let n = (total + 100) as f64;
                let (lo, hi) = (self.lr / 25.0, self.lr);
                let end = lo / 1e4;
                let up = self.pct_start * n - 1.0;
                let s = step as f64;
                if s <= up {
                    lo + (hi - lo) * (s / up.max(1e-9))
                } else {
                    hi + (end - hi) * ((s - up) / (n - 1.0 - up))
                }
            }
            _ => self.lr,
        }
    }

    fn validate(&self) -> Result<(), CfdError> {
        if !["step", "one-cycle", "constant"].contains(&self.schedule.as_str()) {
            return Err(CfdError::Config(format!(
                "optim.schedule = {:?}: step, one-cycle or constant",
                self.schedule
            )));
        }
        if !(self.lr > 0.0 && self.lr.is_finite()) {
            return Err(CfdError::Config("optim.lr must be positive".into()));
        }
        Ok(())
    }
}

/// A whole training config file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    /// `teacher`, `student-c`, `student-f`, `student-mix`, `student-dist`, `student-cont`,
    /// `student-dist-cont`, or `raft-stereo` (plain RAFT-Stereo on clean pairs).
    pub stage: String,
    #[serde(default = "default_steps")]
    pub steps: usize,
    #[serde(default = "default_batch")]
    pub batch: usize,
    #[serde(default)]
    pub seed: u64,
    /// GRU iterations while training (default: the network's).
    pub iters: Option<usize>,
    #[serde(default = "default_every")]
    pub checkpoint_every: usize,
    /// The teacher's weights, for the distilling students.
    pub teacher: Option<PathBuf>,
    /// Start from these weights (a `.cfd` of the same configuration, or an official `.pth`).
    pub init: Option<PathBuf>,
    /// `cpu` (default), `ndarray`, `wgpu`, `cuda`.
    pub device: Option<String>,
    /// The network: `preset` plus any field of the configuration to override, and the
    /// teacher's `teacher_context` / `separate_converters`.
    #[serde(default)]
    pub model: toml::Table,
    #[serde(default)]
    pub loss: LossConfig,
    #[serde(default)]
    pub optim: OptimConfig,
    #[serde(default)]
    pub data: DataConfig,
    #[serde(default)]
    pub augment: AugmentConfig,
    /// Fog rendered on the fly (absent: the data's own foggy images, or none).
    pub fog: Option<FogSpec>,
}

fn default_steps() -> usize {
    1000
}
fn default_batch() -> usize {
    2
}
fn default_every() -> usize {
    500
}

/// The network a `[model]` table describes.
pub struct ModelChoice {
    pub network: RaftStereoConfig,
    pub teacher_context: ContextSource,
    pub separate_converters: bool,
}

/// Builds the network configuration of a `[model]` table: a preset, then overrides.
pub fn model_choice(table: &toml::Table) -> Result<ModelChoice, CfdError> {
    let mut t = table.clone();
    let take_str = |t: &mut toml::Table, k: &str| -> Result<Option<String>, CfdError> {
        match t.remove(k) {
            None => Ok(None),
            Some(toml::Value::String(s)) => Ok(Some(s)),
            Some(v) => Err(CfdError::Config(format!(
                "model.{k} = {v}: expected a string"
            ))),
        }
    };
    let preset = take_str(&mut t, "preset")?.unwrap_or_else(|| "tiny".into());
    let base = RaftStereoConfig::preset(&preset).ok_or_else(|| {
        CfdError::Config(format!(
            "model.preset = {preset:?} (known: {})",
            crate::config::PRESETS.join(", ")
        ))
    })?;
    let teacher_context = match take_str(&mut t, "teacher_context")?.as_deref() {
        None | Some("clean") => ContextSource::Clean,
        Some("fog") => ContextSource::Fog,
        Some(o) => {
            return Err(CfdError::Config(format!(
                "model.teacher_context = {o:?}: clean or fog"
            )));
        }
    };
    let separate_converters = match t.remove("separate_converters") {
        None => false,
        Some(toml::Value::Boolean(b)) => b,
        Some(v) => {
            return Err(CfdError::Config(format!(
                "model.separate_converters = {v}: expected true or false"
            )));
        }
    };
    let mut json = serde_json::to_value(&base).map_err(|e| CfdError::Config(e.to_string()))?;
    let obj = json
        .as_object_mut()
        .ok_or_else(|| CfdError::Config("network config is not a table".into()))?;
    for (k, v) in t {
        if !obj.contains_key(&k) {
            let mut keys: Vec<&String> = obj.keys().collect();
            keys.sort();
            return Err(CfdError::Config(format!(
                "unknown key model.{k} (known: preset, teacher_context, separate_converters, {})",
                keys.iter()
                    .map(|s| s.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
        let jv = serde_json::to_value(v).map_err(|e| CfdError::Config(e.to_string()))?;
        obj.insert(k, jv);
    }
    let network: RaftStereoConfig =
        serde_json::from_value(json).map_err(|e| CfdError::Config(format!("model: {e}")))?;
    network.validate().map_err(CfdError::Config)?;
    Ok(ModelChoice {
        network,
        teacher_context,
        separate_converters,
    })
}

/// Parses a config file with `KEY=VALUE` overrides (dotted keys reach into tables: `optim.lr=1e-3`,
/// values in TOML syntax, bare words taken as strings); unknown keys and bad values are errors
/// naming the file. Returns the config and the text its hash is taken of.
pub fn read_config(path: &Path, sets: &[String]) -> Result<(TrainConfig, String), CfdError> {
    let text = std::fs::read_to_string(path).map_err(|e| CfdError::File {
        path: path.to_path_buf(),
        source: e,
    })?;
    let fail = |reason: String| CfdError::ConfigFile {
        path: path.to_path_buf(),
        reason,
    };
    let mut table: toml::Table = toml::from_str(&text).map_err(|e| fail(e.to_string()))?;
    let mut hashed = text.clone();
    for set in sets {
        let (key, value) = set
            .split_once('=')
            .ok_or_else(|| fail(format!("--set {set:?} is not KEY=VALUE")))?;
        let value: toml::Value = toml::from_str::<toml::Table>(&format!("v = {value}"))
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| toml::Value::String(value.to_string()));
        let mut parts: Vec<&str> = key.trim().split('.').collect();
        let last = parts.pop().unwrap_or_default();
        let mut t = &mut table;
        for p in parts {
            t = t
                .entry(p)
                .or_insert_with(|| toml::Value::Table(Default::default()))
                .as_table_mut()
                .ok_or_else(|| fail(format!("--set {key}: {p} is not a table")))?;
        }
        t.insert(last.to_string(), value);
        hashed.push_str(&format!("\n# --set {set}"));
    }
    let cfg = TrainConfig::deserialize(table).map_err(|e| fail(e.to_string()))?;
    Ok((cfg, hashed))
}

/// One logged step.
#[derive(Clone, Debug, PartialEq)]
pub struct StepLog {
    pub step: usize,
    pub lr: f64,
    pub total: f32,
    pub disp_clean: Option<f32>,
    pub disp_fog: Option<f32>,
    pub dist: Option<f32>,
    pub cont: Option<f32>,
    /// End-point error of the last iteration on the trained domains, px.
    pub epe: f32,
    pub ms: f64,
}

const LOG_HEADER: &str = "step,lr,total,disp_clean,disp_fog,dist,cont,epe,ms";

impl StepLog {
    pub fn csv(&self) -> String {
        let o = |v: Option<f32>| v.map(|x| format!("{x:.6}")).unwrap_or_default();
        format!(
            "{},{:.8},{:.6},{},{},{},{},{:.6},{:.1}",
            self.step,
            self.lr,
            self.total,
            o(self.disp_clean),
            o(self.disp_fog),
            o(self.dist),
            o(self.cont),
            self.epe,
            self.ms
        )
    }
}

/// How a run treats what its output folder already holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Start {
    /// A new run; an earlier run's files in the folder are an error (never replaced silently).
    Fresh,
    /// Continue from the checkpoint, which must exist.
    Resume,
    /// Delete an earlier run's checkpoint, weights and log, then start anew.
    Overwrite,
    /// Continue when there is a checkpoint, else start anew (the benchmark runner's cache).
    ResumeOrFresh,
}

/// What a finished run left behind.
#[derive(Clone, Debug)]
pub struct Summary {
    pub weights: PathBuf,
    pub steps_run: usize,
    pub resumed_from: usize,
    pub seconds: f64,
    pub last: Option<StepLog>,
}

/// Resolves a path of the config relative to the config file's folder.
fn resolve(base: &Path, p: &Path) -> PathBuf {
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        base.join(p)
    }
}

struct SqNorm<'a> {
    grads: &'a GradientsParams,
    total: Option<Tensor<1>>,
}

impl ModuleVisitor for SqNorm<'_> {
    fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
        if let Some(g) = self.grads.get::<D>(p.id) {
            let s = g.square().sum();
            self.total = Some(match self.total.take() {
                Some(t) => t + s,
                None => s,
            });
        }
    }
}

struct Scale<'a> {
    grads: &'a mut GradientsParams,
    factor: f64,
}

impl ModuleVisitor for Scale<'_> {
    fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
        if let Some(g) = self.grads.remove::<D>(p.id) {
            self.grads.register(p.id, g.mul_scalar(self.factor));
        }
    }
}

/// Scales all gradients so their joint L2 norm is at most `max` (torch's clip_grad_norm_).
/// Returns the norm before clipping.
pub fn clip_global_norm<M: Module>(model: &M, grads: &mut GradientsParams, max: f64) -> f64 {
    let mut v = SqNorm { grads, total: None };
    model.visit(&mut v);
    let norm = v
        .total
        .map(|t| f64::from(t.into_scalar::<f32>()).sqrt())
        .unwrap_or(0.0);
    if max > 0.0 && norm > max {
        model.visit(&mut Scale {
            grads,
            factor: max / (norm + 1e-6),
        });
    }
    norm
}

fn scalar(t: &Tensor<1>) -> f32 {
    t.clone().into_scalar()
}

fn epe(last: Tensor<4>, disp: &[f32], valid: &[f32]) -> f32 {
    let v: Vec<f32> = last.into_data().try_to_vec().unwrap_or_default();
    let n = disp.len();
    let (mut s, mut c) = (0.0f64, 0.0f64);
    for (i, p) in v.iter().enumerate() {
        let k = i % n.max(1);
        if valid[k] > 0.0 {
            s += f64::from((p - disp[k]).abs());
            c += 1.0;
        }
    }
    if c > 0.0 { (s / c) as f32 } else { f32::NAN }
}

/// A prepared training run.
pub struct Trainer {
    pub cfg: TrainConfig,
    pub stage: Stage,
    pub choice: ModelChoice,
    pub out: PathBuf,
    config_sha: String,
    base: PathBuf,
}

impl Trainer {
    /// Checks the config (before any data is loaded or time spent).
    pub fn new(config_path: &Path, out: &Path, sets: &[String]) -> Result<Self, CfdError> {
        let (cfg, text) = read_config(config_path, sets)?;
        let base = config_path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        let ctx = |e: CfdError| match e {
            CfdError::Config(reason) => CfdError::ConfigFile {
                path: config_path.to_path_buf(),
                reason,
            },
            o => o,
        };
        Self::from_parts(cfg, &text, base, out).map_err(ctx)
    }

    /// The same from an in-memory config (paths relative to `base`).
    pub fn from_parts(
        cfg: TrainConfig,
        text: &str,
        base: PathBuf,
        out: &Path,
    ) -> Result<Self, CfdError> {
        let stage = if cfg.stage == "raft-stereo" {
            Stage::parse("student-c")
        } else {
            Stage::parse(&cfg.stage)
        }
        .ok_or_else(|| {
            CfdError::Config(format!(
                "stage = {:?} (known: raft-stereo, {})",
                cfg.stage,
                crate::student::STAGES.join(", ")
            ))
        })?;
        let choice = model_choice(&cfg.model)?;
        cfg.optim.validate()?;
        cfg.loss.weights()?;
        if cfg.batch == 0 || cfg.steps == 0 {
            return Err(CfdError::Config(
                "batch and steps must be at least 1".into(),
            ));
        }
        if stage.needs_teacher() && cfg.teacher.is_none() {
            return Err(CfdError::Config(format!(
                "stage {} distils: give teacher = \"…/model.cfd\"",
                cfg.stage
            )));
        }
        if choice.network.shared_backbone && cfg.stage != "raft-stereo" {
            return Err(CfdError::Config(
                "shared_backbone is supported for plain RAFT-Stereo only".into(),
            ));
        }
        let [h, w] = cfg.augment.crop;
        let m = choice.network.factor();
        if h % m != 0 || w % m != 0 {
            return Err(CfdError::Config(format!(
                "augment.crop {h}x{w} must be a multiple of {m} for this network"
            )));
        }
        let mut hasher = Sha256::new();
        hasher.update(text.as_bytes());
        let config_sha: String = hasher
            .finalize()
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect();
        Ok(Trainer {
            cfg,
            stage,
            choice,
            out: out.to_path_buf(),
            config_sha,
            base,
        })
    }

    fn meta(&self, step: usize) -> Meta {
        Meta {
            format: crate::checkpoint::FORMAT,
            kind: match self.stage {
                Stage::Teacher => Kind::Teacher,
                Stage::Student(_) => Kind::Student,
            },
            stage: self.cfg.stage.clone(),
            network: self.choice.network.clone(),
            teacher_context: self.choice.teacher_context,
            separate_converters: self.choice.separate_converters,
            step,
            seed: self.cfg.seed,
            config_sha256: self.config_sha.clone(),
        }
    }

    /// The resumable checkpoint, the exported weights and the log.
    pub fn checkpoint_path(&self) -> PathBuf {
        self.out.join("checkpoint.cfd")
    }
    pub fn weights_path(&self) -> PathBuf {
        self.out.join("model.cfd")
    }
    pub fn log_path(&self) -> PathBuf {
        self.out.join("log.csv")
    }

    /// The files of an earlier run in `out` (checkpoint, weights, log) that exist.
    pub fn existing_outputs(&self) -> Vec<PathBuf> {
        [self.checkpoint_path(), self.weights_path(), self.log_path()]
            .into_iter()
            .filter(|p| p.exists())
            .collect()
    }

    /// Checks `start` against what `out` holds, and clears an earlier run for
    /// [`Start::Overwrite`] (so that a kill right after cannot leave its checkpoint to resume).
    fn prepare_out(&self, start: Start) -> Result<bool, CfdError> {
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
            Start::Fresh if !existing.is_empty() => Err(CfdError::Output {
                path: self.out.clone(),
                reason: format!(
                    "already holds a training run ({}); pass --resume to continue it, \
                     --overwrite to replace it, or choose another --out",
                    names()
                ),
            }),
            Start::Resume if !has_checkpoint => Err(CfdError::Output {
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
                    std::fs::remove_file(p).map_err(|e| CfdError::File {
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

    /// Trains. `start` says whether to continue from `checkpoint.cfd`; `stop_after` ends the
    /// run after that many steps of this invocation (as an interruption would) without
    /// exporting the weights.
    pub fn run(
        &self,
        start: Start,
        stop_after: Option<usize>,
        on_step: &mut dyn FnMut(&StepLog),
    ) -> Result<Summary, CfdError> {
        let device = crate::device::device(self.cfg.device.as_deref().unwrap_or("cpu"))?;
        let iters = self.cfg.iters.unwrap_or(self.choice.network.iters);
        let weights = self.cfg.loss.weights()?;
        let teacher = match (&self.cfg.teacher, self.stage.needs_teacher()) {
            (Some(p), true) => {
                let p = resolve(&self.base, p);
                let l = checkpoint::load(&p, &device)?;
                match l.network {
                    Network::Teacher(t) => Some(t),
                    Network::Student(_) => {
                        return Err(CfdError::Weights {
                            path: p,
                            reason: "holds a student, not a teacher".into(),
                        });
                    }
                }
            }
            _ => None,
        };
        let mut data = self.cfg.data.clone();
        for p in [&mut data.root, &mut data.fog_root].into_iter().flatten() {
            *p = resolve(&self.base, p);
        }
        let sampler = Sampler {
            pool: Pool::load(&data)?,
            fog: fog_plan(self.cfg.fog.as_ref(), self.cfg.seed)?,
            augment: self.cfg.augment.clone(),
            batch: self.cfg.batch,
            seed: self.cfg.seed,
            max_disp: self.cfg.loss.max_disp,
        };
        if sampler.fog.is_none()
            && sampler.pool.items.iter().any(|i| i.fog.is_none())
            && !matches!(self.stage, Stage::Student(v) if !v.fog && !v.dist && !v.cont)
        {
            return Err(CfdError::Config(format!(
                "stage {} trains on foggy pairs: add a [fog] table or data.fog_root",
                self.cfg.stage
            )));
        }
        // Only once the config, teacher and data are known to work is the folder touched.
        let resume = self.prepare_out(start)?;
        std::fs::create_dir_all(&self.out).map_err(|e| CfdError::File {
            path: self.out.clone(),
            source: e,
        })?;

        // Initial state: a checkpoint to resume, given weights, or a seeded initialisation.
        device.seed(self.cfg.seed);
        let meta0 = self.meta(0);
        let (network, optim_record, start) = if resume {
            let l = checkpoint::load(&self.checkpoint_path(), &device)?;
            if l.meta.config_sha256 != self.config_sha {
                return Err(CfdError::Weights {
                    path: self.checkpoint_path(),
                    reason: "was written under a different config; resume with the same config or start a new --out".into(),
                });
            }
            (l.network, l.optimizer, l.meta.step)
        } else {
            let net = Network::init(&meta0, &device);
            let net = match &self.cfg.init {
                Some(p) => crate::inference::init_from(net, &resolve(&self.base, p), &device)?,
                None => net,
            };
            (net, None, 0)
        };
        let mut log = open_log(&self.log_path(), start)?;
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
        let mut ctx = Ctx {
            trainer: self,
            sampler: &sampler,
            optim: &mut optim,
            ad: &ad,
            device: &device,
            log: &mut log,
            on_step,
            last: &mut last,
            weights,
            iters,
        };
        let network = match network {
            Network::Teacher(t) => {
                let t = ctx.run_loop(t.fork(&ad).train(), start, end, |m, q, tgt, _hb| {
                    teacher_loss(m, q, tgt, &weights, iters)
                })?;
                Network::Teacher(t)
            }
            Network::Student(s) => {
                let Stage::Student(variant) = self.stage else {
                    return Err(CfdError::Config(
                        "a teacher stage needs teacher weights".into(),
                    ));
                };
                let device2 = device.clone();
                let s = ctx.run_loop(s.fork(&ad).train(), start, end, |m, q, tgt, hb| {
                    let fused = teacher.as_ref().map(|t| {
                        let tf = t.fused_features(&hb.quad(&device2));
                        Tensor::from_data(tf.into_data(), &q.clean_left.device())
                    });
                    student_losses(m, q, tgt, variant, fused, &weights, iters)
                })?;
                Network::Student(s)
            }
        };
        let finished = end >= total_steps;
        if finished {
            checkpoint::save(&self.weights_path(), &self.meta(end), network, None)?;
        }
        Ok(Summary {
            weights: self.weights_path(),
            steps_run: end - start,
            resumed_from: start,
            seconds: started.elapsed().as_secs_f64(),
            last,
        })
    }
}

struct Ctx<'a> {
    trainer: &'a Trainer,
    sampler: &'a Sampler,
    optim: &'a mut ModuleOptimizer,
    ad: &'a Device,
    device: &'a Device,
    log: &'a mut std::fs::File,
    on_step: &'a mut dyn FnMut(&StepLog),
    last: &'a mut Option<StepLog>,
    weights: LossWeights,
    iters: usize,
}

impl Ctx<'_> {
    fn run_loop<M, F>(
        &mut self,
        mut model: M,
        start: usize,
        end: usize,
        loss: F,
    ) -> Result<M, CfdError>
    where
        M: Module + Clone,
        F: Fn(
            &M,
            &crate::teacher::Quad,
            &crate::student::Target,
            &crate::data::HostBatch,
        ) -> LossTerms,
        Network: From<M>,
    {
        let _ = (self.weights, self.iters);
        let t = self.trainer;
        for step in start..end {
            let t0 = Instant::now();
            let hb = self.sampler.batch(step)?;
            let q = hb.quad(self.ad);
            let tgt = hb.target(self.ad);
            let lr = t.cfg.optim.lr_at(step, t.cfg.steps);
            let optim = &mut *self.optim;
            // A backend that cannot run an op panics inside burn; that becomes an error naming
            // the device and the step, and the last checkpoint stays as it was.
            let stepped = std::panic::catch_unwind(std::panic::AssertUnwindSafe(
                || -> Result<(M, StepLog), CfdError> {
                    let terms = loss(&model, &q, &tgt, &hb);
                    let rec = StepLog {
                        step: step + 1,
                        lr,
                        total: scalar(&terms.total),
                        disp_clean: terms.disp_clean.as_ref().map(scalar),
                        disp_fog: terms.disp_fog.as_ref().map(scalar),
                        dist: terms.dist.as_ref().map(scalar),
                        cont: terms.cont.as_ref().map(scalar),
                        epe: epe(terms.last.clone().detach(), &hb.disp, &hb.valid),
                        ms: 0.0,
                    };
                    if !rec.total.is_finite() {
                        return Err(CfdError::Data(format!(
                            "the loss became {} at step {} (lower optim.lr?)",
                            rec.total,
                            step + 1
                        )));
                    }
                    let mut grads = GradientsParams::from_grads(terms.total.backward(), &model);
                    clip_global_norm(&model, &mut grads, t.cfg.optim.clip);
                    Ok((optim.step(lr, model, grads), rec))
                },
            ));
            let (stepped_model, rec) = match stepped {
                Ok(r) => r?,
                Err(payload) => {
                    let why = payload
                        .downcast_ref::<String>()
                        .cloned()
                        .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
                        .unwrap_or_else(|| "unknown panic".into());
                    return Err(CfdError::Device(
                        t.cfg.device.clone().unwrap_or_else(|| "cpu".into()),
                        format!("the backend failed in training step {}: {why}", step + 1),
                    ));
                }
            };
            model = stepped_model;
            let rec = StepLog {
                ms: t0.elapsed().as_secs_f64() * 1000.0,
                ..rec
            };
            writeln!(self.log, "{}", rec.csv()).map_err(|e| CfdError::File {
                path: t.log_path(),
                source: e,
            })?;
            (self.on_step)(&rec);
            *self.last = Some(rec);
            let done = step + 1;
            if done % t.cfg.checkpoint_every.max(1) == 0 || done == end {
                let _ = self.device;
                checkpoint::save(
                    &t.checkpoint_path(),
                    &t.meta(done),
                    Network::from(model.valid()),
                    Some(self.optim),
                )?;
            }
        }
        Ok(model)
    }
}

impl From<Teacher> for Network {
    fn from(t: Teacher) -> Self {
        Network::Teacher(t)
    }
}

impl From<RaftStereo> for Network {
    fn from(s: RaftStereo) -> Self {
        Network::Student(s)
    }
}

/// Opens the log for appending, keeping only the rows of steps before `start` (a resumed run
/// continues the log exactly where its checkpoint was taken).
fn open_log(path: &Path, start: usize) -> Result<std::fs::File, CfdError> {
    let ferr = |e| CfdError::File {
        path: path.to_path_buf(),
        source: e,
    };
    let mut keep = vec![LOG_HEADER.to_string()];
    if start > 0
        && let Ok(text) = std::fs::read_to_string(path)
    {
        keep.extend(
            text.lines()
                .skip(1)
                .filter(|l| {
                    l.split(',')
                        .next()
                        .and_then(|s| s.parse::<usize>().ok())
                        .is_some_and(|s| s <= start)
                })
                .map(str::to_string),
        );
    }
    let mut f = std::fs::File::create(path).map_err(ferr)?;
    for l in keep {
        writeln!(f, "{l}").map_err(ferr)?;
    }
    Ok(f)
}
