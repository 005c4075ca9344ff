//! Joint dehaze-and-match networks end to end: `train` with `network = "sdnet"` / `"ssmdnet"` /
//! `"foggystereo"` (validation, best weights, curves), `predict --model sdnet:W` with `--aux`
//! writing the transmission and airlight estimates, and the errors of models that make none or
//! of weights of another network.

mod common;
use common::*;
use std::path::Path;

const CFG: &str = r#"
network = "sdnet"
steps = 4
batch = 1
seed = 3
checkpoint_every = 2
[model]
preset = "sdnet-tiny"
[data]
count = 2
width = 128
height = 64
seed = 5
[augment]
crop = [64, 128]
jitter = 0.0
[fog]
visibility = "20:60"
[validate]
every = 2
[validate.data]
count = 1
width = 96
height = 48
seed = 77
"#;

/// The step `train` reports as best, and the log's validated rows as (step, EPE clean, EPE fog).
fn best_and_log(text: &str, out: &Path) -> (usize, Vec<(usize, f64, f64)>) {
    let best = text
        .split("best validation at step ")
        .nth(1)
        .and_then(|t| t.split(':').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("{text}"));
    let log = std::fs::read_to_string(out.join("log.csv")).unwrap();
    let mut lines = log.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let (c, f) = (col("val_epe_clean"), col("val_epe_fog"));
    let rows = lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|r| !r[c].is_empty())
        .map(|r| {
            (
                r[0].parse().unwrap(),
                r[c].parse().unwrap(),
                r[f].parse().unwrap(),
            )
        })
        .collect();
    (best, rows)
}

#[test]
fn best_weights_are_chosen_on_the_pairs_validate_best_names() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("sdnet.toml");
    std::fs::write(&cfg, CFG).unwrap();
    // Each choice with the score it should minimise over (step, EPE clean, EPE fog).
    type Row = (usize, f64, f64);
    type Key = fn(&Row) -> f64;
    let choices: [(&str, Key); 3] = [("all", |r| r.1 + r.2), ("fog", |r| r.2), ("clean", |r| r.1)];
    let mut picked = vec![];
    for (best, key) in choices {
        let out = dir.path().join(best);
        let text = stdout(&ok(&[
            "train",
            "--config",
            s(&cfg),
            "--out",
            s(&out),
            "--set",
            "validate.every=1",
            "--set",
            "steps=6",
            "--set",
            "optim.lr=3e-3",
            "--set",
            "validate.fog={visibility=15.0}",
            "--set",
            &format!("validate.best=\"{best}\""),
        ]));
        let (step, rows) = best_and_log(&text, &out);
        assert_eq!(rows.len(), 6, "{text}");
        let argmin = rows
            .iter()
            .min_by(|a, b| key(a).total_cmp(&key(b)))
            .unwrap()
            .0;
        assert_eq!(step, argmin, "best = {best}: {rows:?}");
        picked.push(step);
    }
    // Under these settings the foggy EPE falls while the clean one rises (deterministic, but
    // by fractions of a percent: new numerics may need other settings), so the choices differ.
    assert_ne!(picked[0], picked[1], "all and fog picked the same step");
}

