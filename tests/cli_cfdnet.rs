//! `train`, `predict --model cfdnet:`/`raft-stereo:` and `convert-weights` end to end.

mod common;
use common::*;
use std::path::Path;

/// A 96×64 FlyingShapes set under `dir/fs`.
fn flyingshapes(dir: &Path, count: usize, seed: u64) -> std::path::PathBuf {
    let fs = dir.join("fs");
    let (c, sd) = (count.to_string(), seed.to_string());
    ok(&[
        "generate",
        "flyingshapes",
        "--out",
        s(&fs),
        "--count",
        &c,
        "--size",
        "96x64",
        "--seed",
        &sd,
    ]);
    fs
}

#[test]
fn train_then_predict_then_evaluate_a_student() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("c.toml");
    std::fs::write(
        &cfg,
        "stage = \"student-c\"\nsteps = 2\nbatch = 1\niters = 2\n[data]\ncount = 2\nwidth = 96\nheight = 64\n[augment]\ncrop = [64, 96]\n",
    )
    .unwrap();
    let out = dir.path().join("run");
    let o = ok(&["train", "--config", s(&cfg), "--out", s(&out)]);
    assert!(
        stdout(&o).contains("trained student-c (2 steps"),
        "{}",
        stdout(&o)
    );
    let log = std::fs::read_to_string(out.join("log.csv")).unwrap();
    assert_eq!(log.lines().count(), 3, "header and two steps");
    // A config typo is an error naming the file.
    let e = fails(&[
        "train",
        "--config",
        s(&cfg),
        "--out",
        s(&out),
        "--set",
        "stepz=3",
    ]);
    assert!(e.contains("c.toml") && e.contains("stepz"), "{e}");

    let fs = flyingshapes(dir.path(), 2, 4);
    let model = format!("cfdnet:{},iters=2", s(&out.join("model.cfd")));
    let preds = dir.path().join("preds");
    ok(&[
        "predict",
        "--model",
        &model,
        "--root",
        s(&fs),
        "--out",
        s(&preds),
    ]);
    let d = stereo_io::read_disparity(&preds.join("000000.pfm"), None).unwrap();
    assert_eq!((d.width, d.height), (96, 64));
    assert!(d.data.iter().all(|v| v.is_finite()));
    let e = fails(&[
        "predict",
        "--model",
        "cfdnet:missing.cfd",
        "--root",
        s(&fs),
        "--out",
        s(&preds),
    ]);
    assert!(e.contains("missing.cfd"), "{e}");
}

#[test]
fn official_pth_converts_and_both_forms_predict_the_same() {
    let dir = tempfile::tempdir().unwrap();
    let pth = repo().join("crates/cfdnet/tests/fixtures/raft-stereo/raftstereo-random.pth");
    let cfd = dir.path().join("r.cfd");
    let o = ok(&["convert-weights", s(&pth), s(&cfd)]);
    assert!(
        stdout(&o).contains("3 GRU levels") && stdout(&o).contains("Batch"),
        "{}",
        stdout(&o)
    );
    // A 96×64 pair keeps the full network quick; the outputs of the two forms are identical.
    let fs = flyingshapes(dir.path(), 1, 2);
    let (a, b) = (dir.path().join("a.pfm"), dir.path().join("b.pfm"));
    let left = fs.join("RGB_cleanpass/left/000000.png");
    let right = fs.join("RGB_cleanpass/right/000000.png");
    for (m, o) in [
        (format!("raft-stereo:{},iters=2", s(&pth)), &a),
        (format!("raft-stereo:{},iters=2", s(&cfd)), &b),
    ] {
        ok(&[
            "predict",
            "--model",
            &m,
            "--left",
            s(&left),
            "--right",
            s(&right),
            "--out",
            s(o),
        ]);
    }
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
}

#[test]
fn the_shipped_tiny_weights_load_and_predict() {
    let dir = tempfile::tempdir().unwrap();
    let w = repo().join("weights/cfdnet-tiny-flyingshapes");
    let t = cfdnet::checkpoint::read_meta(&w.join("teacher.cfd")).unwrap();
    let s = cfdnet::checkpoint::read_meta(&w.join("student.cfd")).unwrap();
    assert_eq!((t.kind, t.step), (cfdnet::checkpoint::Kind::Teacher, 500));
    assert_eq!(
        (s.kind, s.stage.as_str()),
        (cfdnet::checkpoint::Kind::Student, "student-dist-cont")
    );
    let fs = flyingshapes(dir.path(), 1, 3);
    let out = dir.path().join("d.pfm");
    let model = format!("cfdnet:{}", s_(&w.join("student.cfd")));
    let left = fs.join("RGB_cleanpass/left/000000.png");
    let right = fs.join("RGB_cleanpass/right/000000.png");
    ok(&[
        "predict",
        "--model",
        &model,
        "--left",
        s_(&left),
        "--right",
        s_(&right),
        "--out",
        s_(&out),
    ]);
    let d = stereo_io::read_disparity(&out, None).unwrap();
    let gt = stereo_io::read_disparity(&fs.join("disparity/left/000000.pfm"), None).unwrap();
    let epe: f32 = d
        .data
        .iter()
        .zip(&gt.data)
        .map(|(a, b)| (a - b).abs())
        .sum::<f32>()
        / d.data.len() as f32;
    // Trained weights, not noise: well below predicting zero everywhere (measured: 1.50 px
    // against 2.68 px on this 96×64 scene; an untrained tiny network is no better than zero).
    let zero: f32 = gt.data.iter().map(|b| b.abs()).sum::<f32>() / gt.data.len() as f32;
    assert!(epe < 0.7 * zero, "EPE {epe} vs {zero} for all-zero");
}

