//! CFDNet's training configs on the shared loop (`crates/train`): the `stage`, `[model]` and
//! `[loss]` keys, their checks, and the [`Trainer`] that hands a run to [`crate::task`].

use crate::checkpoint::{self, Kind, Meta, Network};
use crate::config::RaftStereoConfig;
use crate::error::CfdError;
use crate::loss::SequenceWeights;
use crate::student::{LossWeights, Stage};
use crate::task::CfdTask;
use crate::teacher::ContextSource;
use ::train::{Run, RunConfig, TrainError};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

pub use ::train::{Start, StepLog, Summary, Values};

/// The trainable stages: the rows of Table I and plain RAFT-Stereo on clean pairs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum StageName {
    /// A row of Table I (a [`STAGES`](crate::student::STAGES) name).
    Table(Stage),
    /// `raft-stereo`: plain RAFT-Stereo on clean pairs, trained as `student-c` is.
    RaftStereo,
}

impl StageName {
    /// What the run trains (`student-c` for plain RAFT-Stereo).
    pub fn stage(self) -> Stage {
        match self {
            StageName::Table(st) => st,
            StageName::RaftStereo => Stage::parse("student-c").expect("a stage"),
        }
    }
}

impl TryFrom<String> for StageName {
    type Error = CfdError;
    fn try_from(s: String) -> Result<Self, CfdError> {
        if s == "raft-stereo" {
            return Ok(StageName::RaftStereo);
        }
        match Stage::parse(&s) {
            Some(st) => Ok(StageName::Table(st)),
            None => Err(CfdError::UnknownStage { stage: s }),
        }
    }
}

impl From<StageName> for String {
    fn from(s: StageName) -> String {
        s.to_string()
    }
}

impl std::fmt::Display for StageName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let stage = match self {
            StageName::RaftStereo => return f.write_str("raft-stereo"),
            StageName::Table(st) => *st,
        };
        let name = crate::student::STAGES
            .iter()
            .find(|n| Stage::parse(n) == Some(stage))
            .copied()
            .unwrap_or("student");
        f.write_str(name)
    }
}

/// How the iterations of the sequence loss are weighted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SequenceKind {
    /// γ^(N−i), γ = 0.95 (the paper).
    #[default]
    Plain,
    /// RAFT-Stereo's code: γ adjusted to the iteration count, γ = 0.9.
    RaftAdjusted,
}

/// `[loss]`
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LossConfig {
    /// How the iterations' losses are weighted.
    #[serde(default)]
    pub sequence: SequenceKind,
    /// The decay γ; when absent 0.95 for `plain`, 0.9 for `raft-adjusted`.
    pub gamma: Option<f64>,
    /// Ground truth at or above this is not supervised (RAFT-Stereo: 700).
    pub max_disp: Option<f32>,
    /// λ1, the weight of L_dist in the total (default 0.1).
    #[serde(default = "default_lambda")]
    pub lambda_dist: f64,
    /// λ2, the weight of L_cont in the total (default 0.1).
    #[serde(default = "default_lambda")]
    pub lambda_cont: f64,
    /// m, the triplet loss's margin on the feature distance D (default 1.0).
    #[serde(default = "default_margin")]
    pub margin: f64,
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
    fn weights(&self) -> LossWeights {
        let sequence = match self.sequence {
            SequenceKind::Plain => SequenceWeights::Plain {
                gamma: self.gamma.unwrap_or(0.95),
            },
            SequenceKind::RaftAdjusted => SequenceWeights::RaftAdjusted {
                gamma: self.gamma.unwrap_or(0.9),
            },
        };
        LossWeights {
            sequence,
            lambda_dist: self.lambda_dist,
            lambda_cont: self.lambda_cont,
            margin: self.margin,
        }
    }
}

/// CFDNet's keys of a training config; `crates/train` reads the others.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CfdConfig {
    /// `teacher`, `student-c`, `student-f`, `student-mix`, `student-dist`, `student-cont`,
    /// `student-dist-cont`, or `raft-stereo` (plain RAFT-Stereo on clean pairs).
    pub stage: StageName,
    /// GRU iterations while training (default: the network's).
    pub iters: Option<usize>,
    /// The teacher's weights, for the distilling students.
    pub teacher: Option<PathBuf>,
    /// The network: `preset` plus any field of the configuration to override, and the
    /// teacher's `teacher_context` / `separate_converters`.
    #[serde(default)]
    pub model: toml::Table,
    /// `[loss]`; every key has a default, so the table may be left out.
    #[serde(default)]
    pub loss: LossConfig,
}

/// The network a `[model]` table describes.
pub(crate) struct ModelChoice {
    pub network: RaftStereoConfig,
    pub teacher_context: ContextSource,
    pub separate_converters: bool,
}

