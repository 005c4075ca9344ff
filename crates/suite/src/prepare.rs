//! From the config to what the run works on: opened datasets (FlyingShapes generated into the
//! cache), the fog conditions per dataset, and built models (trained first where asked).

use crate::config::{BenchConfig, DatasetEntry, sweep_condition_name};
use crate::error::{Result, SuiteError};
use fogsynth::spec::FogSpec;
use matcher::Matcher;
use metrics::Protocol;
use std::path::Path;
use stereo_io::layout::{self, LayoutKind, LayoutOptions, split};

/// A dataset ready to benchmark.
pub struct BenchDataset {
    pub(crate) name: String,
    pub(crate) data: stereo_io::Dataset,
    pub(crate) protocol: Protocol,
    pub(crate) protocol_name: String,
    pub(crate) metrics: Option<Vec<String>>,
    pub(crate) max_disp: Option<usize>,
    /// The visibility (m) real fog had when this dataset was recorded.
    pub visibility: Option<f64>,
    /// What identifies its content for the fog cache (root, layout, split, generator settings).
    pub identity: String,
    /// How it was made, for the report.
    pub source: String,
}

/// One column group: clean, or a fog drawn from `fog` (the dataset's override applied).
#[derive(Clone, Debug)]
pub struct Condition {
    pub(crate) name: String,
    pub(crate) fog: Option<FogSpec>,
    /// The sweep it belongs to and its visibility in metres (a visibility severity's levels
    /// too, so they get the sweep tables and curves).
    pub sweep: Option<(String, f64)>,
    /// The severity scale and level it is.
    pub severity: Option<crate::severity::Level>,
    pub(crate) datasets: Option<Vec<String>>,
}

impl Condition {
    pub(crate) fn applies_to(&self, dataset: &str) -> bool {
        self.datasets
            .as_ref()
            .is_none_or(|d| d.iter().any(|x| x == dataset))
    }

    pub(crate) fn is_clean(&self) -> bool {
        self.fog.is_none()
    }
}

/// A table row: the model, or why it could not be built.
pub struct BenchModel {
    pub(crate) label: String,
    /// The config entry's label when the entry trains one model per seed.
    pub group: Option<String>,
    pub(crate) spec: String,
    pub(crate) matcher: std::result::Result<Box<dyn Matcher>, String>,
    /// Name and parameters plus the hash of every file the spec names (weights, scripts).
    pub identity: String,
    /// External predictions are read, not cached.
    pub cacheable: bool,
    pub(crate) train_seconds: Option<f64>,
}

pub(crate) fn conditions(cfg: &BenchConfig) -> Vec<Condition> {
    let mut out: Vec<Condition> = cfg
        .conditions
        .iter()
        .map(|c| Condition {
            name: c.name.clone(),
            fog: c.fog.clone(),
            sweep: None,
            severity: None,
            datasets: None,
        })
        .collect();
    for s in &cfg.sweeps {
        for &v in &s.visibility {
            let mut fog = s.fog.clone();
            fog.visibility = Some(fogsynth::spec::Amount::Value(v));
            out.push(Condition {
                name: sweep_condition_name(&s.name, v),
                fog: Some(fog),
                sweep: Some((s.name.clone(), v)),
                severity: None,
                datasets: s.datasets.clone(),
            });
        }
    }
    for s in &cfg.severities {
        // The config check expanded every entry once already, so this cannot fail.
        for (name, fog, level) in s.expand().unwrap_or_default() {
            out.push(Condition {
                name,
                fog: Some(fog),
                sweep: (level.scheme == crate::severity::Scheme::Visibility)
                    .then(|| (level.group.clone(), level.value)),
                severity: Some(level),
                datasets: s.datasets.clone(),
            });
        }
    }
    out
}

/// The fog of `cond` on dataset `d`: the dataset's per-condition override, else the condition's.
pub fn fog_for<'a>(d: &'a DatasetEntry, cond: &'a Condition) -> Option<&'a FogSpec> {
    cond.fog.as_ref()?;
    d.fog.get(&cond.name).or(cond.fog.as_ref())
}

fn ds_err(name: &str, reason: impl std::fmt::Display) -> SuiteError {
    SuiteError::Dataset {
        name: name.to_string(),
        reason: reason.to_string(),
    }
}

