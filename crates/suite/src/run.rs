//! The whole benchmark: prepare, fog, predict, evaluate; then the outputs are written from the
//! [`Results`] this returns (see `output`).

use crate::config::BenchConfig;
use crate::error::Result;
use crate::fog::{Fogged, fog_all};
use crate::fog_scores::{EstimateFiles, FogScore};
use crate::predict::{FileHashes, predict_one};
use crate::prepare::{self, BenchDataset, BenchModel, Condition};
use crate::quality::{Quality, dehazing};
use metrics::EvalReport;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use stereo_io::Shard;

/// What the caller sees of a run while it goes.
pub struct Hooks<'a> {
    /// The number of steps (fogged samples, predictions, evaluations), once it is known.
    pub total: &'a (dyn Fn(u64) + Sync),
    /// One step done, with what it was.
    pub tick: &'a (dyn Fn(&str) + Sync),
    /// A model is training: (model, step, steps).
    pub training: &'a mut dyn FnMut(&str, usize, usize),
    /// Something the run recovered from (a damaged cache entry recomputed), in one line.
    pub warn: &'a (dyn Fn(&str) + Sync),
    /// Serve cache entries an older output version of a model made (`bench --offline`), each
    /// with a warning, instead of recomputing them.
    pub offline: bool,
}

/// A table cell: scored, or failed with the reason.
#[derive(Clone, Debug)]
pub enum Cell {
    /// The protocol's report over all the cell's samples.
    Scored(EvalReport),
    /// `N of M samples failed: REASON` with the first reason (all of them in
    /// `Results::failures`), or why scoring failed.
    Failed(String),
}

/// A model's row, as the report describes it.
#[derive(Clone, Debug)]
pub struct ModelInfo {
    pub(crate) label: String,
    /// The config entry this row is one training seed of.
    pub group: Option<String>,
    pub(crate) spec: String,
    /// Name, parameters and the hash of every file the spec names; with the input images'
    /// hashes and `max_disp`, the key its predictions are cached under.
    pub identity: String,
    /// Why the model did not build (its error with causes); None when it built.
    pub build_error: Option<String>,
    /// Seconds per pair of the predictions computed in this run.
    pub seconds: Vec<f64>,
    pub(crate) cached: usize,
    pub(crate) train_seconds: Option<f64>,
}

#[derive(Clone, Debug)]
pub(crate) struct DatasetInfo {
    pub name: String,
    pub protocol: String,
    /// Table columns under each condition.
    pub metrics: Vec<String>,
    pub source: String,
    pub ids: Vec<String>,
    pub max_disp: Option<usize>,
    /// The visibility (m) of the real fog it was recorded in, if the config says.
    pub visibility: Option<f64>,
}

/// Everything a run produced, indexed by (dataset, condition, model) positions.
pub struct Results {
    pub(crate) title: String,
    pub(crate) config_hash: String,
    pub(crate) seed: u64,
    pub(crate) datasets: Vec<DatasetInfo>,
    pub(crate) conditions: Vec<Condition>,
    pub(crate) models: Vec<ModelInfo>,
    pub(crate) cells: BTreeMap<(usize, usize, usize), Cell>,
    /// Per-sample failures of a cell: (sample id, reason).
    pub failures: BTreeMap<(usize, usize, usize), Vec<(String, String)>>,
    /// Prediction files by (dataset, condition, model, sample id).
    pub preds: BTreeMap<(usize, usize, usize, String), PathBuf>,
    pub(crate) fogged: BTreeMap<(String, String), Fogged>,
    /// Wall time per stage.
    pub timings: Vec<(String, f64)>,
    /// The opened datasets, for figures (sample paths, GT).
    pub data: Vec<BenchDataset>,
    /// Dehazing quality of the models with a dehazing stage, by (dataset, condition, model).
    pub quality: BTreeMap<(usize, usize, usize), Quality>,
    /// Fog-estimate errors of the models that estimate the fog, by (dataset, condition, model).
    pub fog_estimates: BTreeMap<(usize, usize, usize), FogScore>,
}