/// Builds the network configuration of a `[model]` table: a preset, then overrides.
pub(crate) fn model_choice(table: &toml::Table) -> Result<ModelChoice, CfdError> {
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
    let mut json = serde_json::to_value(&base).map_err(CfdError::ConfigJson)?;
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
        let jv = serde_json::to_value(v).map_err(CfdError::ConfigJson)?;
        obj.insert(k, jv);
    }
    let network: RaftStereoConfig = serde_json::from_value(json).map_err(CfdError::ModelKeys)?;
    network.validate().map_err(CfdError::InvalidConfig)?;
    Ok(ModelChoice {
        network,
        teacher_context,
        separate_converters,
    })
}

/// A prepared training run: the shared loop's settings and CFDNet's.
pub struct Trainer {
    pub(crate) run: Run,
    pub(crate) net: CfdConfig,
    pub(crate) choice: ModelChoice,
}

fn config_error(e: impl std::fmt::Display) -> TrainError {
    TrainError::Config(e.to_string())
}

impl Trainer {
    /// Checks the config (before any data is loaded or time spent); errors name the file.
    pub fn new(config_path: &Path, out: &Path, sets: &[String]) -> Result<Self, CfdError> {
        let text = ::train::read_config(config_path, sets)?;
        let base = config_path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        let in_file = |e: TrainError| match e {
            TrainError::Config(reason) => TrainError::ConfigFile {
                path: config_path.to_path_buf(),
                reason,
            },
            TrainError::RunKeys(source) => TrainError::in_config(config_path, source),
            o => o,
        };
        let (run, rest) = ::train::split(&text.table).map_err(in_file)?;
        let net = CfdConfig::deserialize(rest)
            .map_err(config_error)
            .map_err(in_file)?;
        Self::from_parts(run, net, &text.sha256(), base, out).map_err(|e| match e {
            CfdError::Config(reason) => CfdError::ConfigFile {
                path: config_path.to_path_buf(),
                reason,
            },
            o => o,
        })
    }

    /// The same from parsed parts (paths relative to `base`).
    pub fn from_parts(
        cfg: RunConfig,
        net: CfdConfig,
        config_sha256: &str,
        base: PathBuf,
        out: &Path,
    ) -> Result<Self, CfdError> {
        cfg.check()?;
        if let Some(n) = cfg.network.as_deref().filter(|n| *n != "cfdnet") {
            return Err(CfdError::Config(format!(
                "network = {n:?}: this config is not CFDNet's (fogbench train dispatches on it)"
            )));
        }
        let choice = model_choice(&net.model)?;
        let stage = net.stage.stage();
        if stage.needs_teacher() && net.teacher.is_none() {
            return Err(CfdError::Config(format!(
                "stage {} distils: give teacher = \"…/model.cfd\"",
                net.stage
            )));
        }
        if choice.network.shared_backbone && net.stage != StageName::RaftStereo {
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
        Ok(Trainer {
            run: Run {
                cfg,
                out: out.to_path_buf(),
                base,
                config_sha256: config_sha256.to_string(),
                labeler: None,
            },
            net,
            choice,
        })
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
        let device = crate::device::device(self.run.cfg.device.as_str())?;
        let stage = self.net.stage.stage();
        let teacher = match (&self.net.teacher, stage.needs_teacher()) {
            (Some(p), true) => {
                let p = self.run.resolve(p);
                match checkpoint::load(&p, &device)?.network {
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
        let task = CfdTask {
            meta: Meta {
                format: checkpoint::FORMAT,
                kind: match stage {
                    Stage::Teacher => Kind::Teacher,
                    Stage::Student(_) => Kind::Student,
                },
                stage: self.net.stage.to_string(),
                network: self.choice.network.clone(),
                teacher_context: self.choice.teacher_context,
                separate_converters: self.choice.separate_converters,
                step: 0,
                seed: self.run.cfg.seed,
                config_sha256: self.run.config_sha256.clone(),
            },
            stage,
            weights: self.net.loss.weights(),
            iters: self.net.iters.unwrap_or(self.choice.network.iters),
            max_disp: self.net.loss.max_disp,
            teacher,
            device,
        };
        Ok(self.run.run(&task, start, stop_after, on_step)?)
    }
}

impl ::train::Trainer for Trainer {
    fn run_config(&self) -> &Run {
        &self.run
    }
    fn label(&self) -> String {
        self.net.stage.to_string()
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stage_names_read_back_as_written() {
        for name in crate::student::STAGES.into_iter().chain(["raft-stereo"]) {
            let s = StageName::try_from(name.to_string()).unwrap();
            assert_eq!(s.to_string(), name);
        }
        let raft = StageName::try_from("raft-stereo".to_string()).unwrap();
        assert_eq!(raft, StageName::RaftStereo);
        // Plain RAFT-Stereo trains as student-c does, but keeps its own name.
        assert_eq!(raft.stage(), Stage::parse("student-c").unwrap());
        assert_ne!(
            StageName::try_from("student-c".to_string()).unwrap(),
            StageName::RaftStereo
        );
        assert!(StageName::try_from("pupil".to_string()).is_err());
    }
}
