//! `cfdnet::export`: the ONNX graph of a network, run by tract through the `onnx:` model, gives
//! the network's own disparities (random weights, every architecture option the presets use),
//! at the exported fixed size and, exported with dynamic sides, at a size that needs padding.

use burn::prelude::*;
use cfdnet::checkpoint::{self, Meta, Network};
use cfdnet::config::{ConverterKind, NormKind, RaftStereoConfig};
use cfdnet::export::export_file;
use cfdnet::inference::NetMatcher;
use matcher::{Matcher, StereoInput};
use onnx::{OnnxMatcher, OnnxOptions};
use stereo_io::Image;

/// A textured pair: the right view is the left shifted by 3 px, with a smooth pattern.
fn pair(w: usize, h: usize) -> (Image, Image) {
    let tex = |x: f32, y: f32, c: usize| {
        let v = (x * 0.37 + y * 0.11 + c as f32).sin() * 0.3
            + (x * 0.05 - y * 0.21 + 2.0 * c as f32).cos() * 0.2
            + 0.5;
        v.clamp(0.0, 1.0)
    };
    let make = |shift: f32| {
        let mut data = Vec::with_capacity(w * h * 3);
        for y in 0..h {
            for x in 0..w {
                for c in 0..3 {
                    data.push(tex(x as f32 + shift, y as f32, c));
                }
            }
        }
        Image::from_vec(w, h, 3, data)
    };
    (make(0.0), make(3.0))
}

fn configs() -> Vec<(&'static str, RaftStereoConfig)> {
    let tiny = RaftStereoConfig::preset("tiny").expect("tiny preset");
    vec![
        // 1/8, two GRU levels, instance norms, the paper's converter.
        ("tiny", tiny.clone()),
        // 1/4, three GRU levels (pool2x and interp at both), batch-norm context, FFA converter.
        (
            "three levels, batch norm, ffa",
            tiny.clone()
                .with_n_downsample(2)
                .with_n_gru_layers(3)
                .with_hidden_dims(vec![16, 16, 16])
                .with_corr_levels(4)
                .with_context_norm(NormKind::Batch)
                .with_converter(ConverterKind::Ffa)
                .with_iters(3),
        ),
        // The realtime layout: shared backbone, slow-fast GRUs, group norm, no converter.
        (
            "shared backbone, slow-fast, group norm",
            tiny.with_shared_backbone(true)
                .with_slow_fast_gru(true)
                .with_context_norm(NormKind::Group)
                .with_converter(ConverterKind::None)
                .with_iters(3),
        ),
    ]
}

fn max_diff(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max)
}

#[test]
fn exported_networks_give_their_own_disparities_through_onnx() {
    let dir = tempfile::tempdir().unwrap();
    for (i, (label, cfg)) in configs().into_iter().enumerate() {
        let weights = dir.path().join(format!("net{i}.cfd"));
        let net = cfdnet::RaftStereo::new(&cfg, &Device::flex());
        let meta = Meta::untrained_student(cfg.clone(), "raft-stereo");
        checkpoint::save(&weights, &meta, Network::Student(net), None).unwrap();
        let own = NetMatcher::open("own", &weights, None, "cpu", true).unwrap();
        for (size, (w, h)) in [(Some((64, 96)), (96, 64)), (None, (90, 61))] {
            let onnx_path = dir.path().join(format!("net{i}-{}.onnx", size.is_some()));
            let (bytes, iters) = export_file(&weights, None, size).unwrap();
            assert_eq!(iters, cfg.iters, "{label}: the weights' own iterations");
            std::fs::write(&onnx_path, bytes).unwrap();
            let exported = OnnxMatcher::open("exported", &onnx_path, OnnxOptions::default())
                .unwrap_or_else(|e| panic!("{label}: {e}"));
            let (l, r) = pair(w, h);
            let input = StereoInput::new(&l, &r);
            let want = own.predict(&input).unwrap();
            let got = exported
                .predict(&input)
                .unwrap_or_else(|e| panic!("{label} {w}x{h}: {e}"));
            let d = max_diff(&want.data, &got.data);
            let spread = want.data.iter().fold(0f32, |m, v| m.max(v.abs()));
            println!("{label} {w}x{h}: max |onnx - own| = {d:.3e} px (largest |d| {spread:.3})");
            assert!(
                spread > 1e-3,
                "{label}: a network that predicts ~0 tests nothing"
            );
            assert!(d <= 1e-4, "{label} {w}x{h}: {d} px apart");
        }
    }
}

#[test]
fn sizes_that_are_no_multiple_of_32_and_teachers_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = RaftStereoConfig::preset("tiny").unwrap();
    let weights = dir.path().join("net.cfd");
    let net = cfdnet::RaftStereo::new(&cfg, &Device::flex());
    checkpoint::save(
        &weights,
        &Meta::untrained_student(cfg, "raft-stereo"),
        Network::Student(net),
        None,
    )
    .unwrap();
    let e = export_file(&weights, None, Some((60, 96)))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("net.cfd") && e.contains("multiples of 32"),
        "{e}"
    );
    let teacher = dir.path().join("teacher.cfd");
    let mut meta = Meta::untrained_student(RaftStereoConfig::preset("tiny").unwrap(), "teacher");
    meta.kind = checkpoint::Kind::Teacher;
    let net = Network::init(&meta, &Device::flex());
    checkpoint::save(&teacher, &meta, net, None).unwrap();
    let e = export_file(&teacher, None, None).unwrap_err().to_string();
    assert!(e.contains("teacher.cfd") && e.contains("four views"), "{e}");
}
