//! `joint::export`: the shipped SDNet, SSMDNet and FoggyStereo written as ONNX give, under
//! tract, the disparity, transmission and airlight `JointMatcher::estimate` gives (fixed and
//! dynamic sides), and through `onnx:…,range=1,pad=…,output=disparity` its disparity on a pair
//! that needs padding.

use joint::export::export_file;
use joint::inference::JointMatcher;
use matcher::{Matcher, StereoInput};
use onnx::{InputRange, OnnxMatcher, OnnxOptions};
use std::path::{Path, PathBuf};
use stereo_io::Image;
use tract_onnx::prelude::*;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn view(w: usize, h: usize, shift: f32) -> Image {
    let mut v = Vec::with_capacity(w * h * 3);
    for y in 0..h {
        for x in 0..w {
            for c in 0..3 {
                let t = (x as f32 + shift) * 0.31 + y as f32 * 0.17 + c as f32;
                v.push(0.5 + 0.3 * t.sin() + 0.1 * (0.4 * t).cos());
            }
        }
    }
    Image::from_vec(w, h, 3, v)
}

fn nchw(img: &Image) -> Tensor {
    let (w, h) = (img.width, img.height);
    Tensor::from(tract_ndarray::Array4::from_shape_fn(
        (1, 3, h, w),
        |(_, c, y, x)| img.data[(y * w + x) * 3 + c],
    ))
}

fn max_diff(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max)
}

#[test]
fn exported_joint_networks_give_their_own_estimates() {
    let (w, h) = (128, 64);
    let (l, r) = (view(w, h, 0.0), view(w, h, 3.0));
    for name in ["sdnet", "ssmdnet", "foggystereo"] {
        let path = repo().join(format!("weights/{name}-tiny-flyingshapes/{name}.cfd"));
        let own = JointMatcher::open(name, &path, "cpu").unwrap();
        let want = own.estimate(&l, &r).unwrap();
        for size in [Some((h, w)), None] {
            let bytes = export_file(&path, size).unwrap();
            let plan = tract_onnx::onnx()
                .model_for_read(&mut std::io::Cursor::new(&bytes))
                .unwrap()
                .with_input_fact(0, f32::fact([1, 3, h, w]).into())
                .unwrap()
                .with_input_fact(1, f32::fact([1, 3, h, w]).into())
                .unwrap()
                .into_optimized()
                .unwrap()
                .into_runnable()
                .unwrap();
            let out = plan.run(tvec![nchw(&l).into(), nchw(&r).into()]).unwrap();
            let flat = |i: usize| -> Vec<f32> {
                out[i]
                    .to_plain_array_view::<f32>()
                    .unwrap()
                    .iter()
                    .copied()
                    .collect()
            };
            let (d, t, a) = (flat(0), flat(1), flat(2));
            let dd = max_diff(&d, &want.disparity.data);
            let dt = max_diff(&t, &want.transmission);
            let da = (a[0] - want.airlight).abs();
            println!(
                "{name} {size:?}: disparity {dd:.2e} px, transmission {dt:.2e}, airlight {da:.2e}"
            );
            assert!(
                want.disparity.data.iter().any(|v| *v > 0.1),
                "{name} predicts something"
            );
            let bound = if name == "foggystereo" { 2e-4 } else { 1e-4 };
            assert!(dd <= bound && dt <= 1e-5 && da <= 1e-6, "{name} {size:?}");
        }
        // Through onnx: on a pair that is padded to 128 × 64.
        let onnx_path = std::env::temp_dir().join(format!("fogbench-joint-export-{name}.onnx"));
        std::fs::write(&onnx_path, export_file(&path, None).unwrap()).unwrap();
        let opts = OnnxOptions {
            range: InputRange::Unit,
            pad: if name == "foggystereo" { 32 } else { 64 },
            output: Some("disparity".into()),
            ..OnnxOptions::default()
        };
        let m = OnnxMatcher::open("export", &onnx_path, opts).unwrap();
        let (l2, r2) = (view(117, 50, 0.0), view(117, 50, 3.0));
        let input = StereoInput::new(&l2, &r2);
        let d = max_diff(
            &m.predict(&input).unwrap().data,
            &own.predict(&input).unwrap().data,
        );
        std::fs::remove_file(&onnx_path).ok();
        // FoggyStereo's disparity is a soft-argmin: Σ p_i·4i over 48 candidates up to 188 px,
        // whose float32 rounding alone reaches ~1e-4 px.
        let bound = if name == "foggystereo" { 2e-4 } else { 1e-4 };
        assert!(d <= bound, "{name} through onnx: {d} px");
    }
}
