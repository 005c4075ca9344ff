//! Real-fog datasets as their authors distribute them, on miniature copies written here:
//! DrivingStereo's train/test folders (half-size archives and OpenStereo's full-size form) and
//! its weather sets, through `info` and `eval --protocol drivingstereo`.

mod common;
use common::*;
use std::path::Path;

const SEQ: &str = "2018-10-25-07-37-26";
const W: u32 = 24;
const H: u32 = 12;

/// The disparity every miniature frame holds: 8 + x/4 px, with the left column unknown.
fn disp_at(x: u32) -> Option<f32> {
    (x > 0).then(|| 8.0 + x as f32 / 4.0)
}

fn write_view(p: &Path, shade: u8) {
    std::fs::create_dir_all(p.parent().unwrap()).unwrap();
    image::RgbImage::from_fn(W, H, |x, y| {
        image::Rgb([shade, (x * 9) as u8, (y * 17) as u8])
    })
    .save(p)
    .unwrap();
}

/// A uint16 PNG with `v = d · scale`, 0 where unknown.
fn write_disp(p: &Path, scale: f32) {
    std::fs::create_dir_all(p.parent().unwrap()).unwrap();
    image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_fn(W, H, |x, _| {
        image::Luma([disp_at(x).map_or(0, |d| (d * scale).round() as u16)])
    })
    .save(p)
    .unwrap();
}

fn write_calib(p: &Path) {
    std::fs::create_dir_all(p.parent().unwrap()).unwrap();
    std::fs::write(
        p,
        "T_103: -5.449150e-01 -1.550000e-04 -2.260000e-03\n\
         P_rect_101: 1.001496e+3 0 4.526664e+2 0 0 1.001496e+3 1.942570e+2 0 0 0 1 0\n\
         P_rect_103: 1.001496e+3 0 4.526664e+2 -1.091469e+3 0 1.001496e+3 1.942570e+2 0 0 0 1 0\n",
    )
    .unwrap();
}

/// One weather-set frame: both views and the disparity (`v = d · scale`).
fn write_weather_frame(root: &Path, weather: &str, size: &str, stem: &str, scale: f32) {
    let path =
        |kind: &str, ext: &str| root.join(format!("{weather}/{kind}-{size}-size/{stem}.{ext}"));
    write_view(&path("left-image", "jpg"), 110);
    write_view(&path("right-image", "jpg"), 70);
    write_disp(&path("disparity-map", "png"), scale);
}

/// A 1-channel PFM (bottom row first) of the true disparity plus `offset`.
fn write_pred(p: &Path, offset: f32) {
    std::fs::create_dir_all(p.parent().unwrap()).unwrap();
    let mut bytes = format!("Pf\n{W} {H}\n-1\n").into_bytes();
    for _ in 0..H {
        for x in 0..W {
            let d = disp_at(x).unwrap_or(0.0) + offset;
            bytes.extend_from_slice(&d.to_le_bytes());
        }
    }
    std::fs::write(p, bytes).unwrap();
}

fn eval_epe(root: &Path, pred: &Path, extra: &[&str]) -> serde_json::Value {
    let mut args = vec![
        "eval",
        "--root",
        s(root),
        "--pred",
        s(pred),
        "--protocol",
        "drivingstereo",
        "--json",
        "-",
    ];
    args.extend_from_slice(extra);
    serde_json::from_slice(&ok(&args).stdout).unwrap()
}

