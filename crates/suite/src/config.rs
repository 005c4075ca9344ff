//! The benchmark config (`fogbench bench CONFIG.toml`): datasets, fog conditions, visibility
//! sweeps, models, tables and figures. Every table is `deny_unknown_fields`, so a typo is an
//! error that names the key instead of a silently ignored setting.

use crate::error::{ConfigProblem, Result, SuiteError};
use crate::severity::{ScoresConfig, SeverityEntry};
use fogsynth::spec::FogSpec;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A `fogbench bench` config as parsed (docs/benchmark.md describes every key).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BenchConfig {
    /// Heading of the report and tables.
    #[serde(default)]
    pub title: Option<String>,
    /// Fog seed: each sample's fog depends on (seed, condition, sample id) only.
    #[serde(default)]
    pub seed: u64,
    /// The `[[dataset]]` tables: at least one, names unique.
    #[serde(default, rename = "dataset")]
    pub datasets: Vec<DatasetEntry>,
    /// The `[[condition]]` tables; a config needs these or a sweep.
    #[serde(default, rename = "condition")]
    pub conditions: Vec<ConditionEntry>,
    /// The `[[sweep]]` tables, each expanded into one condition per visibility.
    #[serde(default, rename = "sweep")]
    pub sweeps: Vec<SweepEntry>,
    /// The `[[severity]]` tables, each expanded into one condition per severity level
    /// (`NAME-s1` …); skipped when empty so older configs keep their hash.
    #[serde(default, rename = "severity", skip_serializing_if = "Vec::is_empty")]
    pub severities: Vec<SeverityEntry>,
    /// `[scores]`: the reference model of the corruption error.
    #[serde(default, skip_serializing_if = "ScoresConfig::is_default")]
    pub scores: ScoresConfig,
    /// The `[[model]]` tables: at least one, labels unique; one table row each (per seed).
    #[serde(default, rename = "model")]
    pub models: Vec<ModelEntry>,
    /// `[tables]`: the ablation table's rows.
    #[serde(default)]
    pub tables: TablesConfig,
    /// `[figures]`: the qualitative grids and the robustness curves.
    #[serde(default)]
    pub figures: FiguresConfig,
    /// `[output]`: whether the predictions are copied into the results folder.
    #[serde(default)]
    pub output: OutputConfig,
}

/// A dataset on disk (`root`, optional `layout`, `split`, `pass`) or generated FlyingShapes.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DatasetEntry {
    /// Label in tables and file names, unique; `[[sweep]]` and `figures.qualitative` refer to it.
    pub name: String,
    /// Folder on disk, relative to the run's base folder; exclusive with `flyingshapes`.
    #[serde(default)]
    pub root: Option<PathBuf>,
    /// Layout name (`kitti2015`, …) where detection should not decide.
    #[serde(default)]
    pub layout: Option<String>,
    /// Subset of the samples: a list file, `sceneflow-test`, `weather:fog45`, `first:N`.
    #[serde(default)]
    pub split: Option<String>,
    /// SceneFlow pass to read (`clean` or `final`).
    #[serde(default)]
    pub pass: Option<String>,
    /// Generate the dataset into the cache instead of reading `root`.
    #[serde(default)]
    pub flyingshapes: Option<FlyingShapesEntry>,
    /// Evaluation protocol (default: the layout's, see `fogbench eval --help`).
    #[serde(default)]
    pub protocol: Option<String>,
    /// Metric keys shown in the tables (default: the protocol's headline metrics).
    #[serde(default)]
    pub metrics: Option<Vec<String>>,
    /// Largest disparity a model should search (default: the layout's).
    #[serde(default)]
    pub max_disp: Option<usize>,
    /// Depth the fog is rendered from: `gt` (the dataset's disparity, default), or for sparse
    /// ground truth (KITTI) a dense map made by `edge-aware`, `background` or `model:SPEC`
    /// (the model's prediction, the GT kept where it exists), cached like the fog.
    #[serde(default)]
    pub depth: Option<String>,
    /// Per-condition fog replacing the condition's own for this dataset, e.g. the KITTI preset.
    #[serde(default)]
    pub fog: BTreeMap<String, FogSpec>,
    /// The visibility (m) of the real fog this dataset was recorded in (PixelAccurateDepth's
    /// `fog45` frames: 45). Datasets that say it form a table and a curve against visibility.
    #[serde(default)]
    pub visibility: Option<f64>,
}

/// FlyingShapes scenes made on the spot (`flyingshapes = {…}`); the settings key the cache.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FlyingShapesEntry {
    /// Scenes (stereo pairs) generated, at least 1.
    pub count: usize,
    /// In pixels, at least 32 (default 256).
    #[serde(default = "default_width")]
    pub width: usize,
    /// In pixels, at least 32 (default 160).
    #[serde(default = "default_height")]
    pub height: usize,
    /// Generator seed (the scenes), not the fog seed.
    #[serde(default)]
    pub seed: u64,
    /// Largest disparity of an object in pixels (default: the generator's, width / 5).
    #[serde(default)]
    pub max_disp: Option<f64>,
}

