#![no_main]
//! OpenEXR disparity: `read_disparity` on `.exr`.
use fogbench_fuzz::write_input;
use libfuzzer_sys::fuzz_target;
use stereo_io::read_disparity;

fuzz_target!(|data: &[u8]| {
    let p = write_input("input.exr", data);
    let _ = read_disparity(&p, None);
});
