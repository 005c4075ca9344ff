//! Training data: clean pairs with ground truth (FlyingShapes rendered in memory, or any layout
//! `stereo-io` reads), their foggy versions (fogsynth on the fly with per-sample seeds, or
//! pre-rendered by `fogbench synth`), random crops and photometric jitter, batched as tensors.
//!
//! Every random choice comes from (seed, step, slot): a resumed run sees the same batches.

use crate::error::TrainError;
use burn::prelude::*;
use flyingshapes::scene::SceneConfig;
use fogsynth::{FogPlan, FogSpec};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use stereo_io::image::quantize8;
use stereo_io::layout::{self, LayoutKind, LayoutOptions};
use stereo_io::seed::{Rng, sample_seed};
use stereo_io::{Calibration, DisparityMap, Image};

/// Where the clean pairs come from (`[data]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DataConfig {
    /// `flyingshapes` (generated in memory) or `dataset` (read from `root`).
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

/// Random crop and photometric jitter (`[augment]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AugmentConfig {
    /// Crop `[height, width]`; must fit every image.
    #[serde(default = "default_crop")]
    pub crop: [usize; 2],
    /// Brightness, contrast and saturation factors drawn from [1 − j, 1 + j]; 0 disables.
    #[serde(default = "default_jitter")]
    pub jitter: f64,
    /// Probability that the right view gets its own jitter (RAFT-Stereo: 0.2).
    #[serde(default = "default_asym")]
    pub asymmetric: f64,
}

fn default_crop() -> [usize; 2] {
    [96, 192]
}
fn default_jitter() -> f64 {
    0.2
}
fn default_asym() -> f64 {
    0.2
}

impl Default for AugmentConfig {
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
}

/// The clean pool: every sample decoded once and kept in memory (training sets here are small;
/// a large dataset is better cropped and rendered by `synth` first).
pub(crate) struct Pool {
    pub items: Vec<Item>,
    /// The cameras' height above the ground where the data has one (a height fog profile
    /// without `camera_height=…` takes it): a dataset's, or FlyingShapes' at one size.
    pub camera: Option<fogsynth::spec::CameraHeight>,
}

fn data_err(reason: impl Into<String>) -> TrainError {
    TrainError::Data(reason.into())
}

/// `Data` for an error value, kept as the source.
fn data_source(e: impl std::error::Error + Send + Sync + 'static) -> TrainError {
    TrainError::DataSource(Box::new(e))
}

impl Pool {
    pub fn load(cfg: &DataConfig) -> Result<Self, TrainError> {
        let mut camera = None;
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
                let scenes: Vec<SceneConfig> = sizes
                    .iter()
                    .map(|&[w, h]| SceneConfig::for_size(w, h))
                    .collect();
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
                        let p = flyingshapes::render_pair(&scenes[k], cfg.seed, i);
                        Item {
                            id: flyingshapes::sample_id(i),
                            clean: (p.left, p.right),
                            fog: None,
                            disp_left: p.disp_left,
                            disp_right: Some(p.disp_right),
                            calib: Some(calibs[k].clone()),
                        }
                    })
                    .collect()
            }
            "dataset" => {
                let (items, cam) = load_dataset(cfg)?;
                camera = cam;
                items
            }
            other => {
                return Err(data_err(format!(
                    "data.source = {other:?}: flyingshapes or dataset"
                )));
            }
        };
        Ok(Pool { items, camera })
    }
}

type Loaded = (Vec<Item>, Option<fogsynth::spec::CameraHeight>);

fn load_dataset(cfg: &DataConfig) -> Result<Loaded, TrainError> {
    let root = cfg
        .root
        .as_ref()
        .ok_or_else(|| data_err("data.source = \"dataset\" needs data.root"))?;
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
            })
        })
        .collect::<Result<_, TrainError>>()?;
    Ok((items, camera))
}