/// Opens (or generates) every dataset of the config; roots are relative to `base`.
pub fn datasets(
    cfg: &BenchConfig,
    base: &Path,
    cache: &Path,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<BenchDataset>> {
    let mut out = Vec::new();
    for d in &cfg.datasets {
        let (root, layout, identity, source) = match (&d.root, &d.flyingshapes) {
            (_, Some(f)) => {
                let mut sc = flyingshapes::scene::SceneConfig::for_size(f.width, f.height);
                if let Some(m) = f.max_disp {
                    sc.max_disp = m;
                }
                let identity = format!(
                    "flyingshapes v{} {}x{} count {} seed {} max_disp {}",
                    flyingshapes::GENERATOR_VERSION,
                    f.width,
                    f.height,
                    f.count,
                    f.seed,
                    sc.max_disp
                );
                let dir = cache.join("data").join(format!(
                    "flyingshapes-{}x{}-n{}-s{}-{}",
                    f.width,
                    f.height,
                    f.count,
                    f.seed,
                    &stereo_io::hash::sha256_hex(&identity)[..8]
                ));
                flyingshapes::write_dataset(&dir, &sc, f.seed, f.count, progress)
                    .map_err(|e| ds_err(&d.name, e))?;
                let source = format!(
                    "FlyingShapes, {} scenes {}×{}, seed {}",
                    f.count, f.width, f.height, f.seed
                );
                (dir, Some(LayoutKind::FlyingShapes), identity, source)
            }
            (Some(root), None) => {
                let root = base.join(root);
                let layout = d
                    .layout
                    .as_deref()
                    .map(LayoutKind::parse)
                    .transpose()
                    .map_err(|e| ds_err(&d.name, e))?;
                let canon = stereo_io::atomic::canonical_or_self(&root);
                let identity = format!(
                    "root {} layout {:?} split {:?} pass {:?}",
                    canon.display(),
                    d.layout,
                    d.split,
                    d.pass
                );
                (
                    root.clone(),
                    layout,
                    identity,
                    format!("{}", root.display()),
                )
            }
            (None, None) => return Err(ds_err(&d.name, "no root and no flyingshapes")),
        };
        let opts = LayoutOptions {
            pass: d.pass.clone(),
            sceneflow_baseline: None,
        };
        let mut data = layout::discover(&root, layout, &opts).map_err(|e| ds_err(&d.name, e))?;
        if let Some(s) = &d.split {
            split::apply(&mut data, s).map_err(|e| ds_err(&d.name, e))?;
        }
        if data.samples.is_empty() {
            return Err(ds_err(
                &d.name,
                format!("no samples under {}", root.display()),
            ));
        }
        let desc = stereo_io::descriptor::for_layout(data.layout);
        let protocol_name = d
            .protocol
            .clone()
            .or(desc.protocol)
            .unwrap_or_else(|| "all".into());
        let protocol =
            Protocol::parse(&protocol_name, Some(data.layout)).map_err(|e| ds_err(&d.name, e))?;
        out.push(BenchDataset {
            name: d.name.clone(),
            protocol_name: protocol.name(),
            protocol,
            metrics: d.metrics.clone(),
            max_disp: d.max_disp.or(desc.max_disp),
            visibility: d.visibility,
            identity,
            source: format!(
                "{source} ({} layout, {} samples)",
                data.layout,
                data.samples.len()
            ),
            data,
        });
    }
    Ok(out)
}

/// SHA-256 of a file's bytes, as hex.
pub fn file_hash(path: &Path) -> std::io::Result<String> {
    Ok(stereo_io::hash::sha256_hex(std::fs::read(path)?))
}

/// Builds every model, training the ones with a `[model.train]` table whose weights are missing
/// (an error naming the model instead when `train` is false: a shard does not train).
pub fn models(
    cfg: &BenchConfig,
    base: &Path,
    on_train: &mut dyn FnMut(&str, usize, usize),
    train_missing: bool,
) -> Result<Vec<BenchModel>> {
    let mut out = Vec::new();
    for m in &cfg.models {
        let entry = m.label();
        // One run per training seed, or the entry itself.
        let runs: Vec<(String, Option<u64>)> = match &m.train {
            Some(t) if !t.seeds.is_empty() => t
                .seeds
                .iter()
                .map(|&s| (format!("{entry} · seed {s}"), Some(s)))
                .collect(),
            _ => vec![(entry.clone(), None)],
        };
        for (label, seed) in runs {
            let (spec, train_seconds) = match &m.train {
                Some(t) => {
                    let mut out_dir = base.join(&t.out);
                    let mut sets = t.set.clone();
                    if let Some(s) = seed {
                        out_dir = out_dir.join(format!("seed-{s}"));
                        sets.push(format!("seed={s}"));
                    }
                    let weights = out_dir.join("model.cfd");
                    let secs = if weights.is_file() {
                        None
                    } else if !train_missing {
                        return Err(SuiteError::Train {
                            model: label,
                            reason: format!(
                                "{} is missing and a shard does not train: run the config once without --shard, or `fogbench train`",
                                weights.display()
                            ),
                        });
                    } else {
                        let config = base.join(&t.config);
                        Some(train(&label, &config, &out_dir, &sets, on_train)?)
                    };
                    (
                        m.spec.replace("{weights}", &weights.to_string_lossy()),
                        secs,
                    )
                }
                None => (m.spec.clone(), None),
            };
            let spec = spec.replace("{base}", &base.to_string_lossy());
            let matcher = models::build_str(&spec).map_err(|e| e.with_causes());
            let identity = models::identity(
                &spec,
                matcher.as_ref().ok().map(std::convert::AsRef::as_ref),
            );
            out.push(BenchModel {
                label,
                group: seed.map(|_| entry.clone()),
                cacheable: matcher.as_ref().is_ok_and(|m| m.cacheable()),
                spec,
                matcher,
                identity,
                train_seconds,
            });
        }
    }
    Ok(out)
}

fn train(
    label: &str,
    config: &Path,
    out: &Path,
    sets: &[String],
    on_train: &mut dyn FnMut(&str, usize, usize),
) -> Result<f64> {
    let fail = |e: models::training::BoxError| SuiteError::Train {
        model: label.to_string(),
        reason: e.to_string(),
    };
    let t = models::training::trainer(config, out, sets).map_err(fail)?;
    let total = t.run_config().cfg.steps;
    let mut step = |l: &train::StepLog| on_train(label, l.step, total);
    let s = t
        .train(train::Start::ResumeOrFresh, None, &mut step)
        .map_err(fail)?;
    Ok(s.seconds)
}
