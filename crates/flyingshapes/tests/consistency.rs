//! FlyingShapes must be exact: the disparity of both views agrees, the images agree
//! photometrically at non-occluded pixels, and the same seed gives the same bytes.

use flyingshapes::photo::{Photo, PhotoBank};
use flyingshapes::scene::{SceneConfig, SceneKind};
use flyingshapes::{render_pair, render_pair_with, write_dataset};
use std::sync::Arc;

/// Bilinear sample of channel `c` of an interleaved RGB row-major image at (x, y) (x continuous).
fn sample_x(img: &[f32], w: usize, y: usize, x: f32, c: usize) -> f32 {
    let x0 = x.floor() as usize;
    let fx = x - x0 as f32;
    let a = img[(y * w + x0) * 3 + c];
    let b = img[(y * w + (x0 + 1).min(w - 1)) * 3 + c];
    a + (b - a) * fx
}

/// Asserts `left(x) = right(x − d)` and that the two disparities agree on visible pixels away
/// from depth edges, over scenes 0–3 of seed 11.
fn assert_consistent(
    cfg: &SceneConfig,
    photos: Option<&Arc<PhotoBank>>,
    min_pixels: usize,
    (mean_max, p99_max): (f32, f32),
) {
    let (mut errs, mut disp_errs, mut occluded) = (Vec::new(), Vec::new(), 0usize);
    for index in 0..4 {
        let p = render_pair_with(cfg, photos, 11, index);
        let (w, h) = (cfg.width, cfg.height);
        for y in 1..h - 1 {
            for x in 1..w - 1 {
                let i = y * w + x;
                if p.occ_left[i] {
                    occluded += 1;
                    continue;
                }
                let d = p.disp_left.data[i];
                // Away from depth edges: the 3×3 neighbourhood lies on one smooth surface.
                let nb = [i - 1, i + 1, i - w, i + w];
                if nb.iter().any(|&j| (p.disp_left.data[j] - d).abs() > 0.5) {
                    continue;
                }
                let xr = x as f32 - d;
                if xr < 1.0 || xr > (w - 2) as f32 {
                    continue;
                }
                // The right view sees the same surface with the same disparity.
                let dr = p.disp_right.data[y * w + xr.round() as usize];
                disp_errs.push((dr - d).abs());
                for c in 0..3 {
                    let l = p.left.data[i * 3 + c];
                    let r = sample_x(&p.right.data, w, y, xr, c);
                    errs.push((l - r).abs() * 255.0);
                }
            }
        }
    }
    errs.sort_by(f32::total_cmp);
    disp_errs.sort_by(f32::total_cmp);
    let mean = errs.iter().sum::<f32>() / errs.len() as f32;
    let p99 = errs[errs.len() * 99 / 100];
    let dp99 = disp_errs[disp_errs.len() * 99 / 100];
    assert!(
        errs.len() > min_pixels,
        "too few pixels checked: {}",
        errs.len()
    );
    assert!(occluded > 0, "scenes with objects must have occlusions");
    assert!(
        mean < mean_max && p99 < p99_max,
        "photometric error: mean {mean:.3}, p99 {p99:.3} grey levels"
    );
    assert!(dp99 < 0.5, "disparity disagreement p99 {dp99}");
}

#[test]
fn left_equals_right_at_x_minus_d_on_visible_pixels() {
    assert_consistent(&SceneConfig::for_size(256, 160), None, 50_000, (1.0, 6.0));
}

/// A stand-in for a photograph: sines of random phase and direction, periods 6–40 px.
fn noise_photo(seed: u64, n: usize) -> Photo {
    let mut rng = stereo_io::seed::Rng::new(seed);
    let waves: Vec<[f64; 4]> = (0..18)
        .map(|_| {
            let a = rng.uniform(0.0, std::f64::consts::TAU);
            let k = std::f64::consts::TAU / rng.uniform(6.0, 40.0);
            [
                k * a.cos(),
                k * a.sin(),
                rng.uniform(0.0, 6.3),
                rng.below(3) as f64,
            ]
        })
        .collect();
    let mut rgb = Vec::with_capacity(n * n * 3);
    for y in 0..n {
        for x in 0..n {
            for c in 0..3 {
                let v: f64 = waves
                    .iter()
                    .filter(|w| w[3] as usize == c)
                    .map(|w| (w[0] * x as f64 + w[1] * y as f64 + w[2]).sin())
                    .sum();
                rgb.push((128.0 + 40.0 * v).clamp(0.0, 255.0) as u8);
            }
        }
    }
    Photo::from_rgb8(n, n, rgb)
}

