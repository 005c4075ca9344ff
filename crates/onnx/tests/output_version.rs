//! The golden test of [`onnx::ONNX_OUTPUT`]: the adapter's bytes (conversion, padding, crop,
//! the output's reading) on two fixed graphs and a fixed pair, hashed. A change that alters
//! them fails here with the version to bump, so caches never serve maps of older code.

mod common;
use common::*;
use matcher::{Matcher, StereoInput};
use onnx::{InputRange, OnnxMatcher, OnnxOptions, OutputKind};
use stereo_io::Image;

#[test]
fn onnx_output_is_its_version() {
    let (w, h) = (45, 27);
    let img = |salt: u32| {
        let mut s = salt;
        let data = (0..w * h * 3)
            .map(|_| {
                s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                (s >> 8) as f32 / (1u32 << 24) as f32
            })
            .collect();
        Image::from_vec(w, h, 3, data)
    };
    let (l, r) = (img(3), img(4));
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = Vec::new();
    let cases = [
        (
            red_channel_model(),
            InputRange::ImageNet,
            OutputKind::Disparity,
            32,
        ),
        (difference_model(), InputRange::Bytes, OutputKind::Flow, 8),
    ];
    for (i, (model, range, kind, pad)) in cases.into_iter().enumerate() {
        let p = dir.path().join(format!("{i}.onnx"));
        std::fs::write(&p, model).unwrap();
        let options = OnnxOptions {
            range,
            kind,
            pad,
            ..OnnxOptions::default()
        };
        let m = OnnxMatcher::open("golden", &p, options).unwrap();
        assert_eq!(m.output_versions(), vec![onnx::ONNX_OUTPUT]);
        let d = m.predict(&StereoInput::new(&l, &r)).unwrap();
        bytes.extend(d.data.iter().flat_map(|v| v.to_le_bytes()));
    }
    if let Err(e) = onnx::ONNX_OUTPUT.check(&stereo_io::hash::sha256_hex(&bytes)) {
        panic!("{e}");
    }
}
