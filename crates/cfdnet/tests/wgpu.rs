//! The networks on burn's wgpu backend against burn-flex, with the same weights: the tiny
//! student's prediction, two training steps' losses (the second after a wgpu backward pass and
//! an optimizer step that depends smoothly on the gradients), and RAFT-Stereo from official-format weights. Built only with the `wgpu`
//! feature; without a GPU, Debian's software Vulkan driver (mesa-vulkan-drivers) runs it.
#![cfg(feature = "wgpu")]

use cfdnet::inference::NetMatcher;
use cfdnet::train::{Start, Trainer};
use matcher::{Matcher, StereoInput};
use std::path::{Path, PathBuf};

/// A 96×64 FlyingShapes pair.
fn pair() -> (stereo_io::Image, stereo_io::Image) {
    let cfg = flyingshapes::scene::SceneConfig::for_size(96, 64);
    let p = flyingshapes::render_pair(&cfg, 11, 0);
    (p.left, p.right)
}

fn max_diff(a: &stereo_io::DisparityMap, b: &stereo_io::DisparityMap) -> f32 {
    assert_eq!((a.width, a.height), (b.width, b.height));
    a.data
        .iter()
        .zip(&b.data)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max)
}

fn predict(weights: &Path, iters: usize, device: &str) -> stereo_io::DisparityMap {
    let m = NetMatcher::open("net", weights, Some(iters), device, true).unwrap();
    let (l, r) = pair();
    m.predict(&StereoInput::new(&l, &r)).unwrap()
}

const CONFIG: &str = "stage = \"student-c\"\nsteps = 2\nbatch = 1\niters = 2\nseed = 4\n\
    [data]\ncount = 2\nwidth = 96\nheight = 64\n[augment]\ncrop = [64, 96]\n";

/// The optimizer of the compared runs. AdamW's first step moves every weight by about ±lr
/// whatever its gradient's size (m̂/√v̂ = g/|g|), so weights whose gradient is rounding noise
/// would move by lr in a direction that noise picks, and the second step's loss would compare
/// the two backends' noise (1.4e-3 apart in one build). With epsilon = 1 the step is
/// lr·g/(|g| + 1) ≈ lr·g, so the second loss depends smoothly on the gradients; lr = 0.5 (the
/// clip keeps the step's norm ≤ 0.5) makes it depend on them enough that a wrong backward pass
/// shows.
const SMOOTH_STEP: [&str; 2] = ["optim.lr=0.5", "optim.epsilon=1.0"];

/// Trains CONFIG with `sets` overrides into `dir/name`; returns the total loss of each step.
fn train(dir: &Path, name: &str, sets: &[String]) -> (PathBuf, Vec<f32>) {
    let cfg = dir.join(format!("{name}.toml"));
    std::fs::write(&cfg, CONFIG).unwrap();
    let out = dir.join(name);
    let t = Trainer::new(&cfg, &out, sets).unwrap();
    let mut losses = vec![];
    t.run(Start::Fresh, None, &mut |l| losses.push(l.total))
        .unwrap();
    (out.join("model.cfd"), losses)
}

#[test]
fn tiny_student_predicts_and_trains_on_wgpu_as_on_flex() {
    let dir = tempfile::tempdir().unwrap();
    // Weights from a short CPU run, then the same start on both devices.
    let (w, _) = train(dir.path(), "init", &[]);
    let flex = predict(&w, 4, "cpu");
    let gpu = predict(&w, 4, "wgpu");
    let d = max_diff(&flex, &gpu);
    println!("tiny student, 4 iterations: max |wgpu - flex| = {d:e} px");
    assert!(d <= 1e-4, "{d}");

    let init = format!("init={:?}", w.to_str().unwrap());
    let sets = |device: &str| {
        let mut s = vec![init.clone(), format!("device={device:?}")];
        s.extend(SMOOTH_STEP.map(String::from));
        s
    };
    let (_, on_cpu) = train(dir.path(), "cpu", &sets("cpu"));
    let (_, on_gpu) = train(dir.path(), "gpu", &sets("wgpu"));
    println!("losses flex {on_cpu:?} wgpu {on_gpu:?}");
    assert_eq!(on_cpu.len(), 2);
    for (a, b) in on_cpu.iter().zip(&on_gpu) {
        assert!(
            (a - b).abs() <= 1e-4 * a.abs().max(1.0),
            "flex {a} vs wgpu {b}"
        );
    }
}

#[test]
fn raft_stereo_from_official_weights_on_wgpu_matches_flex() {
    let w = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/raft-stereo/raftstereo-random.pth");
    let flex = predict(&w, 2, "cpu");
    let gpu = predict(&w, 2, "wgpu");
    let d = max_diff(&flex, &gpu);
    println!("raft-stereo, 2 iterations, 96x64: max |wgpu - flex| = {d:e} px");
    assert!(d <= 1e-4, "{d}");
}
