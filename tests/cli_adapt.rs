//! `fogbench adapt` end to end: a network adapted on unlabelled pairs (their ground truth made
//! unreadable, so reading it would fail) writes weights `cfdnet:OUT/model.cfd` loads, an
//! interrupted run resumes to the same bytes, and bad input is a clear error naming the
//! folder, the sample or the file.

mod common;
use common::*;
use std::path::Path;

/// Small crops and few steps: the shipped student stays the network, the test stays short.
const FAST: [&str; 4] = [
    "--set",
    "augment.crop=[64, 128]",
    "--set",
    "checkpoint_every=2",
];

/// `model`'s disparity file for the first pair of the FlyingShapes set at `root`, by `predict`.
fn predict_first_pair(model: &str, root: &Path, out: &Path) -> Vec<u8> {
    ok(&[
        "predict",
        "--model",
        model,
        "--left",
        s(&root.join("RGB_cleanpass/left/000000.png")),
        "--right",
        s(&root.join("RGB_cleanpass/right/000000.png")),
        "--out",
        s(out),
    ]);
    std::fs::read(out).unwrap()
}

fn adapt(model: &str, root: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "adapt",
        "--model",
        model,
        "--root",
        s(root),
        "--out",
        s(out),
    ];
    args.extend(FAST);
    args.extend(extra);
    ok(&args)
}

#[test]
fn adapted_weights_load_and_an_interrupted_run_resumes_to_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let fs = dir.path().join("fs");
    generate_flyingshapes(&fs, 2, "160x96", 4);
    // Ground truth that cannot be read: adaptation must not touch it.
    for view in ["left", "right"] {
        for id in ["000000", "000001"] {
            std::fs::write(fs.join(format!("disparity/{view}/{id}.pfm")), b"not a PFM").unwrap();
        }
    }
    let whole = dir.path().join("whole");
    let o = adapt("cfdnet", &fs, &whole, &["--steps", "4"]);
    assert!(stdout(&o).contains("adapted"), "{}", stdout(&o));
    let log = std::fs::read_to_string(whole.join("log.csv")).unwrap();
    let header = log.lines().next().unwrap();
    for col in [
        "photometric",
        "smoothness",
        "pseudo",
        "fog_consistency",
        "anchor",
    ] {
        assert!(header.contains(col), "{header}");
    }
    assert_eq!(log.lines().count(), 5, "{log}");
    // Every term was computed and is finite.
    for row in log.lines().skip(1) {
        let cells: Vec<&str> = row.split(',').collect();
        for c in &cells[2..8] {
            let v: f64 = c.parse().unwrap_or_else(|_| panic!("{row}"));
            assert!(v.is_finite() && v >= 0.0, "{row}");
        }
    }
    // Two steps, then --resume for the other two: the same weights, byte for byte.
    let halves = dir.path().join("halves");
    adapt(
        "cfdnet",
        &fs,
        &halves,
        &["--steps", "4", "--stop-after", "2"],
    );
    assert!(!halves.join("model.cfd").exists());
    adapt("cfdnet", &fs, &halves, &["--steps", "4", "--resume"]);
    assert_eq!(
        std::fs::read(whole.join("model.cfd")).unwrap(),
        std::fs::read(halves.join("model.cfd")).unwrap(),
        "resumed weights differ"
    );
    // Adapting OUT's own weights into OUT again is refused: the source would be replaced.
    let source = std::fs::read(whole.join("model.cfd")).unwrap();
    let spec = format!("cfdnet:{}", whole.join("model.cfd").display());
    let mut args = vec![
        "adapt",
        "--model",
        &spec,
        "--root",
        s(&fs),
        "--out",
        s(&whole),
        "--overwrite",
        "--steps",
        "1",
    ];
    args.extend(FAST);
    let e = fails(&args);
    assert!(e.contains("model.cfd"), "{e}");
    assert_eq!(std::fs::read(whole.join("model.cfd")).unwrap(), source);
    // The adapted network predicts through the registry like any student, and differs from
    // the source.
    let fs_root = dir.path().join("clean");
    generate_flyingshapes(&fs_root, 1, "160x96", 4);
    let predict = |model: &str, out: &Path| predict_first_pair(model, &fs_root, out);
    let spec = format!("cfdnet:{}", whole.join("model.cfd").display());
    let adapted = predict(&spec, &dir.path().join("a.pfm"));
    let source = predict("cfdnet", &dir.path().join("s.pfm"));
    assert_ne!(adapted, source, "adaptation changed nothing");
}