/// Headline metrics of a protocol, as the paper's tables show them.
pub fn default_metrics(protocol: &str, available: &[String]) -> Vec<String> {
    let want: &[&str] = match protocol {
        p if p.starts_with("dssmd") => &["epe", "p1"],
        p if p.starts_with("kitti2012") => &["epe_noc", "bad3_noc"],
        p if p.starts_with("kitti") || p == "drivingstereo" => &["epe", "d1"],
        p if p.starts_with("middlebury") => &["avgerr_nonocc", "bad2_nonocc"],
        p if p.starts_with("eth3d") => &["avgerr", "bad1"],
        p if p.starts_with("pixelaccurate") || p == "depth" => {
            &["rmse", "mae", "srd", "ard", "silog", "delta3"]
        }
        _ => &["epe", "bad3"],
    };
    let picked: Vec<String> = want
        .iter()
        .filter(|k| available.iter().any(|a| a == *k))
        .map(std::string::ToString::to_string)
        .collect();
    if picked.is_empty() {
        available.iter().take(2).cloned().collect()
    } else {
        picked
    }
}

/// Whether the sample at position `k` of its dataset belongs to `shard`.
fn in_shard(shard: Option<Shard>, k: usize) -> bool {
    shard.is_none_or(|s| s.contains(k))
}

/// What the stages before prediction produced.
struct Prepared {
    models: Vec<BenchModel>,
    datasets: Vec<BenchDataset>,
    conditions: Vec<Condition>,
    fogged: BTreeMap<(String, String), Fogged>,
    timings: Vec<(String, f64)>,
}

/// Models (trained where their weights are missing, unless a shard), datasets, conditions and
/// the fog of the shard's samples (all of them without one).
fn prepare_run(
    cfg: &BenchConfig,
    base: &Path,
    cache: &Path,
    hooks: &mut Hooks,
    shard: Option<Shard>,
) -> Result<Prepared> {
    let mut timings = Vec::new();
    let t = std::time::Instant::now();
    let models = prepare::models(cfg, base, hooks.training, shard.is_none())?;
    timings.push((
        "models (build, train)".to_string(),
        t.elapsed().as_secs_f64(),
    ));

    let t = std::time::Instant::now();
    let datasets = prepare::datasets(cfg, base, cache, &|| {})?;
    let conditions = prepare::conditions(cfg);
    timings.push(("datasets".to_string(), t.elapsed().as_secs_f64()));

    let mut total = 0u64;
    for d in &datasets {
        let n = d.data.samples.len() as u64;
        for c in conditions.iter().filter(|c| c.applies_to(&d.name)) {
            total +=
                if c.is_clean() { 0 } else { n } + n * models.len() as u64 + models.len() as u64;
        }
    }
    (hooks.total)(total);

    let t = std::time::Instant::now();
    // The rendered transmission is kept only for models whose estimates are scored against it.
    let estimating = models
        .iter()
        .any(|m| m.matcher.as_ref().is_ok_and(|m| m.estimates_fog()));
    let fogged = fog_all(
        cfg,
        &datasets,
        &conditions,
        cache,
        estimating,
        shard,
        &|c| (hooks.tick)(&format!("fog {c}")),
    )?;
    timings.push(("fog".to_string(), t.elapsed().as_secs_f64()));
    Ok(Prepared {
        models,
        datasets,
        conditions,
        fogged,
        timings,
    })
}

/// The predictions of a run, by (dataset, condition, model, sample id).
struct Predictions {
    infos: Vec<ModelInfo>,
    preds: BTreeMap<(usize, usize, usize, String), PathBuf>,
    estimates: EstimateFiles,
    failures: BTreeMap<(usize, usize, usize), Vec<(String, String)>>,
}

