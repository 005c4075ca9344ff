//! Weight files the fuzzers found (`fuzz/`), each read through the public loaders; each must be
//! a clean error naming the file:
//! - `*.cfd`: legacy format-1 files (no checksum) whose tensor dimensions made the loader's size
//!   arithmetic overflow (the product of the dimensions, then × 4 bytes);
//! - `pth-declared-size-bomb.pth`: 1041 bytes whose `data.pkl` declares 3.2 GB "compressed in"
//!   1 GB; a buffer of the declared size was allocated before reading.

use burn::prelude::*;
use std::path::Path;

#[test]
fn every_fuzz_finding_is_a_clean_error() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz-regressions");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        let err = if name.ends_with(".pth") {
            let e = cfdnet::pth::read_state_dict(&p).err();
            let e = e.unwrap_or_else(|| panic!("{name} loaded")).to_string();
            assert!(e.contains("decompression bomb"), "{name}: {e}");
            e
        } else {
            let e = cfdnet::checkpoint::load(&p, &Device::flex()).err();
            e.unwrap_or_else(|| panic!("{name} loaded")).to_string()
        };
        assert!(err.contains(&name), "{name}: {err}");
        n += 1;
    }
    assert_eq!(n, 4);
}
