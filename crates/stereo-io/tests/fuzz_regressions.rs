//! Inputs the fuzzers found (`fuzz/`), each kept as a file and read through the public API:
//! every one must be a clean error naming the file, with no panic and no huge allocation.

use std::path::Path;
use stereo_io::read_disparity;

fn refused(name: &str, needle: &str) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fuzz-regressions")
        .join(name);
    let e = read_disparity(&p, None).expect_err(name).to_string();
    assert!(e.contains(name) && e.contains(needle), "{name}: {e}");
}

#[test]
fn exr_header_announcing_gigabytes_is_refused_before_allocating() {
    // 612 bytes whose header asked the decoder for 27 GB (an out-of-memory abort before).
    refused("exr-alloc-bomb.exr", "OpenEXR");
}