/// Predicts (or finds in the cache) every model on the shard's samples under every condition.
/// A cache that cannot take an entry (the disk full, a read-only folder) stops the run: every
/// further prediction would fail the same way, and a table of such failures would be a lie.
fn predict_all(
    p: &Prepared,
    cache: &Path,
    hooks: &Hooks,
    shard: Option<Shard>,
) -> Result<Predictions> {
    let mut infos: Vec<ModelInfo> = p.models.iter().map(model_info).collect();
    let mut preds = BTreeMap::new();
    let mut estimates: EstimateFiles = BTreeMap::new();
    let mut failures: BTreeMap<(usize, usize, usize), Vec<(String, String)>> = BTreeMap::new();
    let hashes = FileHashes::default();
    for (mi, m) in p.models.iter().enumerate() {
        for (di, d) in p.datasets.iter().enumerate() {
            for (ci, c) in p.conditions.iter().enumerate() {
                let Some(f) = p.fogged.get(&(d.name.clone(), c.name.clone())) else {
                    continue;
                };
                // Samples one after another: every model parallelises inside a pair.
                for (k, s) in d.data.samples.iter().enumerate() {
                    if !in_shard(shard, k) {
                        continue;
                    }
                    let r = predict_one(m, d, s, f, cache, &hashes, hooks.offline);
                    if let Some(w) = &r.warning {
                        (hooks.warn)(w);
                    }
                    if let Some(secs) = r.seconds {
                        infos[mi].seconds.push(secs);
                    }
                    infos[mi].cached += usize::from(r.cached);
                    match r.path {
                        Ok(path) => {
                            preds.insert((di, ci, mi, s.id.clone()), path);
                            if let Some(f) = r.fog {
                                estimates.insert((di, ci, mi, s.id.clone()), f);
                            }
                        }
                        Err(crate::error::SuiteError::Io(e @ stereo_io::IoError::Write { .. })) => {
                            return Err(e.into());
                        }
                        Err(e) => failures
                            .entry((di, ci, mi))
                            .or_default()
                            .push((s.id.clone(), one_line(&e.to_string()))),
                    }
                    (hooks.tick)(&format!("{} {}", m.label, s.id));
                }
            }
        }
    }
    Ok(Predictions {
        infos,
        preds,
        estimates,
        failures,
    })
}

/// What one shard did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ShardReport {
    /// Predictions computed by this shard (not found in the cache).
    pub computed: usize,
    /// Predictions already in the cache.
    pub cached: usize,
    /// Predictions that failed; nothing is cached for them, so a later run tries again.
    pub failed: usize,
}

/// Computes one shard of the predictions into `cache` (shard `i` of `n` fogs and predicts the
/// samples at positions `i − 1` modulo `n` of each dataset; for a cluster's job array: the
/// cache is content-addressed, so shards on a shared file system write disjoint or identical
/// files); a plain [`run`] afterwards finds them all and only scores. Models must be trained
/// already: a shard does not train.
pub fn predict_shard(
    cfg: &BenchConfig,
    base: &Path,
    cache: &Path,
    hooks: &mut Hooks,
    shard: Shard,
) -> Result<ShardReport> {
    let p = prepare_run(cfg, base, cache, hooks, Some(shard))?;
    let r = predict_all(&p, cache, hooks, Some(shard))?;
    let cached: usize = r.infos.iter().map(|i| i.cached).sum();
    let failed = r.failures.values().map(Vec::len).sum();
    Ok(ShardReport {
        computed: r.preds.len() - cached.min(r.preds.len()),
        cached,
        failed,
    })
}

