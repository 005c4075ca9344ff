//! FlyingShapes: fogbench's embedded stereo dataset, generated, never downloaded.
//!
//! Each scene is a rectified camera pair looking at textured planar patches over a ground plane,
//! in front of a far plane or sky at infinite depth: floating polygons and discs (the original
//! kind), a street (road, facades, cars, poles) or an indoor room (floor, walls, boxes, panels),
//! mixable in one set. Surfaces carry procedural patterns or crops of real photographs from a
//! folder (`photo`), and camera effects (blur, noise, exposure, vignetting, JPEG: `realism`)
//! can be applied to the views. Both views are ray cast, so the disparity of both views is
//! exact and `left(x) = right(x − d)` holds at every non-occluded pixel up to texture sampling
//! and the camera effects. Scenes depend on (seed, index, the photo folder's files) alone: the
//! same settings give byte-identical files whatever the thread count or the number of scenes
//! asked for.
//!
//! It writes the flattened SceneFlow layout plus `calib.txt` and a marker file; reading it back
//! is `stereo-io`'s job. It is not a physically based renderer (no global illumination).

#![warn(missing_docs)]

mod indoor;
pub mod photo;
pub mod realism;
pub mod render;
pub mod scene;
mod street;
pub mod texture;

use photo::PhotoBank;
use scene::{Scene, SceneConfig, random_scene};
use std::path::Path;
use std::sync::Arc;
use stereo_io::calib::{Calibration, middlebury_text};
use stereo_io::seed::{Rng, sample_seed};
use stereo_io::{DisparityMap, Image, IoError, write_disparity, write_image};

pub use render::{Rendered, render};

/// Format version of the generator; bump when the same seed would give different pixels.
/// (Scene kinds, photos and camera effects are settings: with their defaults a set is the
/// version-2 set, byte for byte.)
pub const GENERATOR_VERSION: u32 = 2;

/// Why a dataset could not be written.
#[derive(Debug, thiserror::Error)]
pub enum GenerateError {
    /// Reading or writing the output folder failed.
    #[error(transparent)]
    Io(#[from] IoError),
    /// The settings or the output folder do not allow generation (the message says which).
    #[error("{0}")]
    Config(String),
}

/// The id of scene `index`: six digits.
pub fn sample_id(index: usize) -> String {
    format!("{index:06}")
}

/// Scene `index` of a dataset drawn with `seed`; photo textures read `photos`.
pub fn scene_for(
    cfg: &SceneConfig,
    photos: Option<&Arc<PhotoBank>>,
    seed: u64,
    index: usize,
) -> Scene {
    let mut rng = Rng::new(sample_seed(
        seed,
        &format!("flyingshapes/{}", sample_id(index)),
    ));
    random_scene(cfg, photos, &mut rng)
}

/// Loads the photo bank `cfg.textures` names and checks that its files are still the ones the
/// settings record; `None` when the settings use no photos.
pub fn photos_for(cfg: &SceneConfig) -> Result<Option<Arc<PhotoBank>>, GenerateError> {
    let Some(src) = &cfg.textures else {
        return Ok(None);
    };
    let bank = PhotoBank::load(&src.dir)?;
    if bank.fingerprint() != src.sha256 {
        return Err(GenerateError::Config(format!(
            "--textures {}: its files changed since these settings were made (sha256 {} now, {} recorded)",
            src.dir.display(),
            bank.fingerprint(),
            src.sha256
        )));
    }
    Ok(Some(Arc::new(bank)))
}

/// One rendered sample as fogbench's in-memory types.
pub struct Pair {
    /// Left view, RGB in 0…1.
    pub left: Image,
    /// Right view, RGB in 0…1.
    pub right: Image,
    /// Exact disparity of the left view in pixels (0 for sky).
    pub disp_left: DisparityMap,
    /// Exact disparity of the right view in pixels (0 for sky).
    pub disp_right: DisparityMap,
    /// True where the pixel is occluded in the other view.
    pub occ_left: Vec<bool>,
    /// True where the right-view pixel is occluded in the left view or outside its frame.
    pub occ_right: Vec<bool>,
}

/// Renders scene `index` of the dataset drawn with `seed` with procedural textures only: the
/// sample `write_dataset` writes for settings without `textures` (see [`render_pair_with`]).
pub fn render_pair(cfg: &SceneConfig, seed: u64, index: usize) -> Pair {
    render_pair_with(cfg, None, seed, index)
}

/// Renders scene `index` of the dataset drawn with `seed`, its photo textures read from
/// `photos` (the bank [`photos_for`] loads): the same sample `write_dataset` writes.
pub fn render_pair_with(
    cfg: &SceneConfig,
    photos: Option<&Arc<PhotoBank>>,
    seed: u64,
    index: usize,
) -> Pair {
    let scene = scene_for(cfg, photos, seed, index);
    let r = render(&scene);
    let (w, h) = (cfg.width, cfg.height);
    let mut left = Image::from_vec(w, h, 3, r.left);
    let mut right = Image::from_vec(w, h, 3, r.right);
    if !cfg.realism.is_off() {
        let mut rng = Rng::new(sample_seed(
            seed,
            &format!("flyingshapes-camera/{}", sample_id(index)),
        ));
        cfg.realism.apply(&mut left, &mut right, &mut rng);
    }
    Pair {
        left,
        right,
        disp_left: DisparityMap::from_vec(w, h, r.disp_left),
        disp_right: DisparityMap::from_vec(w, h, r.disp_right),
        occ_left: r.occ_left,
        occ_right: r.occ_right,
    }
}

/// The calibration of every scene of `cfg` (baseline in metres).
pub fn calibration(cfg: &SceneConfig) -> Calibration {
    let c = cfg.camera();
    let mut cal = Calibration::new(c.focal, c.baseline, 0.0, "FlyingShapes calib.txt");
    cal.cx = c.cx;
    cal.cy = c.cy;
    cal
}

/// Contents of the marker file `flyingshapes.json`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Manifest {
    /// Name of the program that wrote the dataset, `fogbench flyingshapes`.
    pub generator: String,
    /// [`GENERATOR_VERSION`] at generation time.
    pub version: u32,
    /// Dataset seed the scenes were drawn with.
    pub seed: u64,
    /// Number of scenes, ids `000000` … count − 1.
    pub count: usize,
    /// Settings every scene was drawn with.
    pub config: SceneConfig,
}