#[test]
fn drivingstereo_train_test_in_both_distributed_forms() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("DrivingStereo");
    // The half-size archives: `train-left-image/<seq>/<seq>_<ts>.jpg`, disparity ÷ 256.
    let frames = ["2018-10-25-07-40-08-139", "2018-10-25-07-40-08-639"];
    for ts in frames {
        let stem = format!("{SEQ}_{ts}");
        write_view(&root.join(format!("train-left-image/{SEQ}/{stem}.jpg")), 90);
        write_view(
            &root.join(format!("train-right-image/{SEQ}/{stem}.jpg")),
            60,
        );
        write_disp(
            &root.join(format!("train-disparity-map/{SEQ}/{stem}.png")),
            256.0,
        );
    }
    // OpenStereo's full-size test form: `test-left-image/left-image-full-size/<seq>/…png`, ÷ 128.
    let stem = format!("{SEQ}_2018-10-25-07-41-00-000");
    for (kind, shade) in [("left", 80), ("right", 50)] {
        write_view(
            &root.join(format!(
                "test-{kind}-image/{kind}-image-full-size/{SEQ}/{stem}.png"
            )),
            shade,
        );
    }
    write_disp(
        &root.join(format!(
            "test-disparity-map/disparity-map-full-size/{SEQ}/{stem}.png"
        )),
        128.0,
    );
    write_calib(&root.join(format!("calib_train/half-image-calib/{SEQ}.txt")));

    let info: serde_json::Value =
        serde_json::from_slice(&ok(&["info", s(&root), "--json"]).stdout).unwrap();
    assert_eq!(info["layout"], "drivingstereo", "{info}");
    assert_eq!(info["samples"], 3, "{info}");
    // Train frames find calib_train/half-image-calib/<seq>.txt; the test split looks in
    // calib_test/, which this copy lacks.
    assert_eq!(info["with_calibration"], 2, "{info}");
    assert_eq!(info["with_disp_left"], 3, "{info}");

    // Predictions equal to the truth score 0 at both sizes: each map read with its own scale.
    let pred = dir.path().join("pred");
    for ts in frames {
        write_pred(&pred.join(format!("train/half/{SEQ}_{ts}.pfm")), 0.0);
    }
    write_pred(&pred.join(format!("test/full/{stem}.pfm")), 0.0);
    let j = eval_epe(&root, &pred, &[]);
    assert_eq!(j["epe"], 0.0, "{j}");
    assert_eq!(j["valid_pixels"], 3 * (W - 1) * H, "{j}");
    // 1.5 px off everywhere: EPE 1.5, bad-1 all, bad-2 none, D1 none.
    for ts in frames {
        write_pred(&pred.join(format!("train/half/{SEQ}_{ts}.pfm")), 1.5);
    }
    write_pred(&pred.join(format!("test/full/{stem}.pfm")), 1.5);
    let j = eval_epe(&root, &pred, &[]);
    let close = |k: &str, v: f64| (j[k].as_f64().unwrap() - v).abs() < 1e-6;
    assert!(close("epe", 1.5) && close("epe_img", 1.5), "{j}");
    assert!(
        close("bad1", 1.0) && close("bad2", 0.0) && close("d1", 0.0),
        "{j}"
    );
}

#[test]
fn drivingstereo_weather_sets_and_their_split() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("weather");
    // `foggy/left-image-half-size/<seq>_<ts>.jpg` (÷ 256) and rainy at full size (÷ 128).
    let sets = [("foggy", "half", 256.0), ("rainy", "full", 128.0)];
    for (w, size, scale) in sets {
        for i in 0..2 {
            let stem = format!("{SEQ}_2018-10-25-07-40-0{i}-000");
            write_weather_frame(&root, w, size, &stem, scale);
        }
    }
    let info: serde_json::Value =
        serde_json::from_slice(&ok(&["info", s(&root), "--json"]).stdout).unwrap();
    assert_eq!(info["layout"], "drivingstereo-weather", "{info}");
    assert_eq!(info["samples"], 4, "{info}");

    // Only the foggy frames have predictions: `--split weather:foggy` scores them alone.
    let pred = dir.path().join("pred");
    for i in 0..2 {
        write_pred(
            &pred.join(format!("foggy/half/{SEQ}_2018-10-25-07-40-0{i}-000.pfm")),
            0.25,
        );
    }
    let j = eval_epe(&root, &pred, &["--split", "weather:foggy"]);
    assert!((j["epe"].as_f64().unwrap() - 0.25).abs() < 1e-6, "{j}");
    assert_eq!(j["samples"], 2, "{j}");
    // Without the split, the rainy frames' missing predictions are an error naming one.
    let e = fails(&[
        "eval",
        "--root",
        s(&root),
        "--pred",
        s(&pred),
        "--protocol",
        "drivingstereo",
    ]);
    assert!(e.contains("rainy/full/"), "{e}");
    // A weather the set does not have selects nothing, and says so.
    let e = fails(&[
        "eval",
        "--root",
        s(&root),
        "--pred",
        s(&pred),
        "--split",
        "weather:snowy",
    ]);
    assert!(
        e.contains("weather:snowy") && e.contains("selects none"),
        "{e}"
    );
}