fn default_width() -> usize {
    256
}
fn default_height() -> usize {
    160
}

/// A column group of the tables: clean (no `fog`) or one fog condition.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConditionEntry {
    /// Column-group heading, unique among conditions and sweep points; mixed into the fog seed.
    pub name: String,
    /// None: the clean condition (the dataset's own images).
    #[serde(default)]
    pub fog: Option<FogSpec>,
}

/// A visibility sweep: one fog condition per visibility, for the robustness curves.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepEntry {
    /// Prefix of its conditions' names (`NAME=Vm`).
    #[serde(default = "default_sweep_name")]
    pub name: String,
    /// Visibilities in metres (β = ln 20 / V).
    pub visibility: Vec<f64>,
    /// Everything else of the fog (airlight, sky, calibration, …); no density here.
    #[serde(default)]
    pub fog: FogSpec,
    /// Datasets swept (default: all).
    #[serde(default)]
    pub datasets: Option<Vec<String>>,
}

fn default_sweep_name() -> String {
    "visibility".into()
}

/// A table row: a registered model (`sgm`, `dcp+sgm`, `cfdnet:W.cfd`, `preds:DIR`, `cmd:…`).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelEntry {
    /// Row label (default: the spec).
    #[serde(default)]
    pub name: Option<String>,
    /// Registry name with parameters; `{weights}` is replaced by `train.out/model.cfd` and
    /// `{base}` by the folder relative paths of the config are resolved against.
    pub spec: String,
    /// Train the weights first when `train.out/model.cfd` does not exist (resumable).
    #[serde(default)]
    pub train: Option<TrainEntry>,
}

/// `[model.train]`: a `fogbench train` run that makes the weights `{weights}` names.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainEntry {
    /// The training config, relative to the run's base folder.
    pub config: PathBuf,
    /// The training's output folder (relative likewise): the weights are its `model.cfd`, or
    /// `seed-S/model.cfd` with `seeds`.
    pub out: PathBuf,
    /// `KEY=VALUE` overrides of the training config, as `fogbench train --set` takes them.
    #[serde(default)]
    pub set: Vec<String>,
    /// Training seeds: one run per seed (`--set seed=S`, weights in `out/seed-S`), each scored
    /// as its own row; the ablation table shows their mean ± standard deviation.
    #[serde(default)]
    pub seeds: Vec<u64>,
}

/// `[tables]`: the models the ablation table shows; the other tables need no settings.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TablesConfig {
    /// Rows of the ablation table (model names), e.g. the seven Table I variants.
    #[serde(default)]
    pub ablation: Vec<String>,
}

/// `[figures]`: the qualitative grids and the robustness curves.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FiguresConfig {
    /// Samples drawn in a qualitative grid, as `DATASET/SAMPLE_ID`.
    #[serde(default)]
    pub qualitative: Vec<String>,
    /// The fog condition the grids show (default: the first foggy one).
    #[serde(default)]
    pub condition: Option<String>,
    /// The metric of the robustness curves (default: each dataset's first metric).
    #[serde(default)]
    pub robustness_metric: Option<String>,
}

/// `[output]`: what the results folder holds besides the tables, figures and report.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputConfig {
    /// Also write every prediction as `predictions/DATASET/CONDITION/MODEL/ID.pfm`.
    #[serde(default = "yes")]
    pub predictions: bool,
}

fn yes() -> bool {
    true
}

impl Default for OutputConfig {
    fn default() -> Self {
        OutputConfig { predictions: true }
    }
}

impl ModelEntry {
    pub(crate) fn label(&self) -> String {
        self.name.clone().unwrap_or_else(|| self.spec.clone())
    }
}

/// A file-system-safe name: letters, digits, `-`, `_`, `.`; anything else becomes `_`.
pub fn slug(s: &str) -> String {
    let out: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    let out = out.trim_matches('.').to_string();
    if out.is_empty() { "_".into() } else { out }
}

