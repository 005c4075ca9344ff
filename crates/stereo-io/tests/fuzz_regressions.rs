//! Inputs the fuzzers found (`fuzz/`), each kept as a file and read through the public API:
//! every one must be a clean error naming the file, with no panic and no huge allocation.
//!
//! - `pfm-size-overflow-*.pfm`: width × height × channels fits a usize but × 4 bytes does not;
//!   the unchecked product wrapped (a panic where overflow is checked).
//! - `exr-alloc-*.exr`: headers announcing gigabytes to terabytes of pixels in a file of a few
//!   hundred bytes; the decoder allocated them (out of memory, or an allocation past what the
//!   allocator supports). Now refused from the header before decoding.
//! - `jpeg-size-bomb.jpg`: 775 bytes of JPEG announcing 16724×19012 pixels; decoded, then held
//!   as floats, it took 20 GB. Now refused from the header.

use std::path::Path;
use stereo_io::{read_disparity, read_image};

#[test]
fn every_fuzz_finding_is_a_clean_error() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz-regressions");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        let (err, want) = if name.ends_with(".jpg") {
            let e = read_image(&p).map(|_| ()).expect_err(&name).to_string();
            (e, "announces 16724x19012")
        } else {
            let e = read_disparity(&p, None)
                .map(|_| ())
                .expect_err(&name)
                .to_string();
            (
                e,
                if name.ends_with(".pfm") {
                    "overflows"
                } else {
                    "headers announce"
                },
            )
        };
        assert!(err.contains(&name) && err.contains(want), "{name}: {err}");
        n += 1;
    }
    assert!(n >= 29, "the findings are all there ({n})");
}
