#![no_main]
//! Benchmark suite config (TOML): `suite::BenchConfig::read` as `fogbench bench` does, then
//! the hash the cache is keyed by.
use fogbench_fuzz::write_input;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let p = write_input("bench.toml", data);
    if let Ok(c) = suite::BenchConfig::read(&p) {
        let _ = c.hash();
    }
});
