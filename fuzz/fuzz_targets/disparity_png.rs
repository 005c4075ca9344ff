#![no_main]
//! Disparity PNGs: KITTI uint16 (`.png` by extension) and Middlebury 2006 (`mb2006:S`).
use fogbench_fuzz::write_input;
use libfuzzer_sys::fuzz_target;
use stereo_io::{DispFormat, read_disparity};

fuzz_target!(|data: &[u8]| {
    let p = write_input("input.png", data);
    if let Ok(d) = read_disparity(&p, None) {
        // What callers do next with a map.
        let _ = d.valid_fraction();
        let _ = d.range();
    }
    let _ = read_disparity(&p, Some(DispFormat::KittiPng));
    // The Middlebury 2006 scale as the CLI parses it (`--disp-format mb2006:3`).
    let f = DispFormat::parse("mb2006:3").expect("valid format");
    let _ = read_disparity(&p, Some(f));
});
