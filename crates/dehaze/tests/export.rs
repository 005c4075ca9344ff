//! `dehaze::export`: AOD-Net and FFA-Net written as ONNX and run by tract give what
//! `Dehazer::dehaze` gives (the shipped weights, and FFA-Net's official layout with random
//! weights), at a fixed size and, exported with dynamic sides, at another.

use dehaze::export::export_file;
use dehaze::inference::Dehazer;
use std::path::{Path, PathBuf};
use stereo_io::Image;
use tract_onnx::prelude::*;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn hazy(w: usize, h: usize) -> Image {
    let mut v = Vec::with_capacity(w * h * 3);
    for y in 0..h {
        for x in 0..w {
            for c in 0..3 {
                let t = x as f32 * 0.37 + y as f32 * 0.21 + c as f32 * 1.3;
                v.push(0.55 + 0.25 * t.sin() + 0.1 * (0.3 * t).cos());
            }
        }
    }
    Image::from_vec(w, h, 3, v)
}

/// tract on the ONNX bytes, the image as `[1, 3, H, W]` → interleaved RGB.
fn run(bytes: &[u8], img: &Image) -> Vec<f32> {
    let (w, h) = (img.width, img.height);
    let model = tract_onnx::onnx()
        .model_for_read(&mut std::io::Cursor::new(bytes))
        .unwrap()
        .with_input_fact(0, f32::fact([1, 3, h, w]).into())
        .unwrap()
        .into_optimized()
        .unwrap()
        .into_runnable()
        .unwrap();
    let input = tract_ndarray::Array4::from_shape_fn((1, 3, h, w), |(_, c, y, x)| {
        img.data[(y * w + x) * 3 + c]
    });
    let out = model.run(tvec![Tensor::from(input).into()]).unwrap();
    let view = out[0].to_plain_array_view::<f32>().unwrap();
    let mut rgb = vec![0f32; w * h * 3];
    for y in 0..h {
        for x in 0..w {
            for c in 0..3 {
                rgb[(y * w + x) * 3 + c] = view[[0, c, y, x]];
            }
        }
    }
    rgb
}

#[test]
fn exported_dehazers_give_what_the_dehazers_give() {
    let cases = [
        ("aod-net", repo().join("weights/aod-net-realistic/aod.cfd")),
        (
            "ffa-net",
            repo().join("weights/ffa-tiny-flyingshapes/ffa.cfd"),
        ),
        (
            "ffa-net",
            repo().join("crates/dehaze/tests/fixtures/ffa/ffa-random.pth"),
        ),
    ];
    for (network, path) in cases {
        let d = Dehazer::open_as(&path, "cpu", network).unwrap();
        for (size, (w, h)) in [(Some((20, 24)), (24, 20)), (None, (31, 17))] {
            let bytes = export_file(&path, network, size).unwrap();
            let img = hazy(w, h);
            let want = d.dehaze(&img).unwrap().data;
            let got = run(&bytes, &img);
            let diff = want
                .iter()
                .zip(&got)
                .map(|(a, b)| (a - b).abs())
                .fold(0f32, f32::max);
            let moved = want
                .iter()
                .zip(&img.data)
                .map(|(a, b)| (a - b).abs())
                .fold(0f32, f32::max);
            println!("{} {w}x{h}: max |onnx - own| = {diff:.2e}", path.display());
            assert!(
                moved > 1e-3,
                "{}: the dehazer changes the image",
                path.display()
            );
            assert!(diff <= 1e-5, "{} {w}x{h}: {diff}", path.display());
        }
    }
    let e = export_file(
        &repo().join("weights/aod-net-realistic/aod.cfd"),
        "ffa-net",
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("aod.cfd") && e.contains("not ffa-net"), "{e}");
}