#[test]
fn streets_and_rooms_with_photo_textures_are_exact_too() {
    let bank = Arc::new(PhotoBank::from_photos(
        vec![noise_photo(1, 64), noise_photo(2, 96)],
        "test",
    ));
    for kind in [SceneKind::Street, SceneKind::Indoor] {
        let mut cfg = SceneConfig::for_size(256, 160);
        cfg.kinds = vec![kind];
        cfg.textures = Some(bank.source());
        // Box creases and lane markings are colour edges at one depth, which the bilinear
        // lookup of the right view blurs: a wider tail than the shapes' smooth patterns, while
        // the geometry itself is held to the same 0.5 px disparity agreement.
        assert_consistent(&cfg, Some(&bank), 20_000, (1.5, 16.0));
        cfg.textures = None;
        assert_consistent(&cfg, None, 20_000, (1.5, 16.0));
    }
}

#[test]
fn default_settings_keep_the_version_2_scenes() {
    // The new settings at their defaults draw nothing: the scene is the one the plain
    // constructor gives, and a one-kind list is the same as the default list.
    let cfg = SceneConfig::for_size(64, 48);
    let mut listed = cfg.clone();
    listed.kinds = vec![SceneKind::Shapes];
    assert_eq!(
        render_pair(&cfg, 9, 2).left.data,
        render_pair(&listed, 9, 2).left.data
    );
    // The manifest of a default set has none of the new keys.
    let text = serde_json::to_string(&cfg).unwrap();
    for key in ["kinds", "baseline", "textures", "photo_share", "realism"] {
        assert!(!text.contains(key), "{key} in {text}");
    }
    // Photos change the pixels but not the geometry.
    let bank = Arc::new(PhotoBank::from_photos(vec![noise_photo(3, 32)], "t"));
    let plain = render_pair(&cfg, 9, 2);
    let photo = render_pair_with(&cfg, Some(&bank), 9, 2);
    assert_ne!(plain.left.data, photo.left.data);
    assert_eq!(plain.disp_left.data.len(), photo.disp_left.data.len());
}

#[test]
fn a_changed_texture_folder_is_refused_by_its_recorded_fingerprint() {
    let tex = tempfile::tempdir().unwrap();
    let img = stereo_io::Image::from_vec(8, 8, 3, (0..192).map(|i| (i % 7) as f32 / 7.0).collect());
    stereo_io::write_image(&tex.path().join("a.png"), &img).unwrap();
    let mut cfg = SceneConfig::for_size(48, 32);
    cfg.textures = Some(PhotoBank::load(tex.path()).unwrap().source());
    let out = tempfile::tempdir().unwrap();
    write_dataset(out.path(), &cfg, 1, 1, &|| {}).unwrap();
    let manifest = std::fs::read_to_string(out.path().join("flyingshapes.json")).unwrap();
    assert!(manifest.contains(&cfg.textures.as_ref().unwrap().sha256));
    let other = stereo_io::Image::from_vec(8, 8, 3, vec![0.3; 192]);
    stereo_io::write_image(&tex.path().join("a.png"), &other).unwrap();
    let e = write_dataset(out.path(), &cfg, 1, 2, &|| {})
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("changed") && e.contains(&tex.path().display().to_string()),
        "{e}"
    );
}

#[test]
fn occluded_pixels_really_are_hidden() {
    // A left pixel marked occluded either falls outside the right image or the right view sees
    // something nearer (larger disparity) at x − d.
    let cfg = SceneConfig::for_size(256, 160);
    let p = render_pair(&cfg, 5, 0);
    let w = cfg.width;
    let (mut checked, mut consistent) = (0, 0);
    for (i, &occ) in p.occ_left.iter().enumerate() {
        if !occ {
            continue;
        }
        let (x, y) = (i % w, i / w);
        let d = p.disp_left.data[i];
        let xr = (x as f32 - d).round();
        checked += 1;
        if xr < 0.0 || p.disp_right.data[y * w + xr as usize] > d + 0.25 {
            consistent += 1;
        }
    }
    assert!(checked > 100);
    assert!(
        f64::from(consistent) / f64::from(checked) > 0.97,
        "{consistent}/{checked}"
    );
}

