//! The shipped joint dehaze-and-match networks (SDNet, SSMDNet, FoggyStereo `-tiny`) on fresh
//! foggy FlyingShapes scenes, a seed and size no training config, validation set or benchmark
//! uses, scored as a user would (`synth --write-transmission`, `predict --aux`, `eval`):
//! each matches the foggy pairs better than SGM, each transmission map follows the depth
//! better than the best constant map (the true transmission's own median, which no estimator
//! could know), and each airlight is closer than the middle of the airlight range. A regression
//! check on these scenes, not a general claim: on two other fresh sets (docs/joint.md) SSMDNet
//! falls behind SGM at 640×384 and its airlight behind the constant at 448×320.

mod common;
use common::*;
use std::path::{Path, PathBuf};

/// `--model NAME` alone is the shipped weights (`weights/NAME-tiny-flyingshapes/NAME.cfd`).
const SHIPPED: [&str; 3] = ["sdnet", "ssmdnet", "foggystereo"];

/// Predicts every pair of the fogged set; `aux` gets the fog estimates of models that make them.
fn predict(model: &str, fogged: &Path, out: &Path, aux: Option<&Path>) {
    let mut args = vec![
        "predict",
        "--model",
        model,
        "--root",
        s(fogged),
        "--out",
        s(out),
    ];
    if let Some(a) = aux {
        args.extend(["--aux", s(a)]);
    }
    ok(&args);
}

#[test]
fn the_shipped_joint_networks_beat_sgm_and_constant_fog_estimates() {
    let dir = tempfile::tempdir().unwrap();
    let fs: PathBuf = dir.path().join("fs");
    let count = 6;
    generate_flyingshapes(&fs, count, "384x256", 9402);
    // Fog as the training configs draw it: β and grey airlight over the first author's
    // SceneFlow ranges, the dataset's own camera.
    let fogged = dir.path().join("fogged");
    ok(&[
        "synth",
        "--root",
        s(&fs),
        "--out",
        s(&fogged),
        "--beta-range",
        "0.02:0.30",
        "--airlight-range",
        "0.8:1.0",
        "--seed",
        "5",
        "--write-transmission",
    ]);
    let sgm_pred = dir.path().join("sgm");
    predict("sgm:paths=8,disp=128", &fogged, &sgm_pred, None);
    let sgm = sceneflow_epe(&sgm_pred, &fs, count);

    // The best constant transmission map for the MAE (each image's true median everywhere)
    // and the middle of the airlight range.
    let constant = dir.path().join("constant");
    std::fs::create_dir_all(&constant).unwrap();
    for i in 0..count {
        let id = format!("{i:06}");
        let path = fogged.join(format!("transmission/left/{id}.pfm"));
        let mut t = stereo_io::read_disparity(&path, None).unwrap();
        let mut sorted = t.data.clone();
        sorted.sort_by(f32::total_cmp);
        let median = sorted[sorted.len() / 2];
        t.data.iter_mut().for_each(|v| *v = median);
        let [tp, ap] = stereo_io::fog_estimate::paths(&constant, &id);
        stereo_io::write_disparity(&tp, &t, None).unwrap();
        stereo_io::fog_estimate::write_airlight(&ap, [0.9; 3]).unwrap();
    }
    let fog_scores = |est: &Path| {
        let v = json_of(&[
            "eval",
            "--protocol",
            "fog",
            "--pred",
            s(est),
            "--root",
            s(&fogged),
        ]);
        let f = |k: &str| v[k].as_f64().unwrap_or_else(|| panic!("{k}: {v}"));
        (f("transmission_mae"), f("airlight_error"))
    };
    let (base_mae, base_air) = fog_scores(&constant);

    for name in SHIPPED {
        let (pred, aux) = (
            dir.path().join(name),
            dir.path().join(format!("{name}-fog")),
        );
        predict(name, &fogged, &pred, Some(&aux));
        let net = sceneflow_epe(&pred, &fs, count);
        let (mae, air) = fog_scores(&aux);
        eprintln!(
            "{name}: EPE {net:.3} px (SGM {sgm:.3}); transmission MAE {mae:.4} (constant {base_mae:.4}); airlight error {air:.4} (constant {base_air:.4})"
        );
        assert!(
            net < sgm,
            "{name}: the shipped weights' foggy EPE {net:.3} px is not below SGM's {sgm:.3} px"
        );
        assert!(
            mae < base_mae,
            "{name}: transmission MAE {mae:.4} is not below the best constant map's {base_mae:.4}"
        );
        assert!(
            air < base_air,
            "{name}: airlight error {air:.4} is not below a constant 0.9's {base_air:.4}"
        );
    }
}
