//! `onnx:` through the CLI: `predict` on one pair against values derived by hand from the
//! images, a bench whose cache notices a changed model file, and a broken file's error.

mod common;
#[path = "../crates/onnx/tests/common/mod.rs"]
mod graphs;
use common::*;
use std::path::Path;
use stereo_io::{Image, read_disparity, read_image, write_image};

/// A 50×30 pair (not a multiple of the padding) with a different red value in every column.
fn write_pair(dir: &Path) -> (std::path::PathBuf, std::path::PathBuf) {
    let (w, h) = (50, 30);
    let mut l = Vec::new();
    for y in 0..h {
        for x in 0..w {
            l.extend([x as f32 * 5.0 / 255.0, y as f32 * 8.0 / 255.0, 0.5]);
        }
    }
    let r: Vec<f32> = l.iter().map(|v| v * 0.5).collect();
    let (lp, rp) = (dir.join("left.png"), dir.join("right.png"));
    write_image(&lp, &Image::from_vec(w, h, 3, l)).unwrap();
    write_image(&rp, &Image::from_vec(w, h, 3, r)).unwrap();
    (lp, rp)
}

/// `predict --model SPEC` on the pair into `out`.
fn predict_args<'a>(spec: &'a str, lp: &'a Path, rp: &'a Path, out: &'a Path) -> [&'a str; 9] {
    [
        "predict",
        "--model",
        spec,
        "--left",
        s(lp),
        "--right",
        s(rp),
        "--out",
        s(out),
    ]
}

#[test]
fn predict_runs_an_onnx_network_on_one_pair() {
    let dir = tempfile::tempdir().unwrap();
    let (lp, rp) = write_pair(dir.path());
    let net = dir.path().join("red.onnx");
    std::fs::write(&net, graphs::red_channel_model()).unwrap();
    let out = dir.path().join("d.pfm");
    let spec = format!("onnx:{}", net.display());
    ok(&predict_args(&spec, &lp, &rp, &out));
    let d = read_disparity(&out, None).unwrap();
    let left = read_image(&lp).unwrap();
    assert_eq!((d.width, d.height), (50, 30));
    for y in 0..30 {
        for x in 0..50 {
            let want = 255.0 * left.data[(y * 50 + x) * 3];
            assert!((d.data[y * 50 + x] - want).abs() < 1e-3, "({x},{y})");
        }
    }
    // A flow is negated; range=1 divides by 255.
    let flow = dir.path().join("f.pfm");
    let spec = format!("onnx:{},flow=1,range=1", net.display());
    ok(&predict_args(&spec, &lp, &rp, &flow));
    let f = read_disparity(&flow, None).unwrap();
    for (a, b) in f.data.iter().zip(&d.data) {
        assert!((a + b / 255.0).abs() < 1e-5);
    }
}

#[test]
fn a_broken_onnx_file_is_an_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let (lp, rp) = write_pair(dir.path());
    let net = dir.path().join("broken.onnx");
    let bytes = graphs::red_channel_model();
    std::fs::write(&net, &bytes[..bytes.len() / 2]).unwrap();
    let out = dir.path().join("d.pfm");
    let spec = format!("onnx:{}", net.display());
    let e = fails(&predict_args(&spec, &lp, &rp, &out));
    assert!(
        e.contains("broken.onnx") && e.contains("not an ONNX model"),
        "{e}"
    );
    assert!(!out.exists());
    let e = fails(&predict_args("onnx:x.onnx,pad=0", &lp, &rp, &out));
    assert!(e.contains("pad=0"), "{e}");
}

#[test]
fn a_bench_cache_notices_a_changed_model_file() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("fs");
    generate_flyingshapes(&root, 2, "64x48", 3);
    let net = dir.path().join("net.onnx");
    let cfg = dir.path().join("bench.toml");
    std::fs::write(
        &cfg,
        format!(
            "title = \"onnx\"\nseed = 1\n[[dataset]]\nname = \"fs\"\nroot = {:?}\nprotocol = \"sceneflow\"\nmetrics = [\"epe\"]\nmax_disp = 16\n[[condition]]\nname = \"clean\"\n[[model]]\nname = \"net\"\nspec = \"onnx:{},range=1\"\n",
            s(&root),
            s(&net)
        ),
    )
    .unwrap();
    let cache = dir.path().join("cache");
    let run = |out: &str| {
        let o = dir.path().join(out);
        ok(&["bench", s(&cfg), "--out", s(&o), "--cache", s(&cache)]);
        std::fs::read_to_string(o.join("per_sample.csv")).unwrap()
    };
    std::fs::write(&net, graphs::red_channel_model()).unwrap();
    let red = run("a");
    std::fs::write(&net, graphs::difference_model()).unwrap();
    let diff = run("b");
    assert_ne!(red, diff, "the second model's maps, not the cached first's");
    std::fs::write(&net, graphs::red_channel_model()).unwrap();
    assert_eq!(run("c"), red);
}