/// The largest side of a scene, in pixels: well past any stereo benchmark's (Middlebury's full
/// resolution is 3000x2000), and small enough that width x height cannot overflow anything.
pub const MAX_SIDE: usize = 16_384;

/// Bytes one rendered pair holds while it is made: two float RGB views, their disparities,
/// occlusion masks, and the encoded files (a generous 64 bytes a pixel).
pub fn pair_bytes(width: usize, height: usize) -> u64 {
    (width as u64) * (height as u64) * 64
}

/// Checks a scene configuration (size, object counts) for `count` scenes, and that one pair per
/// worker thread fits in memory.
pub fn check(cfg: &SceneConfig, count: usize) -> Result<(), GenerateError> {
    if cfg.width < 16 || cfg.height < 16 {
        return Err(GenerateError::Config(format!(
            "size {}x{} is too small (at least 16x16)",
            cfg.width, cfg.height
        )));
    }
    if cfg.width > MAX_SIDE || cfg.height > MAX_SIDE {
        return Err(GenerateError::Config(format!(
            "size {}x{} is too large (at most {MAX_SIDE} on a side)",
            cfg.width, cfg.height
        )));
    }
    let at_once = rayon::current_num_threads().min(count.max(1)) as u64;
    stereo_io::memory::ensure_fits(
        pair_bytes(cfg.width, cfg.height) * at_once,
        &format!("FlyingShapes {}x{} scenes", cfg.width, cfg.height),
    )?;
    if cfg.min_objects > cfg.max_objects {
        return Err(GenerateError::Config(
            "min_objects exceeds max_objects".into(),
        ));
    }
    if count == 0 {
        return Err(GenerateError::Config("count must be at least 1".into()));
    }
    if cfg.kinds.is_empty() {
        return Err(GenerateError::Config(
            "kinds is empty (shapes, street, indoor)".into(),
        ));
    }
    if !(cfg.baseline > 0.0 && cfg.baseline.is_finite()) {
        return Err(GenerateError::Config(format!(
            "baseline {} must be a positive number of metres",
            cfg.baseline
        )));
    }
    if !(0.0..=1.0).contains(&cfg.photo_share) {
        return Err(GenerateError::Config(
            "photo_share must be in [0, 1]".into(),
        ));
    }
    cfg.realism.check().map_err(GenerateError::Config)?;
    Ok(())
}