/// A batch on the host: images `[B, 3, H, W]` in 0…255 (8-bit values), disparity and mask
/// `[B, 1, H, W]`; with fog rendered on the fly also the left view's transmission `[B, 1, H, W]`
/// and the airlight `[B, 3]` (0…1) the fog was drawn with, for networks that estimate them.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct HostBatch {
    /// Samples in the batch (B).
    pub batch: usize,
    /// Crop height H in pixels.
    pub height: usize,
    /// Crop width W in pixels.
    pub width: usize,
    /// Clean left views, `[B, 3, H, W]`.
    pub clean_left: Vec<f32>,
    /// Clean right views, `[B, 3, H, W]`.
    pub clean_right: Vec<f32>,
    /// Foggy left views, `[B, 3, H, W]`; the clean ones where the data has no fog.
    pub fog_left: Vec<f32>,
    /// Foggy right views, `[B, 3, H, W]`; the clean ones where the data has no fog.
    pub fog_right: Vec<f32>,
    /// Left-view ground-truth disparity in pixels, `[B, 1, H, W]`; 0 where not supervised.
    pub disp: Vec<f32>,
    /// 1 where `disp` is supervised (finite and below the network's limit), else 0.
    pub valid: Vec<f32>,
    /// Empty unless every sample's fog was rendered on the fly.
    pub t_left: Vec<f32>,
    /// Empty unless every sample's fog was rendered on the fly.
    pub airlight: Vec<f32>,
    /// Each sample's id, in batch order.
    pub ids: Vec<String>,
}

/// One sample of a batch (see [`HostBatch`]).
struct Slot {
    id: String,
    views: [Vec<f32>; 4],
    disp: Vec<f32>,
    valid: Vec<f32>,
    /// The left transmission crop and the airlight, when the fog was rendered here.
    fog_truth: Option<(Vec<f32>, [f32; 3])>,
}

impl HostBatch {
    /// The batch cut into `n` consecutive parts whose sizes differ by at most one (the first
    /// ones larger), for data-parallel training; `n` is at most the batch.
    pub fn split(&self, n: usize) -> Vec<HostBatch> {
        let n = n.clamp(1, self.batch.max(1));
        let px = self.height * self.width;
        let fog_truth = self.t_left.len() == self.batch * px;
        let mut out = Vec::with_capacity(n);
        let mut start = 0;
        for k in 0..n {
            let len = self.batch / n + usize::from(k < self.batch % n);
            let cut = |v: &[f32], per: usize| {
                if v.is_empty() {
                    Vec::new()
                } else {
                    v[start * per..(start + len) * per].to_vec()
                }
            };
            out.push(HostBatch {
                batch: len,
                height: self.height,
                width: self.width,
                clean_left: cut(&self.clean_left, 3 * px),
                clean_right: cut(&self.clean_right, 3 * px),
                fog_left: cut(&self.fog_left, 3 * px),
                fog_right: cut(&self.fog_right, 3 * px),
                disp: cut(&self.disp, px),
                valid: cut(&self.valid, px),
                t_left: if fog_truth {
                    cut(&self.t_left, px)
                } else {
                    Vec::new()
                },
                airlight: if fog_truth {
                    cut(&self.airlight, 3)
                } else {
                    Vec::new()
                },
                ids: self.ids[start..start + len].to_vec(),
            });
            start += len;
        }
        out
    }

    /// One of the image fields as `[B, 3, H, W]`.
    pub fn images(&self, v: &[f32], dev: &Device) -> Tensor<4> {
        Tensor::from_data(
            TensorData::new(v.to_vec(), [self.batch, 3, self.height, self.width]),
            dev,
        )
    }

    /// Disparity and validity mask, `[B, 1, H, W]` each.
    pub fn disparity(&self, dev: &Device) -> (Tensor<4>, Tensor<4>) {
        let s = [self.batch, 1, self.height, self.width];
        (
            Tensor::from_data(TensorData::new(self.disp.clone(), s), dev),
            Tensor::from_data(TensorData::new(self.valid.clone(), s), dev),
        )
    }

