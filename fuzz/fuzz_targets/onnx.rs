#![no_main]
//! ONNX models for `onnx:`: `onnx::check::read_model`, then `OnnxMatcher::open` and one small
//! pair through it, as `fogbench predict --model onnx:FILE` does.
use fogbench_fuzz::write_input;
use libfuzzer_sys::fuzz_target;
use matcher::{Matcher, StereoInput};

fuzz_target!(|data: &[u8]| {
    let p = write_input("model.onnx", data);
    if onnx::check::read_model(&p).is_ok()
        && let Ok(m) = onnx::OnnxMatcher::open("fuzz", &p, onnx::OnnxOptions::default())
    {
        let img = stereo_io::Image::from_vec(8, 8, 3, vec![0.5; 8 * 8 * 3]);
        let _ = m.predict(&StereoInput::new(&img, &img));
    }
});
