//! Where the clean training pairs come from (`[data]`): FlyingShapes rendered in memory (any
//! scene kind, photo textures, camera effects) or any layout `stereo-io` reads, with their
//! pre-rendered foggy versions when `fog_root` names them; every sample decoded once and kept.

use crate::error::TrainError;
use flyingshapes::realism::Realism;
use flyingshapes::scene::{SceneConfig, SceneKind};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use stereo_io::layout::{self, LayoutKind, LayoutOptions};
use stereo_io::{Calibration, DisparityMap, Image};

/// Where the clean pairs come from (`[data]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DataConfig {
    /// `flyingshapes` (generated in memory), `dataset` (read from `root`, with its ground
    /// truth) or `unlabelled` (read from `root`, any layout or a plain `left/`, `right/` folder;
    /// its ground truth is never read: a run's pseudo-labeler, if any, gives the labels).
    #[serde(default = "default_source")]
    pub source: String,
    /// FlyingShapes: number of scenes (default 256).
    #[serde(default = "default_count")]
    pub count: usize,
    /// FlyingShapes: scene width in pixels (default 192).
    #[serde(default = "default_width")]
    pub width: usize,
    /// FlyingShapes: scene height in pixels (default 128).
    #[serde(default = "default_height")]
    pub height: usize,
    /// FlyingShapes: seed of the scenes; under `[validate.data]` also the seed of the held-out
    /// fog, whatever the source.
    #[serde(default)]
    pub seed: u64,
    /// FlyingShapes: scene `i` takes size `sizes[i % len]` (`[width, height]` each) instead of
    /// `width × height`. Disparities scale with the width (up to W/5), so a network meant for
    /// large images must see large scenes too.
    pub sizes: Option<Vec<[usize; 2]>>,
    /// Datasets: root folder; a relative path resolves against the config file's folder.
    pub root: Option<PathBuf>,
    /// Datasets: layout name; detected from `root` when absent.
    pub layout: Option<String>,
    /// Datasets: the subset to use, as `--split` takes it.
    pub split: Option<String>,
    /// The foggy images already rendered by `fogbench synth` into this folder (same layout);
    /// when absent, fog is rendered on the fly from `[fog]`.
    pub fog_root: Option<PathBuf>,
    /// FlyingShapes: the scene kinds to mix (`shapes`, `street`, `indoor`; default shapes).
    pub kinds: Option<Vec<String>>,
    /// FlyingShapes: a folder of photographs whose crops texture the surfaces (recursive; its
    /// files' hash is checked at every resume); a relative path resolves against the config.
    pub textures: Option<PathBuf>,
    /// FlyingShapes with `textures`: the chance a surface takes a photo (default 0.8).
    pub photo_share: Option<f64>,
    /// FlyingShapes: the cameras' baseline in metres (default 0.2).
    pub baseline: Option<f64>,
    /// FlyingShapes: largest disparity as a fraction of the scene width (default 0.2).
    pub max_disp_ratio: Option<f64>,
    /// FlyingShapes: camera effects (`[data.realism]`, keys as `generate --realism`).
    pub realism: Option<Realism>,
}

impl DataConfig {
    /// The scene settings of a FlyingShapes source at one size, with the photo bank they use.
    pub fn scene_config(
        &self,
        width: usize,
        height: usize,
        photos: Option<&flyingshapes::photo::PhotoBank>,
    ) -> Result<SceneConfig, TrainError> {
        let mut sc = SceneConfig::for_size(width, height);
        if let Some(kinds) = &self.kinds {
            sc.kinds = kinds
                .iter()
                .map(|k| {
                    SceneKind::parse(k).ok_or_else(|| {
                        data_err(format!(
                            "data.kinds: {k:?} is not a scene kind (shapes, street, indoor)"
                        ))
                    })
                })
                .collect::<Result<_, _>>()?;
        }
        if let Some(b) = self.baseline {
            sc.baseline = b;
        }
        if let Some(r) = self.max_disp_ratio {
            if !(r > 0.0 && r < 1.0) {
                return Err(data_err(format!(
                    "data.max_disp_ratio = {r}: a fraction of the width in (0, 1)"
                )));
            }
            sc.max_disp = (width as f64 * r).round().max(4.0);
        }
        if let Some(p) = self.photo_share {
            sc.photo_share = p;
        }
        if let Some(r) = &self.realism {
            sc.realism = r.clone();
        }
        sc.textures = photos.map(flyingshapes::photo::PhotoBank::source);
        Ok(sc)
    }
}

fn default_source() -> String {
    "flyingshapes".into()
}
fn default_count() -> usize {
    256
}
fn default_width() -> usize {
    192
}
fn default_height() -> usize {
    128
}

