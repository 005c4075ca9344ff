//! FlyingShapes must be exact: the disparity of both views agrees, the images agree
//! photometrically at non-occluded pixels, and the same seed gives the same bytes.

use flyingshapes::scene::SceneConfig;
use flyingshapes::{render_pair, write_dataset};

/// Bilinear sample of channel `c` of an interleaved RGB row-major image at (x, y) (x continuous).
fn sample_x(img: &[f32], w: usize, y: usize, x: f32, c: usize) -> f32 {
    let x0 = x.floor() as usize;
    let fx = x - x0 as f32;
    let a = img[(y * w + x0) * 3 + c];
    let b = img[(y * w + (x0 + 1).min(w - 1)) * 3 + c];
    a + (b - a) * fx
}

#[test]
fn left_equals_right_at_x_minus_d_on_visible_pixels() {
    let cfg = SceneConfig::for_size(256, 160);
    let (mut errs, mut disp_errs, mut occluded) = (Vec::new(), Vec::new(), 0usize);
    for index in 0..4 {
        let p = render_pair(&cfg, 11, index);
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
        errs.len() > 50_000,
        "too few pixels checked: {}",
        errs.len()
    );
    assert!(occluded > 0, "scenes with objects must have occlusions");
    assert!(
        mean < 1.0 && p99 < 6.0,
        "photometric error: mean {mean:.3}, p99 {p99:.3} grey levels"
    );
    assert!(dp99 < 0.5, "disparity disagreement p99 {dp99}");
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
