//! Dev aid: median time of one 3×3 convolution, burn-flex's against the `kernels` crate's, at
//! the widths and resolutions RAFT-Stereo runs (`cargo run --release -p netcore --example
//! conv_speed`), or forward and backward on batch 2 at its training crop's (`… -- train`).
use burn::prelude::*;
use netcore::conv::{Conv, CpuConv, set_cpu_conv};
use std::time::Instant;

/// Median wall time in ms of `runs` calls of `f` after one warm-up call.
fn median_ms(runs: usize, mut f: impl FnMut()) -> f64 {
    f();
    let mut ts: Vec<f64> = (0..runs)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    ts.sort_by(f64::total_cmp);
    ts[ts.len() / 2]
}

/// Forward + backward (both gradients) of one convolution, training-step sized.
fn train() {
    let dev = Device::flex().autodiff();
    println!(
        "| kernel in→out | B×H×W | burn ms | F(2×2) ms | F(4×4) ms | F(2×2) speed-up | F(4×4) speed-up |"
    );
    println!("|---|---|---:|---:|---:|---:|---:|");
    for (k, cin, cout, h, w) in [
        (3, 128, 128, 32, 64),
        (3, 256, 128, 32, 64),
        (3, 128, 256, 32, 64),
        (3, 256, 2, 32, 64),
        (3, 64, 64, 64, 128),
        (3, 32, 32, 64, 128),
        (3, 16, 16, 96, 96),
        (1, 256, 128, 32, 64),
        (1, 64, 96, 64, 128),
    ] {
        let conv = Conv::new([cin, cout], k, 1, None, &dev);
        let normal = burn::tensor::Distribution::Normal(0.0, 1.0);
        let x: Tensor<4> = Tensor::random([2, cin, h, w], normal, &dev).require_grad();
        let probe: Tensor<4> = Tensor::random([2, cout, h, w], normal, &dev);
        let time = |choice: CpuConv| {
            set_cpu_conv(choice);
            median_ms(5, || {
                let grads = (conv.forward(x.clone()) * probe.clone()).sum().backward();
                let g = conv.weight.grad(&grads).expect("a weight gradient");
                let _: f32 = g.slice([0..1, 0..1, 0..1, 0..1]).into_scalar();
            })
        };
        let (tb, t2, t4) = (
            time(CpuConv::Burn),
            time(CpuConv::WinogradF2),
            time(CpuConv::WinogradF4),
        );
        println!(
            "| {k}×{k} {cin}→{cout} | 2×{h}×{w} | {tb:.1} | {t2:.1} | {t4:.1} | {:.2}× | {:.2}× |",
            tb / t2,
            tb / t4
        );
    }
}

fn main() {
    if std::env::args().nth(1).as_deref() == Some("train") {
        return train();
    }
    let dev = Device::flex();
    println!(
        "| kernel in→out | H×W | burn ms | F(2×2) ms | F(4×4) ms | F(2×2) speed-up | F(4×4) speed-up | max |Δ| F2 / F4 |"
    );
    println!("|---|---|---:|---:|---:|---:|---:|---:|");
    for (k, cin, cout, h, w) in [
        (3, 128, 128, 96, 312),
        (3, 256, 128, 96, 312),
        (3, 128, 128, 48, 156),
        (3, 64, 64, 192, 624),
        (3, 96, 96, 64, 128),
        (3, 32, 32, 64, 128),
        (3, 16, 16, 128, 256),
        (1, 256, 128, 96, 312),
        (1, 64, 96, 192, 624),
    ] {
        let conv = Conv::new([cin, cout], k, 1, None, &dev);
        let x: Tensor<4> = Tensor::random(
            [1, cin, h, w],
            burn::tensor::Distribution::Normal(0.0, 1.0),
            &dev,
        );
        let time = |choice: CpuConv| {
            set_cpu_conv(choice);
            let mut out = None;
            let ms = median_ms(9, || {
                let y = conv.forward(x.clone());
                let _: f32 = y.clone().slice([0..1, 0..1, 0..1, 0..1]).into_scalar();
                out = Some(y);
            });
            (ms, out.expect("at least one run"))
        };
        let (tb, yb) = time(CpuConv::Burn);
        let (t2, y2) = time(CpuConv::WinogradF2);
        let (t4, y4) = time(CpuConv::WinogradF4);
        let d2: f32 = (yb.clone() - y2).abs().max().into_scalar();
        let d4: f32 = (yb - y4).abs().max().into_scalar();
        println!(
            "| {k}×{k} {cin}→{cout} | {h}×{w} | {tb:.1} | {t2:.1} | {t4:.1} | {:.2}× | {:.2}× | {d2:.1e} / {d4:.1e} |",
            tb / t2,
            tb / t4
        );
    }
}
