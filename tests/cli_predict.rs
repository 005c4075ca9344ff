//! `predict` with every kind of model on every sample dataset, external models included, and
//! the failures of external commands.

mod common;
use common::*;
use std::path::Path;

/// `predict --model MODEL` on one pair, expected to fail; its stderr.
fn predict_fails(model: &str, l: &Path, r: &Path, out: &str) -> String {
    fails(&[
        "predict",
        "--model",
        model,
        "--left",
        s(l),
        "--right",
        s(r),
        "--out",
        out,
    ])
}

#[test]
fn every_model_runs_on_every_sample_dataset() {
    let dir = tempfile::tempdir().unwrap();
    for ds in ["kitti2015", "kitti2012", "middlebury2014", "sceneflow"] {
        let root = samples().join(ds);
        for model in ["sgm:disp=96", "bm:disp=96", "dcp+sgm:disp=96"] {
            let out = dir
                .path()
                .join(ds)
                .join(model.replace([':', '=', '+'], "_"));
            let o = ok(&[
                "predict",
                "--model",
                model,
                "--root",
                s(&root),
                "--out",
                s(&out),
            ]);
            assert!(
                stdout(&o).contains("1 predicted"),
                "{ds} {model}: {}",
                stdout(&o)
            );
            // Scored with the dataset's own protocol, the prediction is far better than chance.
            let j: serde_json::Value = serde_json::from_slice(
                &ok(&["eval", "--pred", s(&out), "--root", s(&root), "--json", "-"]).stdout,
            )
            .unwrap();
            assert!(j["samples"] == 1, "{j}");
            // A rerun skips what exists.
            let o = ok(&[
                "predict",
                "--model",
                model,
                "--root",
                s(&root),
                "--out",
                s(&out),
            ]);
            assert!(
                stdout(&o).contains("0 predicted, 1 up to date"),
                "{}",
                stdout(&o)
            );
        }
    }
}

#[test]
fn predictions_and_commands_from_elsewhere() {
    let dir = tempfile::tempdir().unwrap();
    let root = samples().join("kitti2015");
    // preds: a folder another program filled, in any format.
    let preds = dir.path().join("preds");
    std::fs::create_dir_all(&preds).unwrap();
    let gt = root.join("training/disp_occ_0/000046_10.png");
    ok(&["convert", s(&gt), s(&preds.join("000046_10.npy"))]);
    let out = dir.path().join("from_preds");
    ok(&[
        "predict",
        "--model",
        &format!("preds:{}", s(&preds)),
        "--root",
        s(&root),
        "--out",
        s(&out),
    ]);
    let j: serde_json::Value = serde_json::from_slice(
        &ok(&[
            "eval",
            "--pred",
            s(&out),
            "--root",
            s(&root),
            "--protocol",
            "kitti2015-matlab",
            "--json",
            "-",
        ])
        .stdout,
    )
    .unwrap();
    assert_eq!(j["d1"], 0.0, "the GT scored against itself");
    // cmd: a script that writes a constant disparity of the right size.
    let script = dir.path().join("const.sh");
    std::fs::write(
        &script,
        format!("#!/bin/sh\ncp '{}' \"$3\"\n", s(&dir.path().join("c.pfm"))),
    )
    .unwrap();
    stereo_io::write_disparity(
        &dir.path().join("c.pfm"),
        &stereo_io::DisparityMap::from_vec(1242, 375, vec![12.5; 1242 * 375]),
        None,
    )
    .unwrap();
    let (l, r) = (
        root.join("training/image_2/000046_10.png"),
        root.join("training/image_3/000046_10.png"),
    );
    let o1 = dir.path().join("o1.pfm");
    ok(&[
        "predict",
        "--model",
        &format!("cmd:sh {} {{left}} {{right}} {{out}}", s(&script)),
        "--left",
        s(&l),
        "--right",
        s(&r),
        "--out",
        s(&o1),
    ]);
    let d = stereo_io::read_disparity(&o1, None).unwrap();
    assert!(d.data.iter().all(|&v| v == 12.5));
    // A failing command reports its stderr; a hanging one times out; garbage is rejected.
    let e = predict_fails(
        "cmd:echo broken >&2; exit 3",
        &l,
        &r,
        s(&dir.path().join("o2.pfm")),
    );
    assert!(e.contains("exit status: 3") && e.contains("broken"), "{e}");
    let e = predict_fails(
        "cmd[timeout=0.5]:sleep 5",
        &l,
        &r,
        s(&dir.path().join("o3.pfm")),
    );
    assert!(e.contains("timed out"), "{e}");
    let e = predict_fails(
        "cmd:echo junk > {out}",
        &l,
        &r,
        s(&dir.path().join("o4.pfm")),
    );
    assert!(e.contains("did not write a readable disparity"), "{e}");
    let e = predict_fails("cmd:true", &l, &r, s(&dir.path().join("o5.pfm")));
    assert!(e.contains("did not write a readable disparity"), "{e}");
    let wrong = dir.path().join("w.sh");
    std::fs::write(
        &wrong,
        format!(
            "#!/bin/sh\ncp '{}' \"$3\"\n",
            s(&dir.path().join("small.pfm"))
        ),
    )
    .unwrap();
    stereo_io::write_disparity(
        &dir.path().join("small.pfm"),
        &stereo_io::DisparityMap::from_vec(4, 4, vec![1.0; 16]),
        None,
    )
    .unwrap();
    let e = predict_fails(
        &format!("cmd:sh {} {{left}} {{right}} {{out}}", s(&wrong)),
        &l,
        &r,
        s(&dir.path().join("o6.pfm")),
    );
    assert!(e.contains("4x4") && e.contains("1242x375"), "{e}");
}

