#![no_main]
//! PyTorch `.pth`: `cfdnet::pth::read_state_dict` (zip + restricted unpickler).
use fogbench_fuzz::write_input;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let p = write_input("model.pth", data);
    let _ = cfdnet::pth::read_state_dict(&p);
});
