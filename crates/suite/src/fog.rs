//! The fog stage: each (dataset, foggy condition) rendered once by fogsynth into the cache,
//! keyed by the dataset's identity, the condition's fog and the seed; fogsynth's manifest makes
//! a rerun skip what is already there and redo what changed.

use crate::config::BenchConfig;
use crate::error::{Result, SuiteError};
use crate::prepare::{BenchDataset, Condition, fog_for};
use fogsynth::densify::{DensifyMethod, densify_dataset};
use fogsynth::synth::{DisparitySource, SynthJob, run_synth};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use stereo_io::hash::sha256_hex;

/// Where one condition's fogged images of one dataset are, and the samples fogsynth rejected.
#[derive(Clone, Debug, Default)]
pub struct Fogged {
    /// None: the clean condition (the dataset's own images).
    pub dir: Option<PathBuf>,
    pub(crate) failed: BTreeMap<String, String>,
    /// Wall time of rendering it, in seconds (0 for the clean condition).
    pub seconds: f64,
}

/// Folder name of a fogged copy: readable prefix plus the hash of everything that shapes it.
fn fog_dir(cache: &Path, d: &BenchDataset, cond: &Condition, key: &str) -> PathBuf {
    let h = sha256_hex(key);
    cache.join("fog").join(format!(
        "{}-{}-{}",
        crate::config::slug(&d.name),
        crate::config::slug(&cond.name),
        &h[..16]
    ))
}

/// Seed of a condition: the config's seed mixed with the condition's name, so two conditions
/// with the same fog range still draw different fog, and reordering conditions changes nothing.
pub fn condition_seed(seed: u64, condition: &str) -> u64 {
    stereo_io::seed::sample_seed(seed, condition)
}

/// The depth source of a dataset's fog: its GT, or a dense map written once into the cache.
fn depth_source(
    entry: &crate::config::DatasetEntry,
    d: &BenchDataset,
    cache: &Path,
) -> Result<(DisparitySource, String)> {
    let method_name = entry.depth.as_deref().unwrap_or("gt");
    if method_name == "gt" {
        return Ok((DisparitySource::GroundTruth, "gt".into()));
    }
    let fail = |reason: String| SuiteError::Dataset {
        name: d.name.clone(),
        reason: format!("depth {method_name}: {reason}"),
    };
    let model;
    let (method, identity) = match method_name {
        "edge-aware" => (DensifyMethod::EdgeAware, "edge-aware".to_string()),
        "background" => (DensifyMethod::Background, "background".to_string()),
        m => {
            let spec = m.strip_prefix("model:").unwrap_or(m);
            model = models::build_str(spec).map_err(|e| fail(e.with_causes()))?;
            let id = models::identity(spec, Some(model.as_ref()));
            (DensifyMethod::Model(model.as_ref()), id)
        }
    };
    // A model's identity carries its output versions; the classical fills carry theirs here.
    let version = match method {
        DensifyMethod::Model(_) => String::new(),
        _ => fogsynth::DENSIFY_OUTPUT.tag(),
    };
    let key = format!("densify v1\n{}\n{identity}\n{version}", d.identity);
    let h = sha256_hex(&key);
    let dir = cache
        .join("dense")
        .join(format!("{}-{}", crate::config::slug(&d.name), &h[..16]));
    let keep_gt = matches!(method, DensifyMethod::Model(_));
    densify_dataset(&d.data, &dir, &method, &identity, keep_gt, &|| {}).map_err(|source| {
        SuiteError::Densify {
            name: d.name.clone(),
            method: method_name.to_string(),
            source: Box::new(source),
        }
    })?;
    Ok((DisparitySource::Dense(dir), key))
}

/// Renders every (dataset, foggy condition) into the cache, with each view's transmission when
/// `transmission` (the truth fog estimates are scored against); with a shard, only its samples.
#[allow(clippy::too_many_arguments)]
pub fn fog_all(
    cfg: &BenchConfig,
    datasets: &[BenchDataset],
    conditions: &[Condition],
    cache: &Path,
    transmission: bool,
    shard: Option<stereo_io::Shard>,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<BTreeMap<(String, String), Fogged>> {
    let mut out = BTreeMap::new();
    for (d, entry) in datasets.iter().zip(&cfg.datasets) {
        let mut depth: Option<(DisparitySource, String)> = None;
        for c in conditions.iter().filter(|c| c.applies_to(&d.name)) {
            let key = (d.name.clone(), c.name.clone());
            let Some(spec) = fog_for(entry, c) else {
                out.insert(key, Fogged::default());
                continue;
            };
            let fail = |reason: String| SuiteError::Fog {
                dataset: d.name.clone(),
                condition: c.name.clone(),
                reason,
            };
            // ImageNet-C fog is screen-space: it needs no depth, so none is densified for it.
            let screen_space = spec.imagenet_c.is_some();
            if depth.is_none() && !screen_space {
                depth = Some(depth_source(entry, d, cache)?);
            }
            let fogging = |source: fogsynth::FogError| SuiteError::Fogging {
                dataset: d.name.clone(),
                condition: c.name.clone(),
                source: Box::new(source),
            };
            let (source, depth_key) = match (&depth, screen_space) {
                (Some(d), false) => d.clone(),
                _ => (DisparitySource::GroundTruth, "no depth".to_string()),
            };
            let seed = condition_seed(cfg.seed, &c.name);
            let plan = spec
                .plan_for(seed, fogsynth::spec::camera_height(&d.data))
                .map_err(fogging)?;
            let mut spec_json = serde_json::to_string(spec).map_err(|e| fail(e.to_string()))?;
            // A fitted preset names a file: its content, not its path, decides the fog.
            if let Some(f) = spec
                .preset
                .as_deref()
                .and_then(|p| p.strip_prefix("fitted:"))
            {
                let h = crate::prepare::file_hash(Path::new(f))
                    .map_err(|e| fail(format!("{f}: {e}")))?;
                spec_json.push_str(&format!("\nfitted {h}"));
            }
            let dir = fog_dir(
                cache,
                d,
                c,
                &format!(
                    "fogsynth v1\n{}\n{spec_json}\nseed {seed}\n{depth_key}\n{}",
                    d.identity,
                    // The code's version: an upgrade that changes the fog gets a fresh folder.
                    if screen_space {
                        fogsynth::IMAGENET_C_OUTPUT.tag()
                    } else {
                        fogsynth::FOG_OUTPUT.tag()
                    }
                ),
            );
            let t = std::time::Instant::now();
            let job = SynthJob {
                dataset: &d.data,
                out: &dir,
                plan: &plan,
                shard,
                disparity: source,
                keep_going: true,
                params_list: None,
                write_transmission: transmission,
                overwrite: false,
            };
            let report = run_synth(&job, &|_| progress(&c.name)).map_err(fogging)?;
            out.insert(
                key,
                Fogged {
                    dir: Some(dir),
                    failed: report.failed.into_iter().collect(),
                    seconds: t.elapsed().as_secs_f64(),
                },
            );
        }
    }
    Ok(out)
}

/// The left and right image paths of sample `s` under a condition.
pub fn pair_paths(
    data: &stereo_io::Dataset,
    s: &stereo_io::Sample,
    fogged: &Fogged,
) -> (PathBuf, PathBuf) {
    match &fogged.dir {
        None => (s.left.clone(), s.right.clone()),
        Some(dir) => (
            dir.join(data.relative(&s.left)),
            dir.join(data.relative(&s.right)),
        ),
    }
}