fn s_(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn devices_are_checked_by_name() {
    let w = repo().join("weights/cfdnet-tiny-flyingshapes/student.cfd");
    let spec = format!("cfdnet:{}", s(&w));
    let dir = tempfile::tempdir().unwrap();
    let fs = flyingshapes(dir.path(), 1, 2);
    let root = ["--root", s(&fs), "--out"];
    // A classical model has no device.
    let e = fails(
        &[
            &["predict", "--model", "sgm", "--device", "wgpu"][..],
            &root,
            &[s(&dir.path().join("a"))],
        ]
        .concat(),
    );
    assert!(
        e.contains("--device wgpu") && e.contains("not a network"),
        "{e}"
    );
    let e = fails(
        &[
            &["predict", "--model", &spec, "--device", "tpu"][..],
            &root,
            &[s(&dir.path().join("b"))],
        ]
        .concat(),
    );
    assert!(e.contains("tpu") && e.contains("unknown device"), "{e}");
    if !cfg!(feature = "wgpu") {
        // This build has no wgpu: the error says how to get one.
        let e = fails(
            &[
                &["predict", "--model", &spec, "--device", "wgpu"][..],
                &root,
                &[s(&dir.path().join("c"))],
            ]
            .concat(),
        );
        assert!(e.contains("--features wgpu"), "{e}");
    }
}

/// The logged (total loss, batch EPE) of every step of a run.
fn losses(out: &Path) -> Vec<(f64, f64)> {
    let log = std::fs::read_to_string(out.join("log.csv")).unwrap();
    let head: Vec<&str> = log.lines().next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let (t, e) = (col("total"), col("epe"));
    log.lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[t].parse().unwrap(), f[e].parse().unwrap())
        })
        .collect()
}

#[test]
fn a_batch_split_over_two_devices_trains_as_the_whole_batch() {
    // Three samples over two devices (parts of 2 and 1), a smooth step (epsilon 1: the update
    // is lr·g, so step 2's loss reads the summed gradients, not Adam's sign of them), no clip.
    // Disparities ≥ 12 px are not supervised, so the parts hold different pixel counts and
    // weighing them by samples instead of pixels would show.
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("c.toml");
    std::fs::write(
        &cfg,
        "stage = \"student-c\"\nsteps = 3\nbatch = 3\niters = 2\n[loss]\nmax_disp = 12\n[optim]\nlr = 0.05\nepsilon = 1.0\nclip = 0.0\nweight_decay = 0.0\nschedule = \"constant\"\n[data]\ncount = 3\nwidth = 96\nheight = 64\n[augment]\ncrop = [64, 96]\n",
    )
    .unwrap();
    let (one, two) = (dir.path().join("one"), dir.path().join("two"));
    ok(&["train", "--config", s(&cfg), "--out", s(&one)]);
    ok(&[
        "train",
        "--config",
        s(&cfg),
        "--out",
        s(&two),
        "--devices",
        "cpu,cpu",
    ]);
    let (a, b) = (losses(&one), losses(&two));
    assert_eq!(a.len(), 3);
    for (step, (x, y)) in a.iter().zip(&b).enumerate() {
        let close = |p: f64, q: f64| (p - q).abs() <= 1e-4 * p.abs();
        assert!(
            close(x.0, y.0) && close(x.1, y.1),
            "step {}: {x:?} vs {y:?}",
            step + 1
        );
    }
    // The steps moved the weights (otherwise equal losses would prove nothing).
    assert!((a[0].0 - a[2].0).abs() > 1e-3, "{a:?}");
    // More devices than samples is refused.
    let e = fails(&[
        "train",
        "--config",
        s(&cfg),
        "--out",
        s(&dir.path().join("x")),
        "--devices",
        "cpu,cpu,cpu,cpu",
    ]);
    assert!(e.contains("4 devices for a batch of 3"), "{e}");
}
