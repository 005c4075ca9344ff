//! The keys every training run has (`steps`, `batch`, `seed`, `checkpoint_every`, `init`,
//! `device`, `[optim]`, `[data]`, `[augment]`, `[fog]`, `[validate]`), the reading of a config
//! file with `--set` overrides, and the split of the file into those keys and the network's own
//! (`stage`, `[model]`, `[loss]`, …), which the network's crate parses.

use crate::data::{AugmentConfig, DataConfig};
use crate::error::TrainError;
use crate::optim::OptimConfig;
use crate::validate::ValidateConfig;
use fogsynth::FogSpec;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The burn device a run trains on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DeviceName {
    /// burn-flex on the CPU.
    #[default]
    Cpu,
    /// burn's ndarray backend on the CPU (builds with the `ndarray` feature).
    Ndarray,
    /// wgpu's default adapter (builds with the `wgpu` feature).
    Wgpu,
    /// The first CUDA GPU (builds with the `cuda` feature).
    Cuda,
}

impl DeviceName {
    /// The name [`netcore::device::device`] takes.
    pub fn as_str(&self) -> &'static str {
        match self {
            DeviceName::Cpu => "cpu",
            DeviceName::Ndarray => "ndarray",
            DeviceName::Wgpu => "wgpu",
            DeviceName::Cuda => "cuda",
        }
    }
}

/// The keys of [`RunConfig`], which [`split`] takes out of a config file.
pub const RUN_KEYS: [&str; 14] = [
    "network",
    "steps",
    "batch",
    "seed",
    "checkpoint_every",
    "init",
    "device",
    "devices",
    "optim",
    "data",
    "augment",
    "fog",
    "validate",
    "adapt",
];

/// What every training run is configured with.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// Which network trains (`cfdnet` when absent, `aod-net`, `ffa-net`); the binary hands the
    /// config to that network's crate.
    pub network: Option<String>,
    /// Optimizer steps of the whole run, resumed ones included (default 1000).
    #[serde(default = "default_steps")]
    pub steps: usize,
    /// Samples per step, over all devices (default 2).
    #[serde(default = "default_batch")]
    pub batch: usize,
    /// Seeds the initialisation, the sample order, crops, jitter and the training fog.
    #[serde(default)]
    pub seed: u64,
    /// Steps between resumable checkpoints (default 500); the last step of each invocation
    /// writes one too.
    #[serde(default = "default_every")]
    pub checkpoint_every: usize,
    /// Start from these weights (the network says which files it reads).
    pub init: Option<PathBuf>,
    /// The device when `devices` is empty (default `cpu`).
    #[serde(default)]
    pub device: DeviceName,
    /// Data-parallel training: the batch split over these devices (`cpu`, `wgpu:0`, `cuda:1`,
    /// …), the gradients summed on the first one, one optimizer step there. Empty: `device`.
    #[serde(default)]
    pub devices: Vec<String>,
    /// `[optim]`: AdamW, the learning-rate schedule and clipping.
    #[serde(default)]
    pub optim: OptimConfig,
    /// `[data]`: the training pairs (default: 256 FlyingShapes scenes).
    #[serde(default)]
    pub data: DataConfig,
    /// `[augment]`: crop, jitter, scale and stretch, eraser, y-jitter (crate::augment).
    #[serde(default)]
    pub augment: AugmentConfig,
    /// Fog rendered on the fly (absent: the data's own foggy images, or none).
    pub fog: Option<FogSpec>,
    /// Scores on a held-out set every few steps (absent: no validation).
    pub validate: Option<ValidateConfig>,
    /// `[adapt]`: adaptation without ground truth (`fogbench adapt`): the self-supervised
    /// losses' weights (absent: the network's own supervised losses).
    pub adapt: Option<crate::adapt::AdaptConfig>,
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

impl RunConfig {
    /// Errs on settings no run can use (zero steps or batch, more devices than samples, a bad
    /// `[optim]` or `[validate]`).
    pub fn check(&self) -> Result<(), TrainError> {
        self.optim.check()?;
        self.augment.check().map_err(TrainError::Config)?;
        if self.batch == 0 || self.steps == 0 {
            return Err(TrainError::Config(
                "batch and steps must be at least 1".into(),
            ));
        }
        if let Some(v) = &self.validate {
            v.check()?;
        }
        if let Some(a) = &self.adapt {
            a.check().map_err(TrainError::Config)?;
        }
        // `--devices ","` splits into empty names, which are no device at all.
        if self.devices.iter().any(|d| d.trim().is_empty()) {
            return Err(TrainError::Config(format!(
                "devices: an empty device name in {:?}; give names such as cpu, wgpu:0, cuda:1",
                self.devices
            )));
        }
        if self.devices.len() > self.batch {
            return Err(TrainError::Config(format!(
                "devices: {} devices for a batch of {}; each device needs at least one sample",
                self.devices.len(),
                self.batch
            )));
        }
        Ok(())
    }
}