fn occlusion_image(w: usize, h: usize, occ: &[bool]) -> Image {
    Image::from_vec(
        w,
        h,
        1,
        occ.iter().map(|&o| if o { 1.0 } else { 0.0 }).collect(),
    )
}

fn write_marker(path: &Path, m: &Manifest) -> Result<(), GenerateError> {
    let json = serde_json::to_string_pretty(m).expect("manifest serialises");
    stereo_io::atomic::write_bytes_atomic(path, json.as_bytes())?;
    Ok(())
}

/// Reads the marker of an existing set, checks it was made with the same settings, and returns
/// the manifest to keep; a folder with other content is refused.
fn claim_folder(out: &Path, manifest: &Manifest) -> Result<Manifest, GenerateError> {
    let marker = out.join(stereo_io::layout::FLYINGSHAPES_MARKER);
    let mut kept = manifest.clone();
    match std::fs::read_to_string(&marker) {
        Ok(text) => match serde_json::from_str::<Manifest>(&text) {
            Ok(m)
                if (m.version, m.seed, &m.config)
                    == (manifest.version, manifest.seed, &manifest.config) =>
            {
                kept.count = m.count.max(manifest.count);
            }
            _ => {
                return Err(GenerateError::Config(format!(
                    "{} holds a FlyingShapes set made with other settings; choose another --out",
                    out.display()
                )));
            }
        },
        Err(_) => {
            let non_empty = std::fs::read_dir(out).is_ok_and(|mut d| d.next().is_some());
            if non_empty {
                return Err(GenerateError::Config(format!(
                    "{} exists and is not a FlyingShapes set; choose an empty or new --out",
                    out.display()
                )));
            }
            // The marker goes first, so an interrupted run is resumed only with its own settings.
            write_marker(&marker, &kept)?;
        }
    }
    Ok(kept)
}

/// Writes scenes `0..count` under `out` in the flat SceneFlow layout. Scenes whose six files
/// already exist are skipped, so an interrupted run resumes (only with the same settings).
pub fn write_dataset(
    out: &Path,
    cfg: &SceneConfig,
    seed: u64,
    count: usize,
    progress: &(dyn Fn() + Sync),
) -> Result<(), GenerateError> {
    check(cfg, count)?;
    let photos = photos_for(cfg)?;
    let manifest = Manifest {
        generator: "fogbench flyingshapes".into(),
        version: GENERATOR_VERSION,
        seed,
        count,
        config: cfg.clone(),
    };
    let kept = claim_folder(out, &manifest)?;
    let (w, h) = (cfg.width, cfg.height);
    let path = |kind: &str, view: &str, id: &str, ext: &str| {
        out.join(kind).join(view).join(format!("{id}.{ext}"))
    };
    // Scenes are rendered one after another, each parallel over rows: memory stays bounded.
    for index in 0..count {
        let id = sample_id(index);
        let files = [
            path("RGB_cleanpass", "left", &id, "png"),
            path("RGB_cleanpass", "right", &id, "png"),
            path("disparity", "left", &id, "pfm"),
            path("disparity", "right", &id, "pfm"),
            path("occlusion", "left", &id, "png"),
            path("occlusion", "right", &id, "png"),
        ];
        if files.iter().all(|f| f.is_file()) {
            progress();
            continue;
        }
        let p = render_pair_with(cfg, photos.as_ref(), seed, index);
        write_image(&files[0], &p.left)?;
        write_image(&files[1], &p.right)?;
        write_disparity(&files[2], &p.disp_left, None)?;
        write_disparity(&files[3], &p.disp_right, None)?;
        write_image(&files[4], &occlusion_image(w, h, &p.occ_left))?;
        write_image(&files[5], &occlusion_image(w, h, &p.occ_right))?;
        progress();
    }
    let ndisp = cfg.max_disp.ceil() as usize + 1;
    let calib = middlebury_text(&calibration(cfg), w, h, ndisp);
    stereo_io::atomic::write_bytes_atomic(&out.join("calib.txt"), calib.as_bytes())?;
    write_marker(&out.join(stereo_io::layout::FLYINGSHAPES_MARKER), &kept)
}