#[test]
fn sdnet_trains_and_predicts_disparity_with_its_fog_estimates() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("sdnet.toml");
    std::fs::write(&cfg, CFG).unwrap();
    let out = dir.path().join("sdnet");
    let text = stdout(&ok(&["train", "--config", s(&cfg), "--out", s(&out)]));
    assert!(
        text.contains("trained sdnet (4 steps") && text.contains("best validation at step"),
        "{text}"
    );
    let log = std::fs::read_to_string(out.join("log.csv")).unwrap();
    assert_eq!(
        log.lines().next().unwrap(),
        "step,lr,total,disp,trans,air,rehaze,epe,val_epe_clean,val_bad3_clean,val_epe_fog,val_bad3_fog,ms"
    );
    for f in ["model.cfd", "best.cfd", "checkpoint.cfd", "training.png"] {
        assert!(out.join(f).is_file(), "{f}");
    }

    // A pair whose sides are not multiples of 64: padded in, cropped out.
    let fs = dir.path().join("fs");
    let generate = [
        "generate",
        "flyingshapes",
        "--out",
        s(&fs),
        "--count",
        "1",
        "--size",
        "90x50",
        "--seed",
        "9",
    ];
    ok(&generate);
    let (l, r) = (
        fs.join("RGB_cleanpass/left/000000.png"),
        fs.join("RGB_cleanpass/right/000000.png"),
    );
    let model = format!("sdnet:{}", s(&out.join("model.cfd")));
    let (d, aux) = (dir.path().join("d.pfm"), dir.path().join("aux"));
    let args = [
        "predict",
        "--model",
        &model,
        "--left",
        s(&l),
        "--right",
        s(&r),
        "--out",
        s(&d),
        "--aux",
        s(&aux),
    ];
    ok(&args);
    let disp = stereo_io::read_disparity(&d, None).unwrap();
    assert_eq!((disp.width, disp.height), (90, 50));
    assert!(disp.data.iter().all(|v| *v >= 0.0));
    let t = stereo_io::read_disparity(&aux.join("000000.pfm"), None).unwrap();
    assert_eq!((t.width, t.height), (90, 50));
    assert!(t.data.iter().all(|v| *v > 0.0 && *v < 1.0), "a sigmoid");
    let json = std::fs::read_to_string(aux.join("000000.json")).unwrap();
    let a: Vec<f32> = json
        .split(['[', ']'])
        .nth(1)
        .unwrap()
        .split(',')
        .map(|v| v.trim().parse().unwrap())
        .collect();
    assert!(
        a.len() == 3 && a.iter().all(|v| *v > 0.0 && *v < 1.0),
        "{json}"
    );

    // SGM estimates no fog: --aux is an error naming the model.
    let e = fails(&[
        "predict",
        "--model",
        "sgm:disp=16",
        "--left",
        s(&l),
        "--right",
        s(&r),
        "--out",
        s(&dir.path().join("s.pfm")),
        "--aux",
        s(&aux),
    ]);
    assert!(e.contains("--aux") && e.contains("sgm"), "{e}");
    // Weights of another family are refused by name.
    let e = fails(&[
        "predict",
        "--model",
        &format!("sdnet:{}", s(&cfg)),
        "--left",
        s(&l),
        "--right",
        s(&r),
        "--out",
        s(&d),
    ]);
    assert!(e.contains("sdnet.toml"), "{e}");

    // SSMDNet through the same path; its weights are not SDNet's.
    let out2 = dir.path().join("ssmdnet");
    let sets = [
        "train",
        "--config",
        s(&cfg),
        "--out",
        s(&out2),
        "--set",
        "network=\"ssmdnet\"",
        "--set",
        "model.preset=\"ssmdnet-tiny\"",
        "--set",
        "steps=2",
    ];
    assert!(stdout(&ok(&sets)).contains("trained ssmdnet (2 steps"));
    let w2 = out2.join("model.cfd");
    let d2 = dir.path().join("d2.pfm");
    let args = [
        "predict",
        "--model",
        &format!("ssmdnet:{}", s(&w2)),
        "--left",
        s(&l),
        "--right",
        s(&r),
        "--out",
        s(&d2),
    ];
    ok(&args);
    let e = fails(&[
        "predict",
        "--model",
        &format!("sdnet:{}", s(&w2)),
        "--left",
        s(&l),
        "--right",
        s(&r),
        "--out",
        s(&d2),
    ]);
    assert!(e.contains("holds ssmdnet, not sdnet"), "{e}");

    // A dataset: the estimates keep their own ledger, so estimates another model wrote into
    // the folder are not replaced unless asked (--overwrite), and are then redone even where
    // the disparity is up to date.
    let dset = dir.path().join("daux");
    let aux_args = |spec: &str, out: &str, extra: Option<&'static str>| -> Vec<String> {
        let mut a: Vec<String> = vec![
            "predict".into(),
            "--model".into(),
            spec.into(),
            "--root".into(),
            s(&fs).into(),
            "--out".into(),
            s(&dir.path().join(out)).into(),
            "--aux".into(),
            s(&dset).into(),
        ];
        a.extend(extra.map(String::from));
        a
    };
    let aux_of = |spec: &str, out: &str, extra: Option<&'static str>| -> Vec<u8> {
        let a = aux_args(spec, out, extra);
        ok(&a.iter().map(String::as_str).collect::<Vec<_>>());
        std::fs::read(dset.join("000000.pfm")).unwrap()
    };
    let sd = aux_of(&model, "o1", None);
    let ssmd = format!("ssmdnet:{}", s(&w2));
    let a = aux_args(&ssmd, "o2", None);
    let e = fails(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(e.contains("--aux") && e.contains("--overwrite"), "{e}");
    assert_eq!(
        std::fs::read(dset.join("000000.pfm")).unwrap(),
        sd,
        "refused: unchanged"
    );
    let ss = aux_of(&ssmd, "o2", Some("--overwrite"));
    assert_ne!(sd, ss);
    assert_eq!(
        aux_of(&model, "o1", Some("--overwrite")),
        sd,
        "SDNet's estimates are back"
    );
    let e = fails(&[
        "predict",
        "--model",
        &model,
        "--root",
        s(&fs),
        "--out",
        s(&dir.path().join("o3")),
        "--aux",
        s(&fs.join("aux")),
    ]);
    assert!(
        e.contains("--aux") && e.contains("must not be inside the dataset root"),
        "{e}"
    );
}

