#![no_main]
//! NumPy: `read_disparity` on `.npy`, `npy::decode_array`, and `.npz` (`read_npz`,
//! `read_npz_array`, as metrics' loader and the RAFT parity tests use them).
use fogbench_fuzz::write_input;
use libfuzzer_sys::fuzz_target;
use stereo_io::{formats::npy, read_disparity};

fuzz_target!(|data: &[u8]| {
    let p = write_input("input.npy", data);
    if let Ok(d) = read_disparity(&p, None) {
        let _ = d.valid_fraction();
    }
    let _ = npy::decode_array(&p, data);
    // Zip containers only when the input looks like one (keeps the .npy path fast).
    if data.starts_with(b"PK") {
        let z = write_input("input.npz", data);
        let _ = npy::read_npz(&z, "arr_0");
        let _ = npy::read_npz_array(&z, "arr_0");
    }
});
