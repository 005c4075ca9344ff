//! Fog estimates scored end to end: `synth --write-transmission` writes each view's
//! transmission (e^(−β·f·b/d) under homogeneous fog, and never outliving the images it belongs
//! to), `eval --protocol fog` scores estimate files against it, and `bench` gives a joint
//! network's fog-estimate table with the same numbers.

mod common;
use common::*;
use std::collections::HashMap;
use std::path::Path;

/// The manifest's rows as maps from column name to value.
fn manifest(dir: &Path) -> Vec<HashMap<String, String>> {
    let bytes = std::fs::read(dir.join("fog_manifest.csv")).unwrap();
    let mut recs = stereo_io::csv::records(&bytes).map(|r| r.unwrap().1);
    let header = recs.next().unwrap();
    recs.map(|r| header.iter().cloned().zip(r).collect())
        .collect()
}

fn synth(data: &Path, out: &Path, extra: &[&str]) {
    let mut args = vec!["synth", "--root", s(data), "--out", s(out), "--seed", "3"];
    args.extend(extra);
    ok(&args);
}

#[test]
fn synth_writes_the_transmission_of_both_views_and_never_a_stale_one() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("fs");
    generate_flyingshapes(&data, 2, "96x64", 21);
    let out = dir.path().join("fog");
    synth(&data, &out, &["--visibility", "30", "--write-transmission"]);
    for row in manifest(&out) {
        let id = &row["sample_id"];
        let f = |k: &str| row[k].parse::<f64>().unwrap();
        let fb = f("focal") * f("baseline");
        let beta = f("beta");
        for (side, gt) in [("left", "disparity/left"), ("right", "disparity/right")] {
            let t =
                stereo_io::read_disparity(&out.join(format!("transmission/{side}/{id}.pfm")), None)
                    .unwrap();
            let d = stereo_io::read_disparity(&data.join(format!("{gt}/{id}.pfm")), None).unwrap();
            assert_eq!((t.width, t.height), (96, 64));
            for (t, d) in t.data.iter().zip(&d.data).filter(|(_, d)| **d > 0.0) {
                let want = (-beta * fb / f64::from(*d)).exp();
                assert!(
                    (f64::from(*t) - want).abs() < 1e-5,
                    "{side} {id}: {t} vs {want}"
                );
            }
        }
    }
    // Other fog without the flag: the old transmission goes with the old images.
    synth(&data, &out, &["--visibility", "60"]);
    assert!(!out.join("transmission/left/000000.pfm").exists());
    // The images are up to date but the transmission is missing: the sample is redone.
    synth(&data, &out, &["--visibility", "60", "--write-transmission"]);
    assert!(out.join("transmission/right/000001.pfm").is_file());
}

#[test]
fn eval_scores_fog_estimates_against_the_rendered_fog_by_hand() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("fs");
    generate_flyingshapes(&data, 2, "64x48", 8);
    let out = dir.path().join("fog");
    synth(
        &data,
        &out,
        &[
            "--visibility-range",
            "20:80",
            "--airlight",
            "0.8",
            "--write-transmission",
        ],
    );
    // Estimates: the true transmission 0.1 off everywhere (within [0, 1]), airlight 0.85
    // (0.05 off).
    let est = dir.path().join("est");
    for id in ["000000", "000001"] {
        let mut t =
            stereo_io::read_disparity(&out.join(format!("transmission/left/{id}.pfm")), None)
                .unwrap();
        t.data
            .iter_mut()
            .for_each(|v| *v = if *v >= 0.1 { *v - 0.1 } else { *v + 0.1 });
        let [tp, ap] = stereo_io::fog_estimate::paths(&est, id);
        std::fs::create_dir_all(&est).unwrap();
        stereo_io::write_disparity(&tp, &t, None).unwrap();
        stereo_io::fog_estimate::write_airlight(&ap, [0.85; 3]).unwrap();
    }
    let json = dir.path().join("fog.json");
    ok(&[
        "eval",
        "--protocol",
        "fog",
        "--pred",
        s(&est),
        "--root",
        s(&out),
        "--json",
        s(&json),
    ]);
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let f = |k: &str| v[k].as_f64().unwrap();
    assert_eq!(v["samples"], 2);
    assert!((f("transmission_mae") - 0.1).abs() < 1e-6, "{v}");
    assert!((f("transmission_rmse") - 0.1).abs() < 1e-6, "{v}");
    assert!((f("airlight_error") - 0.05).abs() < 1e-6, "{v}");
    // Without the rendered transmission the command says how to get it.
    let bare = dir.path().join("bare");
    synth(&data, &bare, &["--visibility", "40"]);
    let e = fails(&[
        "eval",
        "--protocol",
        "fog",
        "--pred",
        s(&est),
        "--root",
        s(&bare),
    ]);
    assert!(
        e.contains("--write-transmission") && e.contains("000000"),
        "{e}"
    );
}

