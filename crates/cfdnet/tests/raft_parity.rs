//! The network against the official RAFT-Stereo code: random official-format weights loaded
//! through the `.pth` reader, every intermediate array of the fixture reproduced to ≤ 1e-4.

use burn::prelude::*;
use burn::tensor::activation::{relu, tanh};
use cfdnet::model::normalize;
use cfdnet::pth::read_state_dict;
use cfdnet::weights::load_official;
use cfdnet::{RaftStereo, RaftStereoConfig};
use std::path::{Path, PathBuf};
use stereo_io::formats::npy::read_npz_array;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/raft-stereo")
        .join(name)
}

fn array(name: &str, dev: &Device) -> Tensor<4> {
    let a = read_npz_array(&fixture("raftstereo-random-outputs.npz"), name).unwrap();
    let s: [usize; 4] = a.shape.clone().try_into().unwrap();
    Tensor::from_data(TensorData::new(a.data, s), dev)
}

/// The bound for each array: 1e-4, or twice the official float32 result's own distance from
/// the exact (float64) one where that is larger than half of 1e-4: two float32 programs that
/// sum in different orders can each be that far, on either side. `tests/reference/
/// raft_cnet_f64.py` measured the official code's float32 error on the context levels (values
/// up to 287 after the random BatchNorm statistics): net_1 6.8e-5, inp_1 1.34e-4, net_2
/// 1.26e-4, inp_2 2.10e-4; every other array is within 1e-4.
fn tolerance(name: &str) -> f32 {
    let official_f32_error = match name {
        "net_1" => 6.8e-5,
        "inp_1" => 1.34e-4,
        "net_2" => 1.26e-4,
        "inp_2" => 2.10e-4,
        _ => 0.0,
    };
    f32::max(1e-4, 2.0 * official_f32_error)
}

fn check(name: &str, got: Tensor<4>, dev: &Device) {
    let want = array(name, dev);
    assert_eq!(got.dims(), want.dims(), "{name} shape");
    let scale: f32 = want.clone().abs().max().into_scalar();
    let e: f32 = (got - want).abs().max().into_scalar();
    let tol = tolerance(name);
    println!(
        "{name:>15}: max |ours - official| = {e:.3e} (bound {tol:.1e}, max |official| {scale:.3})"
    );
    assert!(e <= tol, "{name}: {e:e} exceeds {tol:e}");
}

#[test]
fn official_weights_reproduce_every_fixture_array() {
    let dev = Device::flex();
    let state = read_state_dict(&fixture("raftstereo-random.pth")).unwrap();
    assert_eq!(state.len(), 337);
    let cfg = RaftStereoConfig::preset("raft-stereo").unwrap();
    let (net, report) = load_official(
        RaftStereo::new(&cfg, &dev),
        &state,
        true,
        Path::new("fixture"),
    )
    .unwrap();
    // Every parameter and BatchNorm statistic of ours came from the file, nothing unexpected.
    let ignored_counters = report
        .ignored
        .iter()
        .filter(|k| k.ends_with("num_batches_tracked"))
        .count();
    let ignored_twins = report
        .ignored
        .iter()
        .filter(|k| k.contains(".norm3.") && !k.ends_with("num_batches_tracked"))
        .count();
    assert_eq!(report.applied + report.ignored.len(), 337, "{report:?}");
    assert_eq!(report.ignored.len(), ignored_counters + ignored_twins);
    assert!(report.unexpected.is_empty() && report.kept.is_empty());
    let params: usize = state
        .iter()
        .filter(|(k, _)| {
            !k.contains("running_") && !k.contains("num_batches") && !k.contains(".norm3.")
        })
        .map(|(_, t)| t.data.len())
        .sum();
    assert_eq!(params, 11_116_176);
    let stats: usize = state
        .iter()
        .filter(|(k, _)| k.contains("running_") && !k.contains(".norm3."))
        .map(|(_, t)| t.data.len())
        .sum();
    // burn counts BatchNorm running statistics as parameters.
    assert_eq!(net.num_params(), params + stats);

    let (left, right) = (array("left", &dev), array("right", &dev));
    let feats = net.features(Tensor::cat(
        vec![normalize(left.clone()), normalize(right.clone())],
        0,
    ));
    check("fmap1", feats.raw.clone().narrow(0, 0, 1), &dev);
    check("fmap2", feats.raw.narrow(0, 1, 1), &dev);
    for (i, lvl) in net
        .cnet
        .forward(normalize(left.clone()))
        .into_iter()
        .enumerate()
    {
        check(&format!("net_{i}"), tanh(lvl.hidden), &dev);
        check(&format!("inp_{i}"), relu(lvl.context), &dev);
    }
    let one = net.forward(left.clone(), right.clone(), 1, true);
    check("disp_up_iter1", one.disparities[0].clone(), &dev);
    let twelve = net.forward(left, right, 12, true);
    assert_eq!(twelve.disparities.len(), 1);
    check("disp_up_iter12", twelve.disparities[0].clone(), &dev);
    check("disp_low", twelve.low, &dev);
}

#[test]
fn a_wrong_configuration_is_refused_with_the_key_named() {
    let dev = Device::flex();
    let state = read_state_dict(&fixture("raftstereo-random.pth")).unwrap();
    let cfg = RaftStereoConfig::preset("raft-stereo")
        .unwrap()
        .with_hidden_dims(vec![64, 64, 64]);
    let e = load_official(
        RaftStereo::new(&cfg, &dev),
        &state,
        true,
        Path::new("w.pth"),
    )
    .unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.starts_with("w.pth: ")
            && msg.contains("wrong shape")
            && msg.contains("update_block.gru08.convz.weight"),
        "{msg}"
    );
    // Two GRU levels: the third level's keys are ignored, and listed.
    let cfg = RaftStereoConfig::preset("raft-stereo")
        .unwrap()
        .with_n_gru_layers(2);
    let e = load_official(
        RaftStereo::new(&cfg, &dev),
        &state,
        true,
        Path::new("w.pth"),
    );
    // gru08 sees interp(h16) in both, but gru16's input loses interp(h32): a shape error.
    assert!(
        e.unwrap_err()
            .to_string()
            .contains("update_block.gru16.convz.weight")
    );
    // Dropping a key makes it missing.
    let mut partial = state.clone();
    partial.remove("module.fnet.conv2.bias");
    let cfg = RaftStereoConfig::preset("raft-stereo").unwrap();
    let e = load_official(
        RaftStereo::new(&cfg, &dev),
        &partial,
        false,
        Path::new("w.pth"),
    )
    .unwrap_err();
    assert!(e.to_string().contains("missing: fnet.conv2.bias"), "{e}");
    // An extra key is unexpected: an error when strict, a listed key otherwise.
    let mut extra = state;
    extra.insert(
        "module.extra.weight".into(),
        extra["module.fnet.conv2.bias"].clone(),
    );
    let e = load_official(
        RaftStereo::new(&cfg, &dev),
        &extra,
        true,
        Path::new("w.pth"),
    )
    .unwrap_err();
    assert!(e.to_string().contains("extra.weight"));
    let (_, r) = load_official(
        RaftStereo::new(&cfg, &dev),
        &extra,
        false,
        Path::new("w.pth"),
    )
    .unwrap();
    assert_eq!(r.unexpected, vec!["extra.weight".to_string()]);
}
