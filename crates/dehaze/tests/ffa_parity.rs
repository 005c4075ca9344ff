//! FFA-Net against the official code (`zhilin007/FFA-Net` `net/models/FFA.py`, FFA(gps=3,
//! blocks=1), random weights): the same output to 1e-4 on the input of the fixture made by
//! `tests/reference/ffa_fixture.py`.

use burn::prelude::*;
use std::path::Path;

fn floats(p: &Path) -> Vec<f32> {
    std::fs::read(p)
        .unwrap()
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

#[test]
fn ffa_net_matches_the_official_code() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/ffa");
    let dev = Device::flex();
    let (cfg, mut net) = dehaze::official::load(&dir.join("ffa-random.pth"), &dev).unwrap();
    assert_eq!((cfg.groups, cfg.blocks, cfg.dim), (3, 1, 64));
    // The official model takes the input as given (its data pipeline normalises before it).
    net.normalize_input = false;
    let x = Tensor::<4>::from_data(
        TensorData::new(floats(&dir.join("input.f32")), [1, 3, 20, 28]),
        &dev,
    );
    let want = floats(&dir.join("output.f32"));
    let got: Vec<f32> = net.forward(x).into_data().try_to_vec().unwrap();
    let err = got
        .iter()
        .zip(&want)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    println!("max |fogbench − official| = {err:e}");
    assert!(err <= 1e-4, "{err}");
}