#[test]
fn foggystereo_trains_and_its_transmission_follows_from_its_disparity() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("fs.toml");
    let text = CFG
        .replace("network = \"sdnet\"", "network = \"foggystereo\"")
        .replace("sdnet-tiny", "foggystereo-tiny")
        .replace("steps = 4", "steps = 2");
    std::fs::write(&cfg, text).unwrap();
    let out = dir.path().join("fst");
    let text = stdout(&ok(&["train", "--config", s(&cfg), "--out", s(&out)]));
    assert!(text.contains("trained foggystereo (2 steps"), "{text}");
    let log = std::fs::read_to_string(out.join("log.csv")).unwrap();
    assert!(
        log.starts_with("step,lr,total,disp,render,render_grey,air,epe,val_epe_clean"),
        "{log}"
    );
    let fs = dir.path().join("scenes");
    ok(&[
        "generate",
        "flyingshapes",
        "--out",
        s(&fs),
        "--count",
        "1",
        "--size",
        "90x50",
        "--seed",
        "9",
    ]);
    let (l, r) = (
        fs.join("RGB_cleanpass/left/000000.png"),
        fs.join("RGB_cleanpass/right/000000.png"),
    );
    let (d, aux) = (dir.path().join("d.pfm"), dir.path().join("aux"));
    let model = format!("foggystereo:{}", s(&out.join("model.cfd")));
    ok(&[
        "predict",
        "--model",
        &model,
        "--left",
        s(&l),
        "--right",
        s(&r),
        "--out",
        s(&d),
        "--aux",
        s(&aux),
    ]);
    let disp = stereo_io::read_disparity(&d, None).unwrap();
    let t = stereo_io::read_disparity(&aux.join("000000.pfm"), None).unwrap();
    assert_eq!(
        (disp.width, disp.height, t.width, t.height),
        (90, 50, 90, 50)
    );
    // t = exp(−β·f·b / max(d, 1)) with one β·f·b for the image: every unclamped pixel gives it.
    let betas: Vec<f32> = disp
        .data
        .iter()
        .zip(&t.data)
        .filter(|(_, t)| **t > 0.01 && **t < 0.99)
        .map(|(d, t)| -t.ln() * d.max(1.0))
        .collect();
    assert!(!betas.is_empty());
    let (lo, hi) = betas
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), v| (a.min(*v), b.max(*v)));
    assert!(hi - lo < 1e-3 * hi.max(1.0), "one extinction: {lo}…{hi}");
    assert!(aux.join("000000.json").is_file());
    let e = fails(&[
        "predict",
        "--model",
        &format!("sdnet:{}", s(&out.join("model.cfd"))),
        "--left",
        s(&l),
        "--right",
        s(&r),
        "--out",
        s(&d),
    ]);
    assert!(e.contains("holds foggystereo, not sdnet"), "{e}");
}
