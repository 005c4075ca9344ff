#![no_main]
//! CSV readers: fogsynth's manifest / journal (`manifest::read_rows`, strict and lenient) and
//! stereo-io's provenance ledger (`provenance::Ledger::open` reads `provenance.csv`).
use fogbench_fuzz::{scratch, write_input};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let p = write_input("fog_manifest.csv", data);
    for strict in [true, false] {
        if let Ok(rows) = fogsynth::manifest::read_rows(&p, strict) {
            for r in &rows {
                let _ = (r.id(), r.out_left(), r.out_right(), r.settings());
                let _ = (r.sha_left(), r.sha_right());
            }
        }
    }
    let dir = scratch().join("ledger");
    std::fs::create_dir_all(&dir).expect("ledger dir");
    std::fs::write(dir.join(stereo_io::provenance::LEDGER), data).expect("write ledger");
    let _ = stereo_io::provenance::Ledger::open(&dir);
});
