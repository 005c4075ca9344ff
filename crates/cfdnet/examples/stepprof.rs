//! Dev aid: times the parts of one training step of a preset:
//! `cargo run --release -p cfdnet --example stepprof -- PRESET [ITERS] [burn]`.
use burn::prelude::*;
use cfdnet::model::normalize;
use cfdnet::{RaftStereo, RaftStereoConfig};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let preset = args.get(1).map_or("tiny", String::as_str);
    let iters: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(8);
    // A third argument `burn` times burn's own convolutions (the kernels' baseline).
    if args.get(3).map(String::as_str) == Some("burn") {
        netcore::conv::set_cpu_conv(netcore::conv::CpuConv::Burn);
    }
    let (h, w, b) = (96, 192, 2);
    let dev = Device::flex();
    let ad = dev.clone().autodiff();
    let cfg = RaftStereoConfig::preset(preset).unwrap();
    let net = RaftStereo::new(&cfg, &dev).fork(&ad).train();
    let img = |s: f32| {
        let v: Vec<f32> = (0..b * 3 * h * w)
            .map(|i| 127.0 + 100.0 * ((i as f32) * 0.1 + s).sin())
            .collect();
        Tensor::<4>::from_data(TensorData::new(v, [b, 3, h, w]), &ad)
    };
    for rep in 0..4 {
        let t0 = Instant::now();
        let (ctx, feats) = net.encode(normalize(img(0.0)), normalize(img(1.0)));
        let f1 = feats.converted.clone().narrow(0, 0, b);
        let f2 = feats.converted.narrow(0, b, b);
        let _: f32 = f1.clone().sum().into_scalar();
        let t1 = Instant::now();
        let out = net.refine(f1, f2, ctx, iters, false);
        let loss = out
            .disparities
            .iter()
            .fold(Tensor::<1>::zeros([1], &ad), |a, d| {
                a + d.clone().abs().mean()
            });
        let _: f32 = loss.clone().into_scalar();
        let t2 = Instant::now();
        let g = loss.backward();
        drop(g);
        let t3 = Instant::now();
        println!(
            "rep {rep}: encode {:.0} ms, refine {:.0} ms, backward {:.0} ms",
            (t1 - t0).as_secs_f64() * 1e3,
            (t2 - t1).as_secs_f64() * 1e3,
            (t3 - t2).as_secs_f64() * 1e3
        );
    }
}
