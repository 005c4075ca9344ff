#![no_main]
//! cfdnet training config (TOML): `Trainer::new(config, out, &[])` as `fogbench train` does.
use fogbench_fuzz::{scratch, write_input};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let p = write_input("train.toml", data);
    let out = scratch().join("train-out");
    let _ = cfdnet::train::Trainer::new(&p, &out, &[]);
});
