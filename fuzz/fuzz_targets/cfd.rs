#![no_main]
//! fogbench `.cfd` weights: `checkpoint::read_meta` and `checkpoint::load` on the default
//! CPU device (burn-flex), as `fogbench predict` / `train --resume` do.
use fogbench_fuzz::write_input;
use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;

fuzz_target!(|data: &[u8]| {
    static DEV: OnceLock<burn::prelude::Device> = OnceLock::new();
    let dev = DEV.get_or_init(|| cfdnet::device::device("cpu").expect("cpu device"));
    let p = write_input("model.cfd", data);
    if cfdnet::checkpoint::read_meta(&p).is_ok() {
        let _ = cfdnet::checkpoint::load(&p, dev);
    }
});