    /// Mean end-point error of a prediction over the supervised pixels: `pred` is
    /// `[k·B, 1, H, W]`, k stacked copies of the batch (clean and foggy halves) scored alike.
    pub fn epe(&self, pred: Tensor<4>) -> f32 {
        let v: Vec<f32> = pred.into_data().try_to_vec().unwrap_or_default();
        let n = self.disp.len();
        let (mut s, mut c) = (0.0f64, 0.0f64);
        for (i, p) in v.iter().enumerate() {
            let k = i % n.max(1);
            if self.valid[k] > 0.0 {
                s += f64::from((p - self.disp[k]).abs());
                c += 1.0;
            }
        }
        if c > 0.0 { (s / c) as f32 } else { f32::NAN }
    }

    /// The left transmission `[B, 1, H, W]` and airlight `[B, 3]`, if the fog was rendered on
    /// the fly for every sample.
    pub fn fog_truth(&self, dev: &Device) -> Option<(Tensor<4>, Tensor<2>)> {
        let n = self.batch * self.height * self.width;
        (self.t_left.len() == n && self.airlight.len() == 3 * self.batch).then(|| {
            (
                Tensor::from_data(
                    TensorData::new(
                        self.t_left.clone(),
                        [self.batch, 1, self.height, self.width],
                    ),
                    dev,
                ),
                Tensor::from_data(TensorData::new(self.airlight.clone(), [self.batch, 3]), dev),
            )
        })
    }
}

/// Draws batches from a pool.
pub(crate) struct Sampler {
    pub pool: Pool,
    pub fog: Option<FogPlan>,
    pub augment: AugmentConfig,
    pub batch: usize,
    pub seed: u64,
    /// Ground truth at or above this is not supervised (RAFT-Stereo: 700; many works: 192).
    pub max_disp: Option<f32>,
}

/// Planar CHW 0…255 (8-bit quantised) copy of a crop of an image.
fn crop_chw(img: &Image, x0: usize, y0: usize, w: usize, h: usize, out: &mut Vec<f32>) {
    let img = if img.channels == 3 {
        img.clone()
    } else {
        img.to_rgb()
    };
    for c in 0..3 {
        for y in y0..y0 + h {
            let row = img.row(y);
            out.extend((x0..x0 + w).map(|x| f32::from(quantize8(row[x * 3 + c]))));
        }
    }
}

/// Brightness, contrast and saturation factors.
#[derive(Clone, Copy)]
struct Jitter {
    brightness: f32,
    contrast: f32,
    saturation: f32,
}

impl Jitter {
    fn draw(rng: &mut Rng, j: f64) -> Self {
        let mut f = || rng.uniform(1.0 - j, 1.0 + j) as f32;
        Jitter {
            brightness: f(),
            contrast: f(),
            saturation: f(),
        }
    }

    /// Applies to a planar RGB 0…255 block of `n` pixels starting at `start`.
    fn apply(&self, v: &mut [f32], n: usize) {
        let mean: f32 = {
            let gray: f32 = (0..n)
                .map(|i| 0.299 * v[i] + 0.587 * v[n + i] + 0.114 * v[2 * n + i])
                .sum();
            gray / n as f32
        };
        for i in 0..n {
            let g = 0.299 * v[i] + 0.587 * v[n + i] + 0.114 * v[2 * n + i];
            for c in 0..3 {
                let x = v[c * n + i] * self.brightness;
                let x = g * self.brightness + (x - g * self.brightness) * self.saturation;
                let x = mean * self.brightness + (x - mean * self.brightness) * self.contrast;
                v[c * n + i] = x.clamp(0.0, 255.0).round();
            }
        }
    }
}

