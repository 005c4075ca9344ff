//! Dev aid: times the encoders and the update loop of one inference of a preset
//! (`cargo run --profile profiling -p cfdnet --example inferprof raft-stereo 12 [burn|f2|f4]`).
use burn::prelude::*;
use cfdnet::model::normalize;
use cfdnet::{RaftStereo, RaftStereoConfig};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let preset = args.get(1).map_or("raft-stereo", String::as_str);
    let iters: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(12);
    // A third argument picks the 3×3 convolution: burn, f2 (the default) or f4.
    use netcore::conv::{CpuConv, set_cpu_conv};
    set_cpu_conv(match args.get(3).map(String::as_str) {
        Some("burn") => CpuConv::Burn,
        Some("f4") => CpuConv::WinogradF4,
        _ => CpuConv::WinogradF2,
    });
    let (h, w) = (256, 512);
    let dev = Device::flex();
    let cfg = RaftStereoConfig::preset(preset).expect("preset");
    let net = RaftStereo::new(&cfg, &dev);
    let img = |s: f32| {
        let v: Vec<f32> = (0..3 * h * w)
            .map(|i| 127.0 + 100.0 * ((i % w) as f32 * 0.21 + s).sin())
            .collect();
        Tensor::<4>::from_data(TensorData::new(v, [1, 3, h, w]), &dev)
    };
    for rep in 0..3 {
        let t0 = Instant::now();
        let (ctx, feats) = net.encode(normalize(img(0.0)), normalize(img(7.0)));
        let f1 = feats.converted.clone().narrow(0, 0, 1);
        let f2 = feats.converted.narrow(0, 1, 1);
        let _: f32 = f1.clone().sum().into_scalar();
        let t1 = Instant::now();
        let out = net.refine(f1, f2, ctx, iters, true);
        let _: f32 = out.disparities[0].clone().sum().into_scalar();
        let t2 = Instant::now();
        println!(
            "rep {rep}: encode {:.0} ms, refine {:.0} ms",
            (t1 - t0).as_secs_f64() * 1e3,
            (t2 - t1).as_secs_f64() * 1e3
        );
    }
}