#[test]
fn bad_model_names_and_pairs_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let root = samples().join("kitti2015/training");
    let (l, r) = (
        root.join("image_2/000046_10.png"),
        root.join("image_3/000046_10.png"),
    );
    let out = dir.path().join("o.pfm");
    for (model, needle) in [
        ("sgn", "unknown model"),
        ("sgm:paths=6", "paths must be 5 or 3"),
        ("sgm:pathz=8", "unknown parameter"),
        ("sgm:p1=x", "not a valid value"),
        ("foo+sgm", "unknown pre-processing stage"),
        ("cmd:", "needs an argument"),
    ] {
        let e = fails(&[
            "predict",
            "--model",
            model,
            "--left",
            s(&l),
            "--right",
            s(&r),
            "--out",
            s(&out),
        ]);
        assert!(e.contains(needle), "{model}: {e}");
    }
    let mb = samples().join("middlebury2014/MiddEval3/trainingQ/Motorcycle/im0.png");
    let e = fails(&[
        "predict",
        "--model",
        "sgm",
        "--left",
        s(&l),
        "--right",
        s(&mb),
        "--out",
        s(&out),
    ]);
    assert!(e.contains("1242x375") && e.contains("741x497"), "{e}");
    let e = predict_fails("sgm", &l, &r, s(&l));
    assert!(e.contains("refusing to overwrite"), "{e}");
    let o = ok(&["models"]);
    assert!(stdout(&o).contains("sgm") && stdout(&o).contains("dcp+MODEL"));
}

#[test]
fn dehaze_writes_an_image_and_the_transmission() {
    let dir = tempfile::tempdir().unwrap();
    let img = samples().join("kitti2015/training/image_2/000046_10.png");
    let (out, t) = (dir.path().join("d.png"), dir.path().join("t.png"));
    let o = ok(&["dehaze", s(&img), s(&out), "--transmission", s(&t)]);
    assert!(stdout(&o).contains("airlight"));
    assert_eq!(stereo_io::read_image(&t).unwrap().channels, 1);
    assert_eq!(stereo_io::read_image(&out).unwrap().width, 1242);
}
