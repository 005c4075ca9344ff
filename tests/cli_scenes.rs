//! End-to-end checks of the realistic FlyingShapes settings (`generate --kinds --textures
//! --realism --baseline`) and of running a model at a fraction of the resolution (`scale=`).

mod common;
use common::*;
use std::path::Path;

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// A few small "photos": smooth colour patterns written by the test (nothing is shipped).
fn write_photos(dir: &Path) {
    std::fs::create_dir_all(dir.join("nested")).unwrap();
    for (k, name) in ["a.png", "nested/b.png", "c.png"].iter().enumerate() {
        let (w, h) = (40, 30);
        let data = (0..w * h)
            .flat_map(|i| {
                let (x, y) = ((i % w) as f32, (i / w) as f32);
                let t = k as f32 + 1.0;
                [
                    0.5 + 0.4 * (x / (3.0 * t)).sin(),
                    0.5 + 0.4 * (y / 4.0 + t).cos(),
                    0.5 + 0.3 * ((x + y) / 5.0).sin(),
                ]
            })
            .collect();
        let img = stereo_io::Image::from_vec(w, h, 3, data);
        stereo_io::write_image(&dir.join(name), &img).unwrap();
    }
}

fn generate(out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "generate",
        "flyingshapes",
        "--out",
        s(out),
        "--count",
        "3",
        "--size",
        "160x96",
        "--seed",
        "4",
    ];
    args.extend_from_slice(extra);
    ok(&args)
}

#[test]
fn photo_textured_streets_and_rooms_are_reproducible_and_recorded() {
    let dir = tempfile::tempdir().unwrap();
    let photos = dir.path().join("photos");
    write_photos(&photos);
    let settings = [
        "--kinds",
        "street,indoor",
        "--textures",
        s(&photos),
        "--realism",
        "camera,probability=1",
    ];
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    generate(&a, &settings);
    // Another thread count, the same bytes.
    let out = std::process::Command::new(bin())
        .env("RAYON_NUM_THREADS", "1")
        .args([
            "generate",
            "flyingshapes",
            "--out",
            s(&b),
            "--count",
            "3",
            "--size",
            "160x96",
            "--seed",
            "4",
        ])
        .args(settings)
        .output()
        .unwrap();
    succeeded(out, "generate", &settings);
    for f in [
        "RGB_cleanpass/left/000002.png",
        "RGB_cleanpass/right/000001.png",
        "disparity/left/000000.pfm",
        "flyingshapes.json",
    ] {
        assert!(read(&a.join(f)) == read(&b.join(f)), "{f} differs");
    }
    let manifest: serde_json::Value =
        serde_json::from_slice(&read(&a.join("flyingshapes.json"))).unwrap();
    let cfg = &manifest["config"];
    assert_eq!(cfg["kinds"], serde_json::json!(["street", "indoor"]));
    assert_eq!(cfg["textures"]["photos"], 3, "{cfg}");
    assert_eq!(cfg["textures"]["sha256"].as_str().unwrap().len(), 64);
    assert_eq!(cfg["realism"]["probability"], 1.0);
    // `info` reads the set like any FlyingShapes set.
    let o = ok(&["info", s(&a), "--json"]);
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        (j["layout"].as_str(), j["samples"].as_u64()),
        (Some("flyingshapes"), Some(3))
    );
    // The photos show: the same seed without them gives other pixels.
    let plain = dir.path().join("plain");
    generate(&plain, &["--kinds", "street,indoor"]);
    let f = "RGB_cleanpass/left/000000.png";
    assert!(read(&plain.join(f)) != read(&a.join(f)));
    // An edited photo folder is refused when the set is resumed, naming the folder.
    let img = stereo_io::Image::from_vec(4, 4, 3, vec![0.2; 48]);
    stereo_io::write_image(&photos.join("c.png"), &img).unwrap();
    let e = fails(&[
        "generate",
        "flyingshapes",
        "--out",
        s(&a),
        "--count",
        "4",
        "--size",
        "160x96",
        "--seed",
        "4",
        "--kinds",
        "street,indoor",
        "--textures",
        s(&photos),
        "--realism",
        "camera,probability=1",
    ]);
    assert!(e.contains("other settings"), "{e}");
    assert!(!a.join("RGB_cleanpass/left/000003.png").exists());
}

#[test]
fn bad_scene_settings_are_errors_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x");
    let base = [
        "generate",
        "flyingshapes",
        "--out",
        s(&out),
        "--size",
        "64x48",
    ];
    let with = |extra: &[&str]| {
        let mut v = base.to_vec();
        v.extend_from_slice(extra);
        fails(&v)
    };
    let e = with(&["--kinds", "shapes,forest"]);
    assert!(e.contains("--kinds") && e.contains("forest"), "{e}");
    let e = with(&["--realism", "blur=2"]);
    assert!(e.contains("realism") && e.contains("blur"), "{e}");
    let e = with(&["--textures", s(&dir.path().join("none"))]);
    assert!(e.contains("--textures") && e.contains("none"), "{e}");
    std::fs::create_dir(dir.path().join("empty")).unwrap();
    let e = with(&["--textures", s(&dir.path().join("empty"))]);
    assert!(e.contains("no PNG, JPEG or WebP"), "{e}");
    assert!(!out.exists(), "a refused run leaves nothing behind");
}

#[test]
fn a_model_run_at_half_resolution_returns_full_size_disparity() {
    let dir = tempfile::tempdir().unwrap();
    let fs = dir.path().join("fs");
    generate_flyingshapes(&fs, 2, "192x128", 8);
    let full = dir.path().join("full");
    let half = dir.path().join("half");
    ok(&[
        "predict",
        "--model",
        "sgm:disp=48",
        "--root",
        s(&fs),
        "--out",
        s(&full),
    ]);
    ok(&[
        "predict",
        "--model",
        "sgm:disp=48,scale=0.5",
        "--root",
        s(&fs),
        "--out",
        s(&half),
    ]);
    let d = stereo_io::read_disparity(&half.join("000000.pfm"), None).unwrap();
    assert_eq!((d.width, d.height), (192, 128));
    // Half resolution, then doubled: as accurate as full size to within a pixel or so, and not
    // off by the factor 2 a missing rescale would leave.
    let (e_full, e_half) = (sceneflow_epe(&full, &fs, 2), sceneflow_epe(&half, &fs, 2));
    assert!(
        e_half < e_full + 1.5,
        "EPE {e_half} at half size, {e_full} at full"
    );
    let e = fails(&[
        "predict",
        "--model",
        "sgm:scale=0",
        "--root",
        s(&fs),
        "--out",
        s(&dir.path().join("z")),
    ]);
    assert!(e.contains("scale"), "{e}");
}
