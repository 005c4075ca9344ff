#![no_main]
//! PFM: `read_disparity` on a `.pfm` (extension and explicit format), and the PFM reader.
use fogbench_fuzz::write_input;
use libfuzzer_sys::fuzz_target;
use stereo_io::{DispFormat, formats::pfm, read_disparity};

fuzz_target!(|data: &[u8]| {
    let p = write_input("input.pfm", data);
    let _ = read_disparity(&p, None);
    let _ = read_disparity(&p, Some(DispFormat::Pfm));
    let _ = pfm::read(&p);
});