impl Default for DataConfig {
    fn default() -> Self {
        toml::from_str("").expect("defaults parse")
    }
}

/// One training sample at full size: clean pair, foggy pair, left ground truth.
#[derive(Clone)]
pub(crate) struct Item {
    pub id: String,
    pub clean: (Image, Image),
    /// Pre-rendered foggy pair, if the data has one.
    pub fog: Option<(Image, Image)>,
    pub disp_left: DisparityMap,
    pub disp_right: Option<DisparityMap>,
    pub calib: Option<Calibration>,
    /// Dense disparity the fog's depth is taken from where `disp_left` has holes (unlabelled
    /// pairs: the pseudo-labels filled as the KITTI devkit fills sparse maps).
    pub fog_disp: Option<DisparityMap>,
}

/// The clean pool: every sample decoded once and kept in memory (training sets here are small;
/// a large dataset is better cropped and rendered by `synth` first).
pub(crate) struct Pool {
    pub items: Vec<Item>,
    /// The cameras' height above the ground where the data has one (a height fog profile
    /// without `camera_height=…` takes it): a dataset's, or FlyingShapes' at one size.
    pub camera: Option<fogsynth::spec::CameraHeight>,
    /// The SHA-256 of the photo folder the scenes were textured from (a resumed run checks it).
    pub textures_sha256: Option<String>,
}

pub(crate) fn data_err(reason: impl Into<String>) -> TrainError {
    TrainError::Data(reason.into())
}

/// `Data` for an error value, kept as the source.
fn data_source(e: impl std::error::Error + Send + Sync + 'static) -> TrainError {
    TrainError::DataSource(Box::new(e))
}

impl Pool {
    /// The pool of `cfg`; an `unlabelled` source takes its labels from `labeler` (none: every
    /// pixel unsupervised).
    pub fn load(
        cfg: &DataConfig,
        labeler: Option<&dyn crate::adapt::PseudoLabeler>,
    ) -> Result<Self, TrainError> {
        let mut camera = None;
        let mut textures_sha256 = None;
        let items = match cfg.source.as_str() {
            "flyingshapes" => {
                if cfg.count == 0 {
                    return Err(data_err("data.count must be at least 1"));
                }
                let sizes = match &cfg.sizes {
                    Some(v) if v.is_empty() => {
                        return Err(data_err("data.sizes is empty"));
                    }
                    Some(v) => v.clone(),
                    None => vec![[cfg.width, cfg.height]],
                };
                let photos = match &cfg.textures {
                    Some(dir) => Some(std::sync::Arc::new(
                        flyingshapes::photo::PhotoBank::load(dir).map_err(data_source)?,
                    )),
                    None => None,
                };
                textures_sha256 = photos.as_ref().map(|b| b.fingerprint().to_string());
                let scenes: Vec<SceneConfig> = sizes
                    .iter()
                    .map(|&[w, h]| cfg.scene_config(w, h, photos.as_deref()))
                    .collect::<Result<_, _>>()?;
                let mut pool = 0u64;
                for (k, scene) in scenes.iter().enumerate() {
                    let n = cfg.count / scenes.len() + usize::from(k < cfg.count % scenes.len());
                    flyingshapes::check(scene, n.max(1)).map_err(data_source)?;
                    // The pool keeps every pair: two float RGB views and two disparities a scene.
                    pool = pool.saturating_add(
                        (n as u64).saturating_mul(scene.width as u64 * scene.height as u64 * 32),
                    );
                }
                stereo_io::memory::ensure_fits(
                    pool,
                    "the FlyingShapes training pool (data.count)",
                )?;
                if let [one] = scenes.as_slice() {
                    camera = Some((one.camera_height(), 0.0));
                }
                let calibs: Vec<_> = scenes.iter().map(flyingshapes::calibration).collect();
                (0..cfg.count)
                    .into_par_iter()
                    .map(|i| {
                        let k = i % scenes.len();
                        let p = flyingshapes::render_pair_with(
                            &scenes[k],
                            photos.as_ref(),
                            cfg.seed,
                            i,
                        );
                        Item {
                            id: flyingshapes::sample_id(i),
                            clean: (p.left, p.right),
                            fog: None,
                            disp_left: p.disp_left,
                            disp_right: Some(p.disp_right),
                            calib: Some(calibs[k].clone()),
                            fog_disp: None,
                        }
                    })
                    .collect()
            }
            "dataset" => {
                let (items, cam) = load_dataset(cfg)?;
                camera = cam;
                items
            }
            "unlabelled" => {
                let (items, cam) = load_unlabelled(cfg, labeler)?;
                camera = cam;
                items
            }
            other => {
                return Err(data_err(format!(
                    "data.source = {other:?}: flyingshapes, dataset or unlabelled"
                )));
            }
        };
        Ok(Pool {
            items,
            camera,
            textures_sha256,
        })
    }
}