impl BenchConfig {
    /// Parses and checks a config; `path` only names the file in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        let cfg: BenchConfig = toml::from_str(text).map_err(|source| SuiteError::ConfigSyntax {
            path: path.to_path_buf(),
            source,
        })?;
        cfg.check().map_err(|source| SuiteError::ConfigCheck {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(cfg)
    }

    /// Reads the file at `path` and [`parse`](Self::parse)s it.
    pub fn read(path: &Path) -> Result<Self> {
        let text = stereo_io::bounded::read_text_bounded(path, stereo_io::bounded::CONFIG_CAP)
            .map_err(|e| SuiteError::ReadConfig {
                path: path.to_path_buf(),
                source: e,
            })?;
        Self::parse(&text, path)
    }

    /// SHA-256 of the config as parsed (comments and formatting do not change it).
    pub fn hash(&self) -> String {
        let json = serde_json::to_string(self).unwrap_or_default();
        stereo_io::hash::sha256_hex(json)
    }

    fn check(&self) -> std::result::Result<(), ConfigProblem> {
        if self.datasets.is_empty() {
            return Err(ConfigProblem::Missing("[[dataset]]"));
        }
        if self.models.is_empty() {
            return Err(ConfigProblem::Missing("[[model]]"));
        }
        if self.conditions.is_empty() && self.sweeps.is_empty() && self.severities.is_empty() {
            return Err(ConfigProblem::Missing(
                "[[condition]], [[sweep]] or [[severity]]",
            ));
        }
        unique("dataset", self.datasets.iter().map(|d| d.name.clone()))?;
        unique("condition", self.condition_names())?;
        unique("model", self.models.iter().map(ModelEntry::label))?;
        for d in &self.datasets {
            match (&d.root, &d.flyingshapes) {
                (Some(_), Some(_)) => {
                    return Err(dataset(d, "root or flyingshapes, not both".into()));
                }
                (None, None) => {
                    return Err(dataset(d, "give root = … or flyingshapes = {…}".into()));
                }
                _ => {}
            }
            if let Some(f) = &d.flyingshapes
                && (f.count == 0 || f.width < 32 || f.height < 32)
            {
                return Err(dataset(
                    d,
                    "flyingshapes needs count ≥ 1 and a size of at least 32×32".into(),
                ));
            }
            match d.depth.as_deref() {
                None | Some("gt" | "edge-aware" | "background") => {}
                Some(m) if m.starts_with("model:") && m.len() > 6 => {}
                Some(m) => {
                    return Err(dataset(
                        d,
                        format!("depth {m:?} must be gt, edge-aware, background or model:SPEC"),
                    ));
                }
            }
            for c in d.fog.keys() {
                if !self
                    .conditions
                    .iter()
                    .any(|x| &x.name == c && x.fog.is_some())
                {
                    return Err(dataset(d, format!("fog.{c} names no foggy [[condition]]")));
                }
            }
        }
        for s in &self.sweeps {
            if s.visibility.is_empty() || s.visibility.iter().any(|v| v.is_nan() || *v <= 0.0) {
                return Err(sweep(s, "visibility must list positive metres".into()));
            }
            if s.fog.preset.is_some() || s.fog.beta.is_some() || s.fog.visibility.is_some() {
                return Err(sweep(
                    s,
                    "the sweep sets the density; leave preset, beta and visibility out of its fog"
                        .into(),
                ));
            }
            for d in s.datasets.iter().flatten() {
                if !self.datasets.iter().any(|x| &x.name == d) {
                    return Err(sweep(s, format!("unknown dataset {d}")));
                }
            }
        }
        for d in &self.datasets {
            if let Some(v) = d.visibility
                && (v.is_nan() || v <= 0.0)
            {
                return Err(dataset(
                    d,
                    format!("visibility {v} must be positive metres (inf for clear recordings)"),
                ));
            }
        }
        let names: Vec<String> = self.datasets.iter().map(|d| d.name.clone()).collect();
        for s in &self.severities {
            s.check(&names)?;
        }
        let specs: Vec<(String, String)> = self
            .models
            .iter()
            .map(|m| (m.label(), m.spec.clone()))
            .collect();
        crate::severity::reference(&self.scores, &self.severities, &specs)?;
        let labels: Vec<String> = self.models.iter().map(ModelEntry::label).collect();
        for a in &self.tables.ablation {
            if !labels.contains(a) {
                return Err(ConfigProblem::Unknown {
                    key: "tables.ablation",
                    what: "model",
                    name: a.clone(),
                });
            }
        }
        for m in &self.models {
            if let Some(t) = &m.train {
                let mut seen = t.seeds.clone();
                seen.sort_unstable();
                seen.dedup();
                if seen.len() != t.seeds.len() {
                    return Err(model(m, "train.seeds repeats a seed".into()));
                }
                if !t.seeds.is_empty() && t.set.iter().any(|s| s.trim_start().starts_with("seed="))
                {
                    return Err(model(
                        m,
                        "train.seeds and a seed= in train.set conflict".into(),
                    ));
                }
            }
            if m.spec.contains("{weights}") && m.train.is_none() {
                return Err(model(m, "{weights} needs a [model.train] table".into()));
            }
        }
        for q in &self.figures.qualitative {
            let ok = q
                .split_once('/')
                .is_some_and(|(d, _)| self.datasets.iter().any(|x| x.name == d));
            if !ok {
                return Err(ConfigProblem::Qualitative(q.clone()));
            }
        }
        if let Some(c) = &self.figures.condition
            && !self.condition_names().any(|n| &n == c)
        {
            return Err(ConfigProblem::Unknown {
                key: "figures.condition",
                what: "condition",
                name: c.clone(),
            });
        }
        Ok(())
    }

    fn condition_names(&self) -> impl Iterator<Item = String> + '_ {
        self.conditions
            .iter()
            .map(|c| c.name.clone())
            .chain(self.sweeps.iter().flat_map(|s| {
                s.visibility
                    .iter()
                    .map(|v| sweep_condition_name(&s.name, *v))
            }))
            .chain(
                self.severities
                    .iter()
                    .flat_map(SeverityEntry::condition_names),
            )
    }

    /// The reference model of the corruption error (None without a `[[severity]]` or
    /// `scores.reference`); the config check made sure it resolves.
    pub fn reference(&self) -> Option<String> {
        let specs: Vec<(String, String)> = self
            .models
            .iter()
            .map(|m| (m.label(), m.spec.clone()))
            .collect();
        crate::severity::reference(&self.scores, &self.severities, &specs)
            .ok()
            .flatten()
    }
}