#[test]
fn fit_fog_recovers_synth_fog_and_fitted_presets_draw_it_back() {
    let dir = tempfile::tempdir().unwrap();
    let (fs, fog) = (dir.path().join("fs"), dir.path().join("fog"));
    ok(&[
        "generate",
        "flyingshapes",
        "--out",
        s(&fs),
        "--count",
        "3",
        "--size",
        "160x96",
        "--seed",
        "3",
    ]);
    ok(&[
        "synth",
        "--root",
        s(&fs),
        "--out",
        s(&fog),
        "--beta",
        "0.05",
        "--airlight",
        "0.85",
    ]);
    // The fogged copy has no ground truth: its depth is the clean scene's.
    let fit = dir.path().join("fit");
    let o = ok(&[
        "fit-fog",
        "--root",
        s(&fog),
        "--clean-root",
        s(&fs),
        "--out",
        s(&fit),
    ]);
    assert!(stdout(&o).contains("fitted 3 of 3"), "{}", stdout(&o));
    let csv = std::fs::read_to_string(fit.join("fitted.csv")).unwrap();
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let mut betas = Vec::new();
    for l in csv.lines().skip(1) {
        let f: Vec<&str> = l.split(',').collect();
        let beta: f64 = f[col("beta")].parse().unwrap();
        // 8-bit rounding of the render is the only noise: 1 % on β, 0.005 on A.
        assert!((beta - 0.05).abs() < 0.0005, "{l}");
        for c in ["airlight_r", "airlight_g", "airlight_b"] {
            let a: f64 = f[col(c)].parse().unwrap();
            assert!((a - 0.85).abs() < 0.005, "{l}");
        }
        assert_eq!(f[col("method")], "with-clean");
        betas.push(beta);
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fit.join("fitted.json")).unwrap()).unwrap();
    assert_eq!(summary["fitted"], 3, "{summary}");

    // New fog drawn from the fitted pairs: every β of the new manifest is a fitted one.
    let refog = dir.path().join("refog");
    let preset = format!("fitted:{}", fit.join("fitted.csv").display());
    ok(&[
        "synth",
        "--root",
        s(&fs),
        "--out",
        s(&refog),
        "--preset",
        &preset,
    ]);
    let m = std::fs::read_to_string(refog.join("fog_manifest.csv")).unwrap();
    let mh: Vec<&str> = m.lines().next().unwrap().split(',').collect();
    let bcol = mh.iter().position(|h| *h == "beta").unwrap();
    for l in m.lines().skip(1) {
        let b: f64 = l.split(',').nth(bcol).unwrap().parse().unwrap();
        assert!(
            betas.iter().any(|x| (x - b).abs() < 1e-9),
            "{b} not in {betas:?}"
        );
    }
    // A file that is not a fitted manifest is refused by name.
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "beta\n0.1\n").unwrap();
    let e = fails(&[
        "synth",
        "--root",
        s(&fs),
        "--out",
        s(&dir.path().join("x")),
        "--preset",
        &format!("fitted:{}", bad.display()),
    ]);
    assert!(e.contains("bad.csv") && e.contains("airlight_r"), "{e}");
    // The fit never writes into a dataset it reads.
    let e = fails(&[
        "fit-fog",
        "--root",
        s(&fog),
        "--clean-root",
        s(&fs),
        "--out",
        s(&fs.join("fit")),
    ]);
    assert!(e.contains("inside the dataset"), "{e}");
    // Without depth there is nothing to fit against.
    let e = fails(&[
        "fit-fog",
        "--root",
        s(&fog),
        "--out",
        s(&dir.path().join("y")),
    ]);
    assert!(e.contains("no depth or disparity"), "{e}");
}

/// A `.npz` holding one float32 H×W array `arr_0`, stored uncompressed (as `np.savez` does).
fn write_npz(p: &Path, w: usize, h: usize, v: &[f32]) {
    let mut header = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': ({h}, {w}), }}");
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut npy = b"\x93NUMPY\x01\x00".to_vec();
    npy.extend_from_slice(&(header.len() as u16).to_le_bytes());
    npy.extend_from_slice(header.as_bytes());
    for x in v {
        npy.extend_from_slice(&x.to_le_bytes());
    }
    std::fs::create_dir_all(p.parent().unwrap()).unwrap();
    let mut z = zip::ZipWriter::new(std::fs::File::create(p).unwrap());
    let opts =
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    z.start_file("arr_0.npy", opts).unwrap();
    std::io::Write::write_all(&mut z, &npy).unwrap();
    z.finish().unwrap();
}

