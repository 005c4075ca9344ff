//! Every shipped benchmark config parses and passes the checks, so a user's first run of one
//! fails only on what is missing on their machine (data, weights), never on the config.

use std::path::PathBuf;

#[test]
fn shipped_benchmark_configs_are_valid() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../benchmarks");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let c = suite::BenchConfig::read(&p).unwrap_or_else(|e| panic!("{e}"));
            assert!(!c.models.is_empty(), "{}", p.display());
            n += 1;
        }
    }
    assert!(n >= 5, "expected demo and tables I–IV, found {n}");
}