/// Runs the benchmark; `base` resolves the relative paths of the config, `cache` holds
/// generated data, fog and predictions.
pub fn run(cfg: &BenchConfig, base: &Path, cache: &Path, hooks: &mut Hooks) -> Result<Results> {
    let p = prepare_run(cfg, base, cache, hooks, None)?;
    let t = std::time::Instant::now();
    let Predictions {
        infos,
        preds,
        estimates,
        failures,
    } = predict_all(&p, cache, hooks, None)?;
    let Prepared {
        models,
        datasets,
        conditions,
        fogged,
        mut timings,
    } = p;
    timings.push(("predict".to_string(), t.elapsed().as_secs_f64()));

    let t = std::time::Instant::now();
    let mut cells = BTreeMap::new();
    let mut infos_ds = Vec::new();
    for (di, d) in datasets.iter().enumerate() {
        let ids: Vec<String> = d.data.samples.iter().map(|s| s.id.clone()).collect();
        let by_id: BTreeMap<&str, &stereo_io::Sample> =
            d.data.samples.iter().map(|s| (s.id.as_str(), s)).collect();
        let mut available: Vec<String> = Vec::new();
        for (ci, c) in conditions.iter().enumerate() {
            if !fogged.contains_key(&(d.name.clone(), c.name.clone())) {
                continue;
            }
            for mi in 0..models.len() {
                let cell = match failures.get(&(di, ci, mi)) {
                    Some(f) => Cell::Failed(format!(
                        "{} of {} samples failed: {}",
                        f.len(),
                        ids.len(),
                        f[0].1
                    )),
                    None => {
                        let load = |id: &str| {
                            let path = &preds[&(di, ci, mi, id.to_string())];
                            metrics::load::from_dataset(by_id[id], path, None, None).map(Some)
                        };
                        match metrics::evaluate(&d.protocol, &ids, &load, &|| {}) {
                            Ok(r) => {
                                if available.is_empty() {
                                    available = r.summary.iter().map(|(k, _)| k.clone()).collect();
                                }
                                Cell::Scored(r)
                            }
                            Err(e) => Cell::Failed(one_line(&e.to_string())),
                        }
                    }
                };
                cells.insert((di, ci, mi), cell);
                (hooks.tick)(&format!("eval {}", d.name));
            }
        }
        infos_ds.push(DatasetInfo {
            name: d.name.clone(),
            protocol: d.protocol_name.clone(),
            metrics: d
                .metrics
                .clone()
                .unwrap_or_else(|| default_metrics(&d.protocol_name, &available)),
            source: d.source.clone(),
            ids,
            max_disp: d.max_disp,
            visibility: d.visibility,
        });
    }
    timings.push(("evaluate".to_string(), t.elapsed().as_secs_f64()));

    let t = std::time::Instant::now();
    let quality = dehazing(&models, &datasets, &conditions, &fogged, hooks.tick);
    if !quality.is_empty() {
        timings.push(("dehazing quality".to_string(), t.elapsed().as_secs_f64()));
    }
    let t = std::time::Instant::now();
    let fog_estimates = crate::fog_scores::score(&estimates, &datasets, &conditions, &fogged);
    if !fog_estimates.is_empty() {
        timings.push(("fog estimates".to_string(), t.elapsed().as_secs_f64()));
    }

    Ok(Results {
        title: cfg
            .title
            .clone()
            .unwrap_or_else(|| "fogbench benchmark".into()),
        config_hash: cfg.hash(),
        seed: cfg.seed,
        datasets: infos_ds,
        conditions,
        models: infos,
        cells,
        failures,
        preds,
        fogged,
        timings,
        data: datasets,
        quality,
        fog_estimates,
    })
}

/// A reason on one line (commands' stderr has several), for table cells and CSV rows.
fn one_line(s: &str) -> String {
    s.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join(" / ")
}

fn model_info(m: &BenchModel) -> ModelInfo {
    ModelInfo {
        label: m.label.clone(),
        group: m.group.clone(),
        spec: m.spec.clone(),
        identity: m.identity.clone(),
        build_error: m.matcher.as_ref().err().cloned(),
        seconds: Vec::new(),
        cached: 0,
        train_seconds: m.train_seconds,
    }
}