#[test]
fn same_seed_gives_identical_files_across_thread_counts() {
    let cfg = SceneConfig::for_size(64, 48);
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    one.install(|| write_dataset(a.path(), &cfg, 42, 3, &|| {}))
        .unwrap();
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    two.install(|| write_dataset(&b.path().join("x"), &cfg, 42, 3, &|| {}))
        .unwrap();
    let mut files = Vec::new();
    for kind in [
        "RGB_cleanpass/left",
        "RGB_cleanpass/right",
        "disparity/left",
        "disparity/right",
        "occlusion/left",
    ] {
        for e in std::fs::read_dir(a.path().join(kind)).unwrap() {
            files.push(
                e.unwrap()
                    .path()
                    .strip_prefix(a.path())
                    .unwrap()
                    .to_path_buf(),
            );
        }
    }
    assert_eq!(files.len(), 15);
    files.push("calib.txt".into());
    for f in files {
        let x = std::fs::read(a.path().join(&f)).unwrap();
        let y = std::fs::read(b.path().join("x").join(&f)).unwrap();
        assert!(x == y, "{} differs", f.display());
    }
    // Scene 1 does not depend on how many scenes were asked for.
    let c = tempfile::tempdir().unwrap();
    write_dataset(c.path(), &cfg, 42, 2, &|| {}).unwrap();
    let f = "disparity/left/000001.pfm";
    assert_eq!(
        std::fs::read(a.path().join(f)).unwrap(),
        std::fs::read(c.path().join(f)).unwrap()
    );
    // A different seed gives a different scene.
    let d = tempfile::tempdir().unwrap();
    write_dataset(d.path(), &cfg, 43, 1, &|| {}).unwrap();
    let f = "disparity/left/000000.pfm";
    assert_ne!(
        std::fs::read(a.path().join(f)).unwrap(),
        std::fs::read(d.path().join(f)).unwrap()
    );
}

#[test]
fn other_settings_in_the_same_folder_are_refused() {
    let cfg = SceneConfig::for_size(32, 32);
    let a = tempfile::tempdir().unwrap();
    write_dataset(a.path(), &cfg, 1, 1, &|| {}).unwrap();
    let e = write_dataset(a.path(), &cfg, 2, 1, &|| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("other settings"), "{e}");
    // The same settings resume and extend.
    write_dataset(a.path(), &cfg, 1, 2, &|| {}).unwrap();
    assert!(a.path().join("disparity/left/000001.pfm").is_file());
}

#[test]
fn sky_has_zero_disparity_and_is_read_back_by_the_layout() {
    let mut cfg = SceneConfig::for_size(96, 64);
    cfg.sky = true;
    let p = render_pair(&cfg, 3, 0);
    assert!(p.disp_left.data.contains(&0.0), "sky pixels expected");
    let dir = tempfile::tempdir().unwrap();
    write_dataset(dir.path(), &cfg, 3, 2, &|| {}).unwrap();
    let ds = stereo_io::discover(dir.path(), None, &Default::default()).unwrap();
    assert_eq!(ds.layout, stereo_io::LayoutKind::FlyingShapes);
    assert_eq!(ds.samples.len(), 2);
    let c = ds.samples[0].calibration().unwrap();
    assert!((c.focal - 0.9 * 96.0).abs() < 1e-9 && (c.baseline - 0.2).abs() < 1e-12);
    let d = ds.samples[0]
        .read_disp_left(Some((96, 64)))
        .unwrap()
        .unwrap();
    assert_eq!(d.data, p.disp_left.data);
    let occ = ds.samples[0].read_noc_mask_left().unwrap().unwrap();
    assert_eq!(
        occ.iter().filter(|v| !**v).count(),
        p.occ_left.iter().filter(|v| **v).count()
    );
}