#[test]
fn bench_scores_a_joint_networks_fog_estimates_as_eval_does() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("sd.toml");
    std::fs::write(
        &cfg,
        r#"
network = "sdnet"
steps = 2
batch = 1
seed = 3
[model]
preset = "sdnet-tiny"
[data]
count = 1
width = 128
height = 64
[augment]
crop = [64, 128]
jitter = 0.0
[fog]
visibility = 40.0
"#,
    )
    .unwrap();
    let w = dir.path().join("sd");
    ok(&["train", "--config", s(&cfg), "--out", s(&w)]);
    let bench = dir.path().join("b.toml");
    let weights = w.join("model.cfd");
    std::fs::write(
        &bench,
        format!(
            r#"
title = "fog estimates"
seed = 4
[[dataset]]
name = "fs"
flyingshapes = {{ count = 2, width = 96, height = 64, seed = 5 }}
[[condition]]
name = "clean"
[[condition]]
name = "v30"
fog = {{ visibility = 30, airlight = 0.9 }}
[[model]]
name = "SGM"
spec = "sgm:disp=32"
[[model]]
name = "SDNet"
spec = "sdnet:{}"
"#,
            s(&weights)
        ),
    )
    .unwrap();
    let res = dir.path().join("res");
    ok(&[
        "bench",
        s(&bench),
        "--out",
        s(&res),
        "--cache",
        s(&dir.path().join("cache")),
    ]);
    let report = std::fs::read_to_string(res.join("report.md")).unwrap();
    assert!(report.contains("## Fog estimates"), "{report}");
    let csv = std::fs::read_to_string(res.join("fog_estimates.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    // One row: SDNet under the foggy condition (SGM estimates no fog; clean has none).
    assert_eq!(rows.len(), 1, "{csv}");
    let f: Vec<&str> = rows[0].split(',').collect();
    assert_eq!(&f[..4], ["fs", "v30", "SDNet", "2"], "{csv}");

    // The same estimates through predict --aux and eval --protocol fog give the same numbers.
    let sdnet = format!("sdnet:{}", s(&weights));
    let fogged_of_bench = std::fs::read_dir(dir.path().join("cache/fog"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.to_string_lossy().contains("v30"))
        .unwrap();
    let aux = dir.path().join("aux");
    ok(&[
        "predict",
        "--model",
        &sdnet,
        "--root",
        s(&fogged_of_bench),
        "--out",
        s(&dir.path().join("p")),
        "--aux",
        s(&aux),
    ]);
    let json = dir.path().join("e.json");
    ok(&[
        "eval",
        "--protocol",
        "fog",
        "--pred",
        s(&aux),
        "--root",
        s(&fogged_of_bench),
        "--json",
        s(&json),
    ]);
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let close = |k: &str, i: usize| {
        let a = v[k].as_f64().unwrap();
        let b: f64 = f[i].parse().unwrap();
        assert!((a - b).abs() < 1e-5, "{k}: eval {a}, bench {b}");
    };
    close("transmission_mae", 4);
    close("transmission_rmse", 5);
    close("airlight_error", 6);
}