/// A config file read: the whole table after `--set`, and the text its hash is taken of.
pub struct ConfigText {
    /// Every key of the file, overrides applied: the run's and the network's.
    pub table: toml::Table,
    /// The file's text with one `# --set …` line per override appended.
    pub(crate) hashed: String,
}

impl ConfigText {
    /// SHA-256 of the config text and its overrides, hex (a checkpoint records it so that a run
    /// is resumed only under the config that started it).
    pub fn sha256(&self) -> String {
        stereo_io::hash::sha256_hex(&self.hashed)
    }
}

/// Parses a config file with `KEY=VALUE` overrides (dotted keys reach into tables: `optim.lr=1e-3`,
/// values in TOML syntax, bare words taken as strings); errors name the file.
pub fn read_config(path: &Path, sets: &[String]) -> Result<ConfigText, TrainError> {
    let text = stereo_io::bounded::read_text_bounded(path, stereo_io::bounded::CONFIG_CAP)
        .map_err(|e| TrainError::File {
            path: path.to_path_buf(),
            source: e,
        })?;
    let fail = |reason: String| TrainError::ConfigFile {
        path: path.to_path_buf(),
        reason,
    };
    let mut table: toml::Table =
        toml::from_str(&text).map_err(|e| TrainError::in_config(path, e))?;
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
    // A `fitted:FILE` fog preset draws from the file's rows: its content is part of the
    // config, so that a run is not resumed after the manifest was edited (the old and the new
    // distribution's draws would mix). Read as the preset reads it; an unreadable file is left
    // to the preset's own error.
    let mut fitted = Vec::new();
    fitted_presets(&toml::Value::Table(table.clone()), &mut fitted);
    for f in fitted {
        if let Ok(bytes) = stereo_io::bounded::read_bounded(Path::new(&f), 256 << 20) {
            let sha = stereo_io::hash::sha256_hex(&bytes);
            hashed.push_str(&format!("\n# fitted:{f} sha256 {sha}"));
        }
    }
    Ok(ConfigText { table, hashed })
}

/// Every `FILE` of a `fitted:FILE` string anywhere in `v`.
fn fitted_presets(v: &toml::Value, out: &mut Vec<String>) {
    match v {
        toml::Value::String(s) => {
            if let Some(f) = s.strip_prefix("fitted:") {
                out.push(f.to_string());
            }
        }
        toml::Value::Table(t) => t.values().for_each(|v| fitted_presets(v, out)),
        toml::Value::Array(a) => a.iter().for_each(|v| fitted_presets(v, out)),
        _ => {}
    }
}

/// Splits a config into [`RunConfig`] and the rest (the network's keys).
pub fn split(table: &toml::Table) -> Result<(RunConfig, toml::Table), TrainError> {
    let (mut run, mut rest) = (toml::Table::new(), toml::Table::new());
    for (k, v) in table {
        if RUN_KEYS.contains(&k.as_str()) {
            run.insert(k.clone(), v.clone());
        } else {
            rest.insert(k.clone(), v.clone());
        }
    }
    let run = RunConfig::deserialize(run).map_err(TrainError::RunKeys)?;
    Ok((run, rest))
}

/// The `[model]` table of a network's keys: its `preset` (default: the `network` name) and the
/// fields that override the preset's.
pub fn model_preset(
    network: &str,
    model: &toml::Table,
) -> Result<(String, toml::Table), TrainError> {
    let mut rest = model.clone();
    let preset = match rest.remove("preset") {
        None => network.to_string(),
        Some(toml::Value::String(s)) => s,
        Some(v) => return Err(TrainError::Config(format!("model.preset = {v}: a string"))),
    };
    Ok((preset, rest))
}

/// `base` with the fields of `overrides` in place of its own (a `[model]` table over a
/// preset); unknown fields are errors where the type denies them.
pub fn override_fields<C: Serialize + serde::de::DeserializeOwned>(
    base: &C,
    overrides: toml::Table,
) -> Result<C, TrainError> {
    let mut merged = toml::Table::try_from(base).map_err(TrainError::ConfigTable)?;
    merged.extend(overrides);
    C::deserialize(merged).map_err(TrainError::ModelKeys)
}