impl Sampler {
    /// The pool index of batch slot `slot` at step `step`: epochs are seeded permutations.
    pub fn index(&self, step: usize, slot: usize) -> (usize, usize) {
        let n = self.pool.items.len();
        let k = step * self.batch + slot;
        let (epoch, pos) = (k / n, k % n);
        let mut order: Vec<usize> = (0..n).collect();
        let mut rng = Rng::new(sample_seed(self.seed, &format!("epoch/{epoch}")));
        for i in (1..n).rev() {
            let j = rng.below(i as u64 + 1) as usize;
            order.swap(i, j);
        }
        (order[pos], epoch)
    }

    /// The batch of training step `step` (0-based).
    pub fn batch(&self, step: usize) -> Result<HostBatch, TrainError> {
        let [ch, cw] = self.augment.crop;
        let parts: Vec<Result<_, TrainError>> = (0..self.batch)
            .into_par_iter()
            .map(|slot| self.slot(step, slot, ch, cw))
            .collect();
        let mut b = HostBatch {
            batch: self.batch,
            height: ch,
            width: cw,
            ..Default::default()
        };
        let mut all_truth = true;
        for p in parts {
            let Slot {
                id,
                views: [cl, cr, fl, fr],
                disp,
                valid,
                fog_truth,
            } = p?;
            b.ids.push(id);
            b.clean_left.extend(cl);
            b.clean_right.extend(cr);
            b.fog_left.extend(fl);
            b.fog_right.extend(fr);
            b.disp.extend(disp);
            b.valid.extend(valid);
            match fog_truth {
                Some((t, a)) if all_truth => {
                    b.t_left.extend(t);
                    b.airlight.extend(a);
                }
                _ => all_truth = false,
            }
        }
        if !all_truth {
            b.t_left.clear();
            b.airlight.clear();
        }
        Ok(b)
    }

    fn slot(&self, step: usize, slot: usize, ch: usize, cw: usize) -> Result<Slot, TrainError> {
        let (idx, epoch) = self.index(step, slot);
        let item = &self.pool.items[idx];
        let (l, r) = &item.clean;
        if l.width < cw || l.height < ch {
            return Err(data_err(format!(
                "crop {ch}x{cw} (h×w) does not fit sample {} of {}x{}",
                item.id, l.height, l.width
            )));
        }
        let fogged;
        let mut truth = None;
        let (fl, fr) = match (&item.fog, &self.fog) {
            (Some((a, b)), _) => (a, b),
            (None, Some(plan)) => {
                let key = format!("{}#{epoch}", item.id);
                let p = plan.fog(
                    &key,
                    l,
                    r,
                    &item.disp_left,
                    item.disp_right.as_ref(),
                    item.calib.clone(),
                )?;
                truth = Some((p.t_left, plan.draw(&key).params.airlight));
                fogged = (p.left, p.right);
                (&fogged.0, &fogged.1)
            }
            (None, None) => (l, r),
        };
        let mut rng = Rng::new(sample_seed(self.seed, &format!("crop/{step}/{slot}")));
        let x0 = rng.below((l.width - cw + 1) as u64) as usize;
        let y0 = rng.below((l.height - ch + 1) as u64) as usize;
        let mut views: Vec<Vec<f32>> = vec![];
        for img in [l, r, fl, fr] {
            let mut v = Vec::with_capacity(3 * ch * cw);
            crop_chw(img, x0, y0, cw, ch, &mut v);
            views.push(v);
        }
        if self.augment.jitter > 0.0 {
            let j = Jitter::draw(&mut rng, self.augment.jitter);
            let jr = if rng.next_f64() < self.augment.asymmetric {
                Jitter::draw(&mut rng, self.augment.jitter)
            } else {
                j
            };
            for (k, v) in views.iter_mut().enumerate() {
                let which = if k % 2 == 0 { j } else { jr };
                which.apply(v, ch * cw);
            }
        }
        let mut disp = Vec::with_capacity(ch * cw);
        let mut valid = Vec::with_capacity(ch * cw);
        for y in y0..y0 + ch {
            for &d in &item.disp_left.row(y)[x0..x0 + cw] {
                let ok = d.is_finite() && self.max_disp.is_none_or(|m| d < m);
                disp.push(if ok { d } else { 0.0 });
                valid.push(if ok { 1.0 } else { 0.0 });
            }
        }
        let fog_truth = truth.map(|(t, a): (Vec<f32>, [f32; 3])| {
            let t_crop = (y0..y0 + ch)
                .flat_map(|y| t[y * l.width + x0..y * l.width + x0 + cw].iter().copied())
                .collect();
            (t_crop, a)
        });
        let mut it = views.into_iter();
        let mut next = || it.next().unwrap_or_default();
        Ok(Slot {
            id: item.id.clone(),
            views: [next(), next(), next(), next()],
            disp,
            valid,
            fog_truth,
        })
    }
}

