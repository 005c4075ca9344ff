//! `fogbench export` through the CLI: the shipped tiny student exported, run by `onnx:` on a
//! pair that needs padding, equals `predict` with the student itself; bad requests are errors
//! naming the model or the size, and leave no file behind.

mod common;
use common::*;
use stereo_io::{Image, read_disparity, write_image};

fn write_pair(dir: &std::path::Path, w: usize, h: usize) -> [std::path::PathBuf; 2] {
    let view = |shift: f32| {
        let mut v = Vec::with_capacity(w * h * 3);
        for y in 0..h {
            for x in 0..w {
                for c in 0..3 {
                    let t = (x as f32 + shift) * 0.29 + y as f32 * 0.13 + c as f32;
                    v.push(0.5 + 0.3 * t.sin() + 0.15 * (0.5 * t).cos());
                }
            }
        }
        Image::from_vec(w, h, 3, v)
    };
    let (lp, rp) = (dir.join("left.png"), dir.join("right.png"));
    write_image(&lp, &view(0.0)).unwrap();
    write_image(&rp, &view(4.0)).unwrap();
    [lp, rp]
}

#[test]
fn an_exported_student_predicts_what_the_student_predicts() {
    let dir = tempfile::tempdir().unwrap();
    let weights = repo().join("weights/cfdnet-tiny-flyingshapes/student.cfd");
    let spec = format!("cfdnet:{}", weights.display());
    let onnx = dir.path().join("student.onnx");
    let out = stdout(&ok(&["export", "--model", &spec, "--out", s(&onnx)]));
    assert!(
        out.contains("dynamic sides") && out.contains("opset 17"),
        "{out}"
    );
    let [lp, rp] = write_pair(dir.path(), 100, 70); // padded to 128 × 96
    let (own, exported) = (dir.path().join("own.pfm"), dir.path().join("onnx.pfm"));
    let onnx_spec = format!("onnx:{}", onnx.display());
    for (m, o) in [(&spec, &own), (&onnx_spec, &exported)] {
        ok(&[
            "predict",
            "--model",
            m,
            "--left",
            s(&lp),
            "--right",
            s(&rp),
            "--out",
            s(o),
        ]);
    }
    let (a, b) = (
        read_disparity(&own, None).unwrap(),
        read_disparity(&exported, None).unwrap(),
    );
    assert_eq!((a.width, a.height), (100, 70));
    let diff = a
        .data
        .iter()
        .zip(&b.data)
        .map(|(x, y)| (x - y).abs())
        .fold(0f32, f32::max);
    assert!(
        a.data.iter().any(|v| v.abs() > 0.1),
        "the student predicts something"
    );
    assert!(diff <= 1e-4, "onnx: {diff} px from the student");
}

#[test]
fn bad_exports_name_the_problem_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.onnx");
    let tiny = format!(
        "cfdnet:{}",
        repo()
            .join("weights/cfdnet-tiny-flyingshapes/student.cfd")
            .display()
    );
    for (args, want) in [
        (
            vec!["--model", tiny.as_str(), "--height", "100", "--width", "96"],
            "multiples of 32",
        ),
        (vec!["--model", "sgm"], "not a network"),
        (vec!["--model", "dcp"], "dcp is no network"),
        (vec!["--model", "ffa"], "needs the dehazer's weights"),
        (
            vec!["--model", "onnx:/nonexistent.onnx"],
            "already an ONNX file",
        ),
        (vec!["--model", "dcp+cfdnet"], "not a pipeline"),
        (vec!["--model", "cfdnet,device=cpu"], "device"),
        (
            vec!["--model", "cfdnet:/nonexistent/w.cfd"],
            "/nonexistent/w.cfd",
        ),
    ] {
        let mut a = vec!["export", "--out", s(&out)];
        a.extend(args);
        let err = fails(&a);
        assert!(err.contains(want), "{a:?}: {err}");
        assert!(!out.exists(), "{a:?} left a file");
    }
    // The weights themselves are never the output.
    let copy = dir.path().join("w.cfd");
    std::fs::copy(
        repo().join("weights/cfdnet-tiny-flyingshapes/student.cfd"),
        &copy,
    )
    .unwrap();
    let before = std::fs::read(&copy).unwrap();
    let spec = format!("cfdnet:{}", copy.display());
    fails(&["export", "--model", &spec, "--out", s(&copy)]);
    assert_eq!(std::fs::read(&copy).unwrap(), before);
}