/// `benchmarks/NAME` with `data/…` roots pointing into `dir`.
fn config_on(name: &str, from: &str, to: &Path, dir: &Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(repo().join("benchmarks").join(name)).unwrap();
    let cfg = dir.join(name);
    std::fs::write(&cfg, text.replace(from, s(to))).unwrap();
    cfg
}

fn bench(cfg: &Path, out: &Path) -> String {
    let o = std::process::Command::new(bin())
        .current_dir(repo())
        .args([
            "bench",
            s(cfg),
            "--out",
            s(out),
            "--cache",
            s(&out.join("cache")),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::read_to_string(out.join("table.md")).unwrap()
}

#[test]
fn the_drivingstereo_weather_config_runs_on_a_miniature_copy() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("drivingstereo");
    for w in ["foggy", "rainy", "sunny", "cloudy"] {
        let stem = format!("{SEQ}_2018-10-25-07-40-00-000");
        write_weather_frame(&root, w, "half", &stem, 256.0);
    }
    let cfg = config_on(
        "drivingstereo-weather.toml",
        "data/drivingstereo",
        &root,
        dir.path(),
    );
    let md = bench(&cfg, &dir.path().join("out"));
    for w in ["foggy", "rainy", "sunny", "cloudy"] {
        assert!(
            md.contains(&format!("## {w} (drivingstereo, 1 sample)")),
            "{md}"
        );
    }
    assert!(
        md.contains("as recorded EPE") && md.contains("| SGM |"),
        "{md}"
    );
}

#[test]
fn the_pixelaccurate_visibility_config_runs_on_a_miniature_copy() {
    // One frame per weather of one scene, at the benchmark's 1920×1024 (its crop is fixed).
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("pixelaccurate");
    let (w, h) = (1920usize, 1024usize);
    let depth: Vec<f32> = (0..w * h)
        .map(|i| {
            if i % 7 == 0 {
                0.0
            } else {
                4.0 + 20.0 * (i / w) as f32 / h as f32
            }
        })
        .collect();
    write_npz(&root.join("intermetric_rgb_left/scene1.npz"), w, h, &depth);
    let img = image::RgbImage::from_fn(w as u32, h as u32, |x, y| {
        image::Rgb([(x % 251) as u8, (y % 241) as u8, ((x + y) % 239) as u8])
    });
    let weathers: Vec<String> = std::iter::once("clear".to_string())
        .chain((20..=100).step_by(5).map(|v| format!("fog{v}")))
        .collect();
    for wth in &weathers {
        for side in ["left", "right"] {
            let p = root.join(format!("rgb_{side}_8bit/scene1_day_{wth}_0.png"));
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            img.save(&p).unwrap();
        }
    }
    let cfg = config_on(
        "pixelaccurate-visibility.toml",
        "data/pixelaccurate",
        &root,
        dir.path(),
    );
    let out = dir.path().join("out");
    let md = bench(&cfg, &out);
    for m in ["RMSE", "ARD", "δ1 (%)"] {
        let t = format!("## {m} against real visibility");
        let table = md
            .split(&t)
            .nth(1)
            .unwrap_or_else(|| panic!("no {t} in\n{md}"));
        let head = table.lines().find(|l| l.starts_with("| Method")).unwrap();
        assert!(
            head.contains("| V = 20 m |") && head.ends_with("| clear |"),
            "{head}"
        );
        assert_eq!(head.matches("V = ").count(), 17, "{head}");
    }
    // Each level's own table is headed by its condition, not by the recorded visibility.
    let own = md
        .split("## fog45 (pixelaccurate, 1 sample)")
        .nth(1)
        .unwrap();
    let head = own.lines().find(|l| l.starts_with("| Method")).unwrap();
    assert!(head.contains("| as recorded RMSE ↓"), "{head}");
    assert!(out.join("robustness.png").is_file());
}