/// The fog plan of a `[fog]` table, if any, for data whose camera sits at `camera`.
pub fn fog_plan(
    spec: Option<&FogSpec>,
    seed: u64,
    camera: Option<fogsynth::spec::CameraHeight>,
) -> Result<Option<FogPlan>, TrainError> {
    Ok(match spec {
        Some(s) => Some(s.plan_for(seed, camera)?),
        None => None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sampler(batch: usize) -> Sampler {
        let data = DataConfig {
            count: 5,
            width: 64,
            height: 48,
            ..Default::default()
        };
        let spec = FogSpec::visibility(30.0);
        Sampler {
            pool: Pool::load(&data).unwrap(),
            fog: fog_plan(Some(&spec), 3, None).unwrap(),
            augment: AugmentConfig {
                crop: [32, 48],
                ..Default::default()
            },
            batch,
            seed: 9,
            max_disp: None,
        }
    }

    #[test]
    fn epochs_are_permutations_and_batches_are_reproducible() {
        let s = sampler(2);
        let mut seen: Vec<usize> = (0..5).map(|k| s.index(k / 2, k % 2).0).collect();
        seen.sort();
        assert_eq!(seen, vec![0, 1, 2, 3, 4]);
        let a = s.batch(3).unwrap();
        assert_eq!(a, s.batch(3).unwrap());
        assert_ne!(a, s.batch(4).unwrap());
        assert_eq!(a.clean_left.len(), 2 * 3 * 32 * 48);
        assert!(
            a.clean_left
                .iter()
                .all(|v| (0.0..=255.0).contains(v) && v.fract() == 0.0)
        );
        // Fog brightens the far background towards the airlight: foggy mean above clean mean.
        let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
        assert!(mean(&a.fog_left) > mean(&a.clean_left));
        // FlyingShapes has dense ground truth: every pixel supervised.
        assert!(a.valid.iter().all(|&v| v == 1.0));
    }

    #[test]
    fn fog_rendered_on_the_fly_comes_with_its_transmission_and_airlight() {
        let mut s = sampler(2);
        s.augment.jitter = 0.0;
        let a = s.batch(1).unwrap();
        let n = 32 * 48;
        assert_eq!((a.t_left.len(), a.airlight.len()), (2 * n, 6));
        // Each foggy pixel is J·T + A·(1 − T) of its clean pixel, up to 8-bit rounding.
        for k in 0..2 {
            for c in 0..3 {
                for i in (0..n).step_by(37) {
                    let t = a.t_left[k * n + i];
                    let j = a.clean_left[(k * 3 + c) * n + i] / 255.0;
                    let want = j * t + a.airlight[k * 3 + c] * (1.0 - t);
                    let got = a.fog_left[(k * 3 + c) * n + i] / 255.0;
                    assert!((got - want).abs() < 1.5 / 255.0, "{got} vs {want}");
                }
            }
        }
    }

    #[test]
    fn a_crop_larger_than_the_images_is_an_error_naming_the_sample() {
        let mut s = sampler(1);
        s.augment.crop = [100, 48];
        let e = s.batch(0).unwrap_err().to_string();
        assert!(e.contains("does not fit sample"), "{e}");
    }
}