type Loaded = (Vec<Item>, Option<fogsynth::spec::CameraHeight>);

/// The dataset under `data.root` (its layout named or detected, its split applied).
fn open_dataset(cfg: &DataConfig) -> Result<layout::Dataset, TrainError> {
    let root = cfg
        .root
        .as_ref()
        .ok_or_else(|| data_err(format!("data.source = {:?} needs data.root", cfg.source)))?;
    let kind = match &cfg.layout {
        Some(l) => Some(LayoutKind::parse(l).map_err(data_source)?),
        None => None,
    };
    let mut ds = layout::discover(root, kind, &LayoutOptions::default())?;
    if let Some(s) = &cfg.split {
        layout::split::apply(&mut ds, s)?;
    }
    if ds.samples.is_empty() {
        return Err(data_err(format!("{} holds no samples", root.display())));
    }
    Ok(ds)
}

/// Pairs without their ground truth: the labeler's confident disparities (NaN elsewhere) as
/// the supervised map, and those filled (KITTI's background interpolation, then the nearest
/// valid pixel) as the fog's depth.
fn load_unlabelled(
    cfg: &DataConfig,
    labeler: Option<&dyn crate::adapt::PseudoLabeler>,
) -> Result<Loaded, TrainError> {
    if cfg.fog_root.is_some() {
        return Err(data_err(
            "data.fog_root: unlabelled pairs are fogged on the fly from their pseudo-labels",
        ));
    }
    let ds = open_dataset(cfg)?;
    let camera = fogsynth::spec::camera_height(&ds);
    // One sample at a time: the labeler (SGM) parallelises within a pair.
    let items = ds
        .samples
        .iter()
        .map(|s| {
            let clean = s.read_pair()?;
            let (w, h) = (clean.0.width, clean.0.height);
            let (disp_left, fog_disp) = match labeler {
                Some(lab) => {
                    let d = lab.label(&clean.0, &clean.1).map_err(|e| {
                        data_err(format!(
                            "pseudo-labels of {} ({}): {e}",
                            s.id,
                            lab.identity()
                        ))
                    })?;
                    if (d.width, d.height) != (w, h) {
                        return Err(data_err(format!(
                            "pseudo-labels of {}: {}x{} for a {w}x{h} pair",
                            s.id, d.width, d.height
                        )));
                    }
                    let mut dense = d.data.clone();
                    imgproc::background::kitti_interpolate_background(&mut dense, w, h);
                    let valid: Vec<bool> = dense.iter().map(|v| v.is_finite()).collect();
                    if !imgproc::nearest::nearest_fill(&mut dense, w, h, &valid) {
                        // Nothing confident: a far plane (1 px) gives the fog its depth.
                        dense.fill(1.0);
                    }
                    (d, Some(DisparityMap::from_vec(w, h, dense)))
                }
                None => (DisparityMap::from_vec(w, h, vec![f32::NAN; w * h]), None),
            };
            Ok(Item {
                id: s.id.clone(),
                disp_right: None,
                calib: s.calibration().ok(),
                clean,
                fog: None,
                disp_left,
                fog_disp,
            })
        })
        .collect::<Result<_, TrainError>>()?;
    Ok((items, camera))
}

fn load_dataset(cfg: &DataConfig) -> Result<Loaded, TrainError> {
    let ds = open_dataset(cfg)?;
    let fog_ds = match &cfg.fog_root {
        Some(f) => Some(layout::discover(
            f,
            Some(ds.layout),
            &LayoutOptions::default(),
        )?),
        None => None,
    };
    let camera = fogsynth::spec::camera_height(&ds);
    let items = ds
        .samples
        .par_iter()
        .map(|s| {
            let clean = s.read_pair()?;
            let size = Some((clean.0.width, clean.0.height));
            let disp_left = s.read_disp_left(size)?.ok_or_else(|| {
                data_err(format!("sample {} has no ground-truth disparity", s.id))
            })?;
            let fog = match &fog_ds {
                Some(f) => {
                    let twin = f.samples.iter().find(|t| t.id == s.id).ok_or_else(|| {
                        data_err(format!(
                            "{} has no foggy version of sample {}",
                            f.root.display(),
                            s.id
                        ))
                    })?;
                    Some(twin.read_pair()?)
                }
                None => None,
            };
            Ok(Item {
                id: s.id.clone(),
                disp_right: s.read_disp_right(size)?,
                calib: s.calibration().ok(),
                clean,
                fog,
                disp_left,
                fog_disp: None,
            })
        })
        .collect::<Result<_, TrainError>>()?;
    Ok((items, camera))
}