#[test]
fn bad_input_is_a_clear_error_naming_what_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let run = |model: &str, root: &Path| {
        let mut args = vec![
            "adapt",
            "--model",
            model,
            "--root",
            s(root),
            "--out",
            s(&out),
            "--steps",
            "1",
        ];
        args.extend(FAST);
        fails(&args)
    };
    // A folder with no pairs.
    let empty = dir.path().join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let e = run("cfdnet", &empty);
    assert!(e.contains("empty") && e.contains(s(&empty)), "{e}");
    // A plain folder whose views differ in size.
    let pairs = dir.path().join("pairs");
    for (view, w) in [("left", 64u32), ("right", 48)] {
        std::fs::create_dir_all(pairs.join(view)).unwrap();
        image::RgbImage::new(w, 32)
            .save(pairs.join(view).join("p1.png"))
            .unwrap();
    }
    let e = run("cfdnet", &pairs);
    assert!(e.contains("p1") && e.contains("size"), "{e}");
    // Weights of another family, a teacher, a model that is not a network.
    let fs = dir.path().join("fs");
    generate_flyingshapes(&fs, 1, "160x96", 4);
    let ffa = repo().join("weights/ffa-tiny-flyingshapes/ffa.cfd");
    if ffa.exists() {
        let e = run(&format!("cfdnet:{}", ffa.display()), &fs);
        assert!(e.contains(s(&ffa)), "{e}");
    }
    let e = run("cfdnet:teacher", &fs);
    assert!(e.contains("teacher"), "{e}");
    let e = run("sgm", &fs);
    assert!(e.contains("not a network"), "{e}");
    assert!(!out.join("model.cfd").exists());
}

#[test]
fn joint_networks_adapt_and_load_as_their_own_family() {
    let dir = tempfile::tempdir().unwrap();
    let fs = dir.path().join("fs");
    generate_flyingshapes(&fs, 2, "160x96", 4);
    let predict = |model: &str, out: &Path| predict_first_pair(model, &fs, out);
    for (name, file) in [
        ("sdnet", "weights/sdnet-tiny-flyingshapes/sdnet.cfd"),
        (
            "foggystereo",
            "weights/foggystereo-tiny-flyingshapes/foggystereo.cfd",
        ),
    ] {
        let out = dir.path().join(name);
        let o = adapt(name, &fs, &out, &["--steps", "2"]);
        assert!(stdout(&o).contains("adapted"), "{}", stdout(&o));
        let spec = format!("{name}:{}", out.join("model.cfd").display());
        let adapted = predict(&spec, &dir.path().join(format!("{name}-a.pfm")));
        let source = predict(
            &format!("{name}:{}", repo().join(file).display()),
            &dir.path().join(format!("{name}-s.pfm")),
        );
        assert_ne!(adapted, source, "{name}: adaptation changed nothing");
    }
    // Weights of another joint network under this one's name.
    let ssmdnet = repo().join("weights/ssmdnet-tiny-flyingshapes/ssmdnet.cfd");
    let out = dir.path().join("wrong");
    let e = fails(&[
        "adapt",
        "--model",
        &format!("sdnet:{}", ssmdnet.display()),
        "--root",
        s(&fs),
        "--out",
        s(&out),
    ]);
    assert!(e.contains(s(&ssmdnet)) && e.contains("ssmdnet"), "{e}");
    assert!(!out.exists() || !out.join("model.cfd").exists());
}