/// The condition name of one sweep point, e.g. `visibility=40m`.
pub fn sweep_condition_name(sweep: &str, v: f64) -> String {
    format!("{sweep}={v}m")
}

fn unique(
    what: &'static str,
    names: impl Iterator<Item = String>,
) -> std::result::Result<(), ConfigProblem> {
    let mut seen = std::collections::BTreeSet::new();
    for n in names {
        if n.is_empty() {
            return Err(ConfigProblem::EmptyName { what });
        }
        if !seen.insert(n.clone()) {
            return Err(ConfigProblem::Duplicate { what, name: n });
        }
    }
    Ok(())
}

/// A rule that dataset `d` breaks.
fn dataset(d: &DatasetEntry, rule: String) -> ConfigProblem {
    ConfigProblem::Entry {
        kind: "dataset",
        name: d.name.clone(),
        rule,
    }
}

/// A rule that sweep `s` breaks.
fn sweep(s: &SweepEntry, rule: String) -> ConfigProblem {
    ConfigProblem::Entry {
        kind: "sweep",
        name: s.name.clone(),
        rule,
    }
}

/// A rule that model `m` breaks.
fn model(m: &ModelEntry, rule: String) -> ConfigProblem {
    ConfigProblem::Entry {
        kind: "model",
        name: m.label(),
        rule,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"
[[dataset]]
name = "fs"
flyingshapes = { count = 2 }
[[condition]]
name = "clean"
[[model]]
spec = "sgm"
"#;

    fn parse(s: &str) -> std::result::Result<BenchConfig, String> {
        BenchConfig::parse(s, Path::new("b.toml")).map_err(|e| e.to_string())
    }

    #[test]
    fn minimal_config_parses_with_defaults() {
        let c = parse(MINIMAL).unwrap();
        assert_eq!(c.datasets[0].flyingshapes.as_ref().unwrap().width, 256);
        assert!(c.output.predictions);
        assert_eq!(c.models[0].label(), "sgm");
    }

    #[test]
    fn hash_ignores_comments_but_not_values() {
        let a = parse(MINIMAL).unwrap().hash();
        let b = parse(&format!("# note\n{MINIMAL}")).unwrap().hash();
        let c = parse(&MINIMAL.replace("count = 2", "count = 3"))
            .unwrap()
            .hash();
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    #[test]
    fn mistakes_name_the_file_and_the_problem() {
        let e = parse(&MINIMAL.replace("spec = \"sgm\"", "spc = \"sgm\"")).unwrap_err();
        assert!(e.contains("b.toml") && e.contains("spc"), "{e}");
        let e = parse(&format!("{MINIMAL}[[model]]\nspec = \"sgm\"\n")).unwrap_err();
        assert!(e.contains("two models are named \"sgm\""), "{e}");
        let e = parse(&format!("{MINIMAL}[[sweep]]\nvisibility = [20, 0]\n")).unwrap_err();
        assert!(e.contains("positive"), "{e}");
        let e = parse(&format!("{MINIMAL}[tables]\nablation = [\"x\"]\n")).unwrap_err();
        assert!(e.contains("unknown model \"x\""), "{e}");
        let e = parse(&MINIMAL.replace("flyingshapes = { count = 2 }", "")).unwrap_err();
        assert!(e.contains("root = …"), "{e}");
    }

    #[test]
    fn slugs_are_safe_file_names() {
        assert_eq!(
            slug("cfdnet:weights/a.cfd,iters=4"),
            "cfdnet_weights_a.cfd_iters_4"
        );
        assert_eq!(slug(".."), "_");
    }
}
