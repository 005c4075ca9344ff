//! Gradients on burn's wgpu backend against burn-flex, op by op and parameter by parameter:
//! every op the networks' training graphs use, differentiated on both devices from the same
//! inputs (the loss is Σ y·r with a fixed r, so the gradient is the op's backward applied to
//! r), and every parameter of the tiny student after one backward pass of its losses, then one
//! clipped AdamW step. A difference names the op or the parameter. Built only with the `wgpu`
//! feature; without a GPU, Debian's software Vulkan driver runs it (`.ci/wgpu`).
//!
//! State (docs/cfdnet.md, "Backends"): with netcore's matrix-product path for 1×1 convolutions
//! on wgpu, the full student step's fnet and converter weight gradients were 0.1–0.7 relative
//! off (finite differences: wgpu the wrong side). Since other backends take burn's conv2d for
//! every layer, the whole step, every tail and the finite differences agree, but one cut,
//! `features + narrow + refine (1 domain)` in `student_graph_cut_in_three_…`, now has an input
//! gradient 0.5 relative off (2.6e-6 before): the fault moves with the graph and is not found.
#![cfg(feature = "wgpu")]

use burn::module::{Module, ModuleVisitor, Param};
use burn::optim::{AdamWConfig, GradientsParams};
use burn::prelude::*;
use burn::tensor::Slice;
use burn::tensor::module::{adaptive_avg_pool2d, conv2d};
use burn::tensor::ops::{ConvOptions, PadMode};
use cfdnet::corr::CorrPyramid;
use cfdnet::paths::PathStack;
use cfdnet::student::{LossWeights, Stage, Target, student_losses};
use cfdnet::teacher::Quad;
use cfdnet::{RaftStereo, RaftStereoConfig};
use netcore::norm::{Norm, NormKind};
use std::collections::BTreeMap;

/// The tolerance of the issue: relative to the largest gradient of the op or parameter.
const REL: f32 = 1e-4;

fn flex() -> Device {
    Device::flex()
}

fn gpu() -> Device {
    Device::wgpu(burn::tensor::DeviceKind::DefaultDevice)
}

/// A deterministic pattern of `n` values in about [-1, 1] (no RNG: both devices get the same).
fn pattern(n: usize, salt: f32) -> Vec<f32> {
    (0..n)
        .map(|i| (i as f32 * 0.618 + salt).sin() * (i as f32 * 0.0137 + 0.5 * salt).cos())
        .collect()
}

fn data(shape: [usize; 4], salt: f32) -> TensorData {
    TensorData::new(pattern(shape.iter().product(), salt), shape)
}

fn host(t: Tensor<4>) -> Vec<f32> {
    t.into_data().convert::<f32>().try_to_vec::<f32>().unwrap()
}

/// `max |a − b| / max |a|` (0 when both are zero).
fn rel_diff(a: &[f32], b: &[f32]) -> f32 {
    rel_diff_floor(a, b, 0.0)
}

/// `max |a − b| / max(max |a|, floor)`: a parameter whose true gradient is zero (a bias
/// before an instance norm, whose mean the norm removes) has only rounding noise to compare,
/// so its scale is the model's, not its own.
fn rel_diff_floor(a: &[f32], b: &[f32], floor: f32) -> f32 {
    assert_eq!(a.len(), b.len());
    let scale = a.iter().fold(floor, |m, x| m.max(x.abs()));
    let diff = a.iter().zip(b).fold(0f32, |m, (x, y)| m.max((x - y).abs()));
    if scale == 0.0 { diff } else { diff / scale }
}

type Op<'a> = dyn Fn(&[Tensor<4>]) -> Tensor<4> + 'a;

/// `op`'s output and the gradients of Σ op(x)·r for each input, on `device` (with autodiff).
fn run_op(device: &Device, inputs: &[TensorData], op: &Op<'_>) -> (Vec<f32>, Vec<Vec<f32>>) {
    let ad = device.clone().autodiff();
    let xs: Vec<Tensor<4>> = inputs
        .iter()
        .map(|d| Tensor::<4>::from_data(d.clone(), &ad).require_grad())
        .collect();
    let y = op(&xs);
    let dims = y.dims();
    let r = Tensor::<4>::from_data(data(dims, 3.7), &ad);
    let g = (y.clone() * r).sum().backward();
    let grads = xs
        .iter()
        .map(|x| host(x.grad(&g).expect("every input reaches the output")))
        .collect();
    (host(y.detach()), grads)
}

/// Runs `op` on both devices; returns (name, forward difference, worst gradient difference).
fn compare(name: &str, shapes: &[[usize; 4]], op: &Op<'_>) -> (String, f32, f32) {
    let inputs: Vec<TensorData> = shapes
        .iter()
        .enumerate()
        .map(|(i, s)| data(*s, i as f32 + 0.25))
        .collect();
    let (yf, gf) = run_op(&flex(), &inputs, op);
    let (yg, gg) = run_op(&gpu(), &inputs, op);
    let fwd = rel_diff(&yf, &yg);
    let bwd = gf
        .iter()
        .zip(&gg)
        .map(|(a, b)| rel_diff(a, b))
        .fold(0f32, f32::max);
    println!("{name:<44} forward {fwd:9.2e}  gradient {bwd:9.2e}");
    (name.to_string(), fwd, bwd)
}

fn full(n: usize) -> Slice {
    Slice::new(0, Some(n as isize), 1)
}

#[test]
fn every_op_of_the_training_graphs_has_flex_gradients_on_wgpu() {
    let opts = |s: usize, p: usize| ConvOptions::new([s, s], [p, p], [1, 1], 1);
    let conv = move |s: usize, p: usize| {
        move |x: &[Tensor<4>]| {
            let b = x[2].clone().reshape([x[2].dims()[1]]);
            conv2d(x[0].clone(), x[1].clone(), Some(b), opts(s, p))
        }
    };
    let im2col = move |s: usize, p: usize| {
        move |x: &[Tensor<4>]| {
            let b = x[2].clone().reshape([x[2].dims()[1]]);
            cfdnet::conv::im2col_conv(x[0].clone(), x[1].clone(), Some(b), s, p)
        }
    };
    let mut rows = vec![
        // burn's conv2d: every shape family the networks use.
        compare(
            "conv2d 3x3 s1 32->32",
            &[[2, 32, 12, 16], [32, 32, 3, 3], [1, 32, 1, 1]],
            &conv(1, 1),
        ),
        compare(
            "conv2d 3x3 s2 16->24",
            &[[2, 16, 12, 16], [24, 16, 3, 3], [1, 24, 1, 1]],
            &conv(2, 1),
        ),
        compare(
            "conv2d 7x7 s2 3->16",
            &[[2, 3, 24, 32], [16, 3, 7, 7], [1, 16, 1, 1]],
            &conv(2, 3),
        ),
        compare(
            "conv2d 1x1 24->32",
            &[[4, 24, 8, 10], [32, 24, 1, 1], [1, 32, 1, 1]],
            &conv(1, 0),
        ),
        compare(
            "conv2d 3x3 s1 32->2 (flow head)",
            &[[2, 32, 8, 10], [2, 32, 3, 3], [1, 2, 1, 1]],
            &conv(1, 1),
        ),
        // netcore's training paths: im2col and the 1×1 product.
        compare(
            "im2col 3x3 s1 8->8",
            &[[2, 8, 12, 16], [8, 8, 3, 3], [1, 8, 1, 1]],
            &im2col(1, 1),
        ),
        compare(
            "im2col 3x3 s2 8->16",
            &[[2, 8, 12, 16], [16, 8, 3, 3], [1, 16, 1, 1]],
            &im2col(2, 1),
        ),
        compare(
            "im2col 7x7 s2 3->8",
            &[[2, 3, 24, 32], [8, 3, 7, 7], [1, 8, 1, 1]],
            &im2col(2, 3),
        ),
        compare(
            "im2col 1x1 (matmul) 24->32, batch 4",
            &[[4, 24, 8, 10], [32, 24, 1, 1], [1, 32, 1, 1]],
            &im2col(1, 0),
        ),
        // The pieces of im2col, alone.
        compare("pad 1 (constant 0)", &[[2, 3, 5, 7]], &|x| {
            x[0].clone().pad((1, 1, 1, 1), PadMode::Constant(0.0))
        }),
        compare("strided slice (step 2)", &[[2, 3, 9, 11]], &|x| {
            let s = |a, b| Slice::new(a, Some(b), 2);
            x[0].clone().slice([full(2), full(3), s(1, 8), s(0, 11)])
        }),
        compare("stack of slices + reshape", &[[2, 3, 6, 8]], &|x| {
            let taps = (0..3)
                .map(|k| {
                    let xs = Slice::new(k, Some(k + 6), 1);
                    x[0].clone().slice([full(2), full(3), full(6), xs])
                })
                .collect();
            Tensor::stack::<5>(taps, 2).reshape([2, 9, 6, 6])
        }),
        compare(
            "expand + batched matmul",
            &[[1, 1, 5, 6], [1, 3, 6, 4]],
            &|x| {
                let w = x[0].clone().reshape([1, 5, 6]).expand([3, 5, 6]);
                let c = x[1].clone().reshape([3, 6, 4]);
                w.matmul(c).reshape([1, 3, 5, 4])
            },
        ),
        // Pools, resizes, upsampling.
        compare("avg_pool2d 3x3 s2 p1 (pool2x)", &[[2, 4, 9, 12]], &|x| {
            cfdnet::update::pool2x(x[0].clone())
        }),
        compare("adaptive_avg_pool2d to 1x1", &[[2, 8, 6, 7]], &|x| {
            adaptive_avg_pool2d(x[0].clone(), [1, 1])
        }),
        compare(
            "interp (matrix bilinear resize)",
            &[[2, 4, 5, 6], [2, 4, 9, 11]],
            &|x| {
                // The second input only gives the size; it gets no gradient, so add 0·it.
                cfdnet::update::interp(x[0].clone(), &x[1])
                    + x[1].clone().sum().reshape([1, 1, 1, 1]).mul_scalar(0.0)
            },
        ),
        compare(
            "convex upsample (unfold4d + softmax)",
            &[[2, 1, 4, 5], [2, 9 * 16, 4, 5]],
            &|x| cfdnet::upsample::convex_upsample(x[0].clone(), x[1].clone(), 4),
        ),
        // Correlation volume, its pyramid and the linear lookup (gather).
        compare(
            "correlation pyramid + lookup",
            &[[2, 8, 3, 12], [2, 8, 3, 12], [1, 2, 3, 12]],
            &|x| {
                let p = CorrPyramid::new(x[0].clone(), x[1].clone(), 2, 2);
                // Positions in [−2, 14): some taps fall outside the row.
                let pos = (x[2].clone().detach() * 8.0 + 6.0).reshape([2, 3, 12]);
                p.lookup(pos) + x[2].clone().sum().reshape([1, 1, 1, 1]).mul_scalar(0.0)
            },
        ),
        // Norms in training mode and the element-wise ops.
        compare("instance norm", &[[2, 8, 5, 6]], &|x| {
            Norm::new(NormKind::Instance, 8, &x[0].device()).forward(x[0].clone())
        }),
        compare("batch norm (training)", &[[3, 8, 5, 6]], &|x| {
            Norm::new(NormKind::Batch, 8, &x[0].device()).forward(x[0].clone())
        }),
        compare("group norm", &[[2, 16, 5, 6]], &|x| {
            Norm::new(NormKind::Group, 16, &x[0].device()).forward(x[0].clone())
        }),
        compare("sigmoid, tanh, relu, softmax", &[[2, 4, 5, 6]], &|x| {
            let a = burn::tensor::activation::sigmoid(x[0].clone());
            let b = x[0].clone().tanh();
            let c = burn::tensor::activation::relu(x[0].clone());
            let d = burn::tensor::activation::softmax(x[0].clone(), 1);
            a + b * c + d
        }),
        compare("abs, clamp_min, sqrt, mean_dim", &[[2, 4, 5, 6]], &|x| {
            let a = x[0].clone().abs().clamp_min(0.1).sqrt();
            a.clone().mean_dim(1).expand([2, 4, 5, 6]) * a
        }),
    ];
    rows.sort_by(|a, b| b.2.total_cmp(&a.2));
    let bad: Vec<_> = rows
        .iter()
        .filter(|(_, f, b)| *f > REL || *b > REL)
        .collect();
    assert!(
        bad.is_empty(),
        "ops whose wgpu gradient differs from flex: {bad:?}"
    );
}

fn images(b: usize, h: usize, w: usize, salt: f32, dev: &Device) -> Tensor<4> {
    let v: Vec<f32> = pattern(b * 3 * h * w, salt)
        .into_iter()
        .map(|p| 127.5 + 120.0 * p)
        .collect();
    Tensor::from_data(TensorData::new(v, [b, 3, h, w]), dev)
}

/// Every float parameter's gradient (or value), by module path.
struct Collect<'a> {
    grads: Option<&'a GradientsParams>,
    path: PathStack,
    out: BTreeMap<String, Vec<f32>>,
}

impl ModuleVisitor for Collect<'_> {
    fn enter_module(&mut self, name: &str, container_type: &str) {
        self.path.enter(name, container_type);
    }
    fn exit_module(&mut self, _: &str, container_type: &str) {
        self.path.exit(container_type);
    }
    fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
        let t = match self.grads {
            Some(g) => match g.get::<D>(p.id) {
                Some(t) => t,
                None => return,
            },
            None => p.val(),
        };
        let v = t.into_data().convert::<f32>().try_to_vec::<f32>().unwrap();
        self.out.insert(self.path.path(), v);
    }
}

/// The largest |gradient| of any parameter.
fn global_max(grads: &BTreeMap<String, Vec<f32>>) -> f32 {
    grads.values().flatten().fold(0f32, |m, x| m.max(x.abs()))
}

fn collect(net: &RaftStereo, grads: Option<&GradientsParams>) -> BTreeMap<String, Vec<f32>> {
    let mut c = Collect {
        grads,
        path: PathStack::default(),
        out: BTreeMap::new(),
    };
    net.visit(&mut c);
    c.out
}

/// One step on `device`: (loss, gradients by path, clip norm, parameters after a clipped
/// AdamW step with the wgpu test's smooth settings).
type Step = (
    f32,
    BTreeMap<String, Vec<f32>>,
    f64,
    BTreeMap<String, Vec<f32>>,
);

fn student_step(start: &RaftStereo, device: &Device) -> Step {
    let ad = device.clone().autodiff();
    let net = start.clone().fork(&ad).train();
    let (b, h, w) = (1, 32, 64);
    let q = Quad {
        clean_left: images(b, h, w, 0.0, &ad),
        clean_right: images(b, h, w, 0.5, &ad),
        fog_left: images(b, h, w, 0.0, &ad).mul_scalar(0.5).add_scalar(100.0),
        fog_right: images(b, h, w, 0.5, &ad).mul_scalar(0.5).add_scalar(100.0),
    };
    let disp: Vec<f32> = pattern(b * h * w, 1.1)
        .into_iter()
        .map(|p| 4.0 + 3.0 * p)
        .collect();
    let t = Target {
        disp: Tensor::from_data(TensorData::new(disp, [b, 1, h, w]), &ad),
        valid: Tensor::ones([b, 1, h, w], &ad),
    };
    let Stage::Student(v) = Stage::parse("student-c").unwrap() else {
        unreachable!()
    };
    let terms = student_losses(&net, &q, &t, v, None, &LossWeights::default(), 3);
    let loss: f32 = terms.total.clone().into_scalar();
    let mut grads = GradientsParams::from_grads(terms.total.backward(), &net);
    let by_path = collect(&net, Some(&grads));
    let norm = train::clip_global_norm(&net, &mut grads, 1.0);
    let mut optim = AdamWConfig::new()
        .with_weight_decay(1e-5)
        .with_epsilon(1.0)
        .init();
    let stepped = optim.step(0.5, net, grads);
    (loss, by_path, norm, collect(&stepped, None))
}

#[test]
fn every_student_parameter_gradient_matches_flex_on_wgpu() {
    let dev = flex();
    dev.seed(9);
    let start = RaftStereo::new(&RaftStereoConfig::preset("tiny").unwrap(), &dev);
    let (lf, gf, nf, pf) = student_step(&start, &flex());
    let (lg, gg, ng, pg) = student_step(&start, &gpu());
    println!("loss flex {lf} wgpu {lg}; clip norm flex {nf} wgpu {ng}");
    assert_eq!(
        gf.keys().collect::<Vec<_>>(),
        gg.keys().collect::<Vec<_>>(),
        "the same parameters get gradients"
    );
    let floor = 1e-3 * global_max(&gf);
    let mut rows: Vec<(f32, &String)> = gf
        .iter()
        .map(|(k, a)| (rel_diff_floor(a, &gg[k], floor), k))
        .collect();
    rows.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (d, k) in &rows {
        println!("gradient {k:<48} {d:9.2e}");
    }
    let stepped: Vec<(f32, &String)> = pf
        .iter()
        .map(|(k, a)| (rel_diff(a, &pg[k]), k))
        .filter(|(d, _)| *d > REL)
        .collect();
    let bad: Vec<_> = rows.iter().filter(|(d, _)| *d > REL).collect();
    assert!(
        (lf - lg).abs() <= REL * lf.abs().max(1.0),
        "loss flex {lf} vs wgpu {lg}"
    );
    assert!(
        bad.is_empty(),
        "parameters whose wgpu gradient differs: {bad:?}"
    );
    assert!(
        (nf - ng).abs() <= f64::from(REL) * nf.max(1e-12),
        "clip norm flex {nf} vs wgpu {ng}"
    );
    assert!(
        stepped.is_empty(),
        "parameters that differ after the step: {stepped:?}"
    );
}

/// The parts of the student between the GRU (whose gradients agree) and the matching features
/// (whose gradients did not), at the tiny student's training sizes: the correlation volume
/// and pyramid, its lookups over several iterations, the triplet loss, and the feature encoder.
#[test]
fn student_parts_at_training_sizes_have_flex_gradients_on_wgpu() {
    let f = [2, 64, 4, 8];
    let im2col = move |s: usize, p: usize| {
        move |x: &[Tensor<4>]| {
            let b = x[2].clone().reshape([x[2].dims()[1]]);
            cfdnet::conv::im2col_conv(x[0].clone(), x[1].clone(), Some(b), s, p)
        }
    };
    let mut rows = vec![
        compare(
            "student views: narrow the batch 4 ways + cat",
            &[[4, 64, 4, 8]],
            &|x| {
                let side = |i: usize| x[0].clone().narrow(0, i, 1);
                let f1 = Tensor::cat(vec![side(0), side(2)], 0);
                let f2 = Tensor::cat(vec![side(1), side(3)], 0);
                Tensor::cat(vec![f1 * 2.0, f2], 1)
            },
        ),
        compare(
            "student views: narrow + cat + corr + lookup",
            &[[4, 64, 4, 8], [1, 2, 4, 8]],
            &|x| {
                let side = |i: usize| x[0].clone().narrow(0, i, 1);
                let f1 = Tensor::cat(vec![side(0), side(2)], 0);
                let f2 = Tensor::cat(vec![side(1), side(3)], 0);
                let p = CorrPyramid::new(f1, f2, 3, 3);
                let base = (x[1].clone().detach() * 3.0 + 4.0).reshape([2, 4, 8]);
                p.lookup(base) + x[1].clone().sum().reshape([1, 1, 1, 1]).mul_scalar(0.0)
            },
        ),
        compare(
            "enc: im2col 7x7 s2 3->16, batch 4",
            &[[4, 3, 32, 64], [16, 3, 7, 7], [1, 16, 1, 1]],
            &im2col(2, 3),
        ),
        compare(
            "enc: im2col 3x3 16->16, batch 4",
            &[[4, 16, 16, 32], [16, 16, 3, 3], [1, 16, 1, 1]],
            &im2col(1, 1),
        ),
        compare(
            "enc: im2col 3x3 16->16, batch 2",
            &[[2, 16, 16, 32], [16, 16, 3, 3], [1, 16, 1, 1]],
            &im2col(1, 1),
        ),
        compare(
            "enc: im2col 1x1 48->64, batch 4",
            &[[4, 48, 4, 8], [64, 48, 1, 1], [1, 64, 1, 1]],
            &im2col(1, 0),
        ),
        compare(
            "enc: expand + matmul [4,16,144]x[4,144,512]",
            &[[1, 1, 16, 144], [1, 4, 144, 512]],
            &|x| {
                let w = x[0].clone().reshape([1, 16, 144]).expand([4, 16, 144]);
                let c = x[1].clone().reshape([4, 144, 512]);
                w.matmul(c).reshape([1, 4, 16, 512])
            },
        ),
        compare(
            "enc: matmul [4,16,144]x[4,144,512] (no expand)",
            &[[1, 4, 16, 144], [1, 4, 144, 512]],
            &|x| {
                let w = x[0].clone().reshape([4, 16, 144]);
                let c = x[1].clone().reshape([4, 144, 512]);
                w.matmul(c).reshape([1, 4, 16, 512])
            },
        ),
        compare("enc: instance norm, batch 4", &[[4, 16, 16, 32]], &|x| {
            Norm::new(NormKind::Instance, 16, &x[0].device()).forward(x[0].clone())
        }),
        compare(
            "enc: conv2d 3x3 24->24, batch 4",
            &[[4, 24, 8, 16], [24, 24, 3, 3], [1, 24, 1, 1]],
            &|x| {
                let b = x[2].clone().reshape([24]);
                conv2d(
                    x[0].clone(),
                    x[1].clone(),
                    Some(b),
                    ConvOptions::new([1, 1], [1, 1], [1, 1], 1),
                )
            },
        ),
        compare("corr pyramid alone (pooled levels), C 64", &[f, f], &|x| {
            // CorrPyramid::new's levels: the volume, then halved along the right view's x.
            let a = x[0].clone().permute([0, 2, 3, 1]);
            let b = x[1].clone().permute([0, 2, 1, 3]);
            let mut corr = a.matmul(b).div_scalar(8.0);
            let mut y = corr.clone().sum().reshape([1, 1, 1, 1]);
            for l in 1..3 {
                let [bb, h, w1, w2] = corr.dims();
                let half = w2 / 2;
                corr = corr
                    .narrow(3, 0, half * 2)
                    .reshape([bb, h, w1, half, 2])
                    .mean_dim(4)
                    .reshape([bb, h, w1, half]);
                y = y + corr
                    .clone()
                    .sum()
                    .reshape([1, 1, 1, 1])
                    .mul_scalar(l as f64 + 1.0);
            }
            y
        }),
        compare("corr matmul, C 64", &[f, f], &|x| {
            let a = x[0].clone().permute([0, 2, 3, 1]);
            let b = x[1].clone().permute([0, 2, 1, 3]);
            a.matmul(b)
        }),
        compare(
            "lookup over 8 iterations, 3 levels, r 3",
            &[f, f, [1, 2, 4, 8]],
            &|x| {
                let p = CorrPyramid::new(x[0].clone(), x[1].clone(), 3, 3);
                let base = (x[2].clone().detach() * 3.0 + 4.0).reshape([2, 4, 8]);
                let mut y = p.lookup(base.clone());
                for it in 1..8 {
                    y = y + p.lookup(base.clone().add_scalar(0.37 * it as f64));
                }
                y + x[2].clone().sum().reshape([1, 1, 1, 1]).mul_scalar(0.0)
            },
        ),
        compare("triplet loss", &[f, f, f], &|x| {
            cfdnet::loss::triplet_loss(x[0].clone(), x[1].clone(), x[2].clone(), 0.5)
                .reshape([1, 1, 1, 1])
        }),
    ];
    // The feature encoder and converter on four views, their parameters' gradients.
    let dev = flex();
    dev.seed(9);
    let start = RaftStereo::new(&RaftStereoConfig::preset("tiny").unwrap(), &dev);
    let features = |device: &Device| {
        let ad = device.clone().autodiff();
        let net = start.clone().fork(&ad).train();
        let views = cfdnet::model::normalize(images(4, 32, 64, 0.3, &ad));
        let feats = net.features(views);
        let r1 = Tensor::<4>::from_data(data(feats.raw.dims(), 1.3), &ad);
        let r2 = Tensor::<4>::from_data(data(feats.converted.dims(), 2.3), &ad);
        let loss = (feats.raw * r1).sum() + (feats.converted * r2).sum();
        let grads = GradientsParams::from_grads(loss.backward(), &net);
        collect(&net, Some(&grads))
    };
    let (gf, gg) = (features(&flex()), features(&gpu()));
    let floor = 1e-3 * global_max(&gf);
    let mut diffs: Vec<(f32, String)> = gf
        .iter()
        .map(|(k, a)| (rel_diff_floor(a, &gg[k], floor), k.clone()))
        .collect();
    diffs.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (d, k) in &diffs {
        let scale = gf[k].iter().fold(0f32, |m, x| m.max(x.abs()));
        println!("encoder gradient {k:<44} {d:9.2e} (max |g| {scale:9.2e})");
    }
    // Biases are printed but not judged: those ahead of an instance norm have a true gradient
    // of 0 (the norm removes any per-channel constant), so only rounding is left to compare.
    let worst = diffs
        .iter()
        .find(|(_, k)| !k.ends_with(".bias"))
        .cloned()
        .unwrap_or_default();
    println!(
        "feature encoder + converter: worst weight {} {:9.2e}",
        worst.1, worst.0
    );
    rows.push(("feature encoder + converter".into(), 0.0, worst.0));
    let bad: Vec<_> = rows
        .iter()
        .filter(|(_, f, b)| *f > REL || *b > REL)
        .collect();
    assert!(
        bad.is_empty(),
        "parts whose wgpu gradient differs from flex: {bad:?}"
    );
}

/// The student's graph cut in three, each differentiated with respect to its inputs: the
/// refinement (correlation, lookups and GRU iterations) from given matching features, the
/// features from given views, and the two joined as `student_losses` joins them (one batch of
/// four views, narrowed into left and right). The first cut whose input gradient differs holds
/// the op at fault.
#[test]
fn student_graph_cut_in_three_has_flex_gradients_on_wgpu() {
    let dev = flex();
    dev.seed(9);
    let start = RaftStereo::new(&RaftStereoConfig::preset("tiny").unwrap(), &dev);
    let (h, w) = (32, 64);
    // The matching features' shape at this size, `[1, F, h/2^K, w/2^K]`.
    let [_, fdim, fh, fw] = start
        .features(cfdnet::model::normalize(images(1, h, w, 0.0, &dev)))
        .converted
        .dims();
    let refine = |x: &[Tensor<4>]| {
        let net = start.clone().fork(&x[0].device()).train();
        let ctx = net.context(cfdnet::model::normalize(images(
            2,
            h,
            w,
            0.0,
            &x[0].device(),
        )));
        let r = net.refine(x[0].clone(), x[1].clone(), ctx, 3, false);
        Tensor::cat(r.disparities, 1)
    };
    let features = |x: &[Tensor<4>]| {
        let net = start.clone().fork(&x[0].device()).train();
        let f = net.features(cfdnet::model::normalize(x[0].clone() * 100.0 + 127.0));
        Tensor::cat(vec![f.raw, f.converted], 1)
    };
    let joined = |x: &[Tensor<4>]| {
        let net = start.clone().fork(&x[0].device()).train();
        let f = net.features(cfdnet::model::normalize(x[0].clone() * 100.0 + 127.0));
        let side = |i: usize| f.converted.clone().narrow(0, i, 1);
        let f1 = Tensor::cat(vec![side(0), side(2)], 0);
        let f2 = Tensor::cat(vec![side(1), side(3)], 0);
        let ctx = net.context(cfdnet::model::normalize(images(
            2,
            h,
            w,
            0.0,
            &x[0].device(),
        )));
        Tensor::cat(net.refine(f1, f2, ctx, 3, false).disparities, 1)
    };
    let joined_one_domain = |x: &[Tensor<4>]| {
        let net = start.clone().fork(&x[0].device()).train();
        let f = net.features(cfdnet::model::normalize(x[0].clone() * 100.0 + 127.0));
        let f1 = f.converted.clone().narrow(0, 0, 1);
        let f2 = f.converted.narrow(0, 1, 1);
        let ctx = net.context(cfdnet::model::normalize(images(
            1,
            h,
            w,
            0.0,
            &x[0].device(),
        )));
        Tensor::cat(net.refine(f1, f2, ctx, 3, false).disparities, 1)
    };
    let rows = [
        compare(
            "refine from features (corr, lookups, GRU), 3 its",
            &[[2, fdim, fh, fw], [2, fdim, fh, fw]],
            &refine,
        ),
        compare("features from 4 views", &[[4, 3, h, w]], &features),
        compare(
            "features + narrow + refine (2 domains)",
            &[[4, 3, h, w]],
            &joined,
        ),
        compare(
            "features + narrow + refine (1 domain)",
            &[[2, 3, h, w]],
            &joined_one_domain,
        ),
    ];
    let bad: Vec<_> = rows
        .iter()
        .filter(|(_, f, b)| *f > REL || *b > REL)
        .collect();
    assert!(
        bad.is_empty(),
        "cuts whose wgpu gradient differs from flex: {bad:?}"
    );
}

/// The encoder's and converter's weight gradients through `tail` (the matching features of
/// two domains, narrowed from one batch of four views, to a map whose Σ·r is the loss), flex
/// against wgpu: the rows above `REL`, biases left out (those ahead of norms have a true
/// gradient of 0, so only rounding).
fn feature_weight_rows(
    name: &str,
    tail: &dyn Fn(&RaftStereo, Tensor<4>, Tensor<4>) -> Tensor<4>,
) -> Vec<(f32, String)> {
    let dev = flex();
    dev.seed(9);
    let start = RaftStereo::new(&RaftStereoConfig::preset("tiny").unwrap(), &dev);
    let run = |device: &Device| {
        let ad = device.clone().autodiff();
        let net = start.clone().fork(&ad).train();
        let f = net.features(cfdnet::model::normalize(images(4, 32, 64, 0.3, &ad)));
        let side = |i: usize| f.converted.clone().narrow(0, i, 1);
        let f1 = Tensor::cat(vec![side(0), side(2)], 0);
        let f2 = Tensor::cat(vec![side(1), side(3)], 0);
        let d = tail(&net, f1, f2);
        let r = Tensor::<4>::from_data(data(d.dims(), 1.7), &ad);
        let grads = GradientsParams::from_grads((d * r).sum().backward(), &net);
        collect(&net, Some(&grads))
    };
    let (gf, gg) = (run(&flex()), run(&gpu()));
    let floor = 1e-3 * global_max(&gf);
    let mut rows: Vec<(f32, String)> = gf
        .iter()
        .filter(|(k, _)| k.starts_with("fnet.") || k.starts_with("converter."))
        .map(|(k, a)| (rel_diff_floor(a, &gg[k], floor), k.clone()))
        .collect();
    rows.sort_by(|a, b| b.0.total_cmp(&a.0));
    let worst = rows.first().cloned().unwrap_or_default();
    println!("{name:<48} worst weight {:<40} {:9.2e}", worst.1, worst.0);
    rows.into_iter()
        .filter(|(d, k)| *d > REL && !k.ends_with(".bias"))
        .collect()
}

/// The joined cut of `student_graph_cut_in_three_…` differentiated with respect to the
/// parameters, then with shorter tails: which part after the features makes the encoder's
/// weight gradients differ while the input gradients agree.
#[test]
fn feature_weight_gradients_through_each_tail_match_flex_on_wgpu() {
    let ctx = |net: &RaftStereo, dev: &Device| {
        net.context(cfdnet::model::normalize(images(2, 32, 64, 0.0, dev)))
    };
    let tails: [(
        &str,
        &dyn Fn(&RaftStereo, Tensor<4>, Tensor<4>) -> Tensor<4>,
    ); 7] = [
        (
            "lookups at integer positions + the context encoder",
            &|net, f1, f2| {
                let [b, _, h, w] = f1.dims();
                let dev = f1.device();
                let c = ctx(net, &dev);
                let p = CorrPyramid::new(f1, f2, 4, 3);
                let coords = Tensor::<1, burn::tensor::Int>::arange(0..w as i64, &dev)
                    .float()
                    .reshape([1, 1, w])
                    .expand([b, h, w]);
                let hidden: Tensor<4> = c.net[0].clone().tanh();
                let [_, ch, hh, hw] = hidden.dims();
                p.lookup(coords).sum().reshape([1, 1, 1, 1])
                    + hidden.reshape([1, 1, 1, b * ch * hh * hw]).sum_dim(3)
            },
        ),
        ("refine, 3 iterations", &|net, f1, f2| {
            let c = ctx(net, &f1.device());
            Tensor::cat(net.refine(f1, f2, c, 3, false).disparities, 1)
        }),
        ("refine, 1 iteration", &|net, f1, f2| {
            let c = ctx(net, &f1.device());
            Tensor::cat(net.refine(f1, f2, c, 1, false).disparities, 1)
        }),
        ("refine, 2 iterations, last answer only", &|net, f1, f2| {
            let c = ctx(net, &f1.device());
            net.refine(f1, f2, c, 2, false).disparities.pop().unwrap()
        }),
        ("correlation pyramid + 3 lookups", &|_, f1, f2| {
            let [b, _, h, w] = f1.dims();
            let p = CorrPyramid::new(f1.clone(), f2, 4, 3);
            let base = Tensor::<3>::from_data(
                TensorData::new(
                    pattern(b * h * w, 0.7)
                        .iter()
                        .map(|v| 2.0 + 3.0 * v)
                        .collect(),
                    [b, h, w],
                ),
                &f1.device(),
            );
            p.lookup(base.clone())
                + p.lookup(base.clone().add_scalar(0.5))
                + p.lookup(base.add_scalar(1.25))
        }),
        ("correlation volume (matmul)", &|_, f1, f2| {
            let a = f1.permute([0, 2, 3, 1]);
            let b = f2.permute([0, 2, 1, 3]);
            a.matmul(b)
        }),
        ("the features themselves", &|_, f1, f2| {
            Tensor::cat(vec![f1, f2], 1)
        }),
    ];
    let mut bad = vec![];
    for (name, tail) in tails {
        let rows = feature_weight_rows(name, tail);
        if !rows.is_empty() {
            bad.push((name, rows.len(), rows[0].clone()));
        }
    }
    assert!(
        bad.is_empty(),
        "tails after which weight gradients differ: {bad:?}"
    );
}

/// Adds `eps` to element `index` of the parameter at `path`.
struct Nudge {
    path: PathStack,
    target: String,
    index: usize,
    eps: f32,
}

impl burn::module::ModuleMapper for Nudge {
    fn enter_module(&mut self, name: &str, container_type: &str) {
        self.path.enter(name, container_type);
    }
    fn exit_module(&mut self, _: &str, container_type: &str) {
        self.path.exit(container_type);
    }
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        if self.path.path() != self.target {
            return param;
        }
        let (index, eps) = (self.index, self.eps);
        param.map(|old| {
            let dims = old.dims();
            let mut v: Vec<f32> = old.clone().into_data().try_to_vec().unwrap();
            v[index] += eps;
            Tensor::from_data(TensorData::new(v, dims), &old.device())
        })
    }
}

/// Which backend is right: central differences (f64 sums of the loss, steps of 1e-2) of the
/// encoder and converter weights where the backends differ most, through the one-iteration
/// refine tail, beside flex's and wgpu's gradients of the same entries. Both must be within 5 %
/// of the differences (their own error at this step: flex was within 3 % on 2026-12-22, wgpu
/// 3–5× off, some of the wrong sign).
#[test]
fn finite_differences_say_which_backend_has_the_encoder_gradient() {
    let dev = flex();
    dev.seed(9);
    let start = RaftStereo::new(&RaftStereoConfig::preset("tiny").unwrap(), &dev);
    let graph = |net: &RaftStereo, d: &Device| {
        let f = net.features(cfdnet::model::normalize(images(4, 32, 64, 0.3, d)));
        let side = |i: usize| f.converted.clone().narrow(0, i, 1);
        let f1 = Tensor::cat(vec![side(0), side(2)], 0);
        let f2 = Tensor::cat(vec![side(1), side(3)], 0);
        let c = net.context(cfdnet::model::normalize(images(2, 32, 64, 0.0, d)));
        let out = Tensor::cat(net.refine(f1, f2, c, 1, false).disparities, 1);
        let r = Tensor::<4>::from_data(data(out.dims(), 1.7), d);
        out * r
    };
    let grads = |device: &Device| {
        let ad = device.clone().autodiff();
        let net = start.clone().fork(&ad).train();
        let g = GradientsParams::from_grads(graph(&net, &ad).sum().backward(), &net);
        collect(&net, Some(&g))
    };
    let (gf, gg) = (grads(&flex()), grads(&gpu()));
    let loss = |net: &RaftStereo| -> f64 {
        let v: Vec<f32> = graph(net, &dev).into_data().try_to_vec().unwrap();
        v.iter().map(|x| f64::from(*x)).sum()
    };
    let nudged = |target: &str, index: usize, eps: f32| {
        start.clone().map(&mut Nudge {
            path: PathStack::default(),
            target: target.into(),
            index,
            eps,
        })
    };
    let (mut worst_flex, mut worst_wgpu) = (0f64, 0f64);
    for target in [
        "converter.pa.weight",
        "converter.conv.weight",
        "fnet.conv2.weight",
    ] {
        // The entries where the backends differ most.
        let (a, b) = (&gf[target], &gg[target]);
        let mut order: Vec<usize> = (0..a.len()).collect();
        order.sort_by(|i, j| (a[*j] - b[*j]).abs().total_cmp(&(a[*i] - b[*i]).abs()));
        for &i in order.iter().take(3) {
            let eps = 1e-2f32;
            let fd = (loss(&nudged(target, i, eps)) - loss(&nudged(target, i, -eps)))
                / (2.0 * f64::from(eps));
            println!(
                "{target}[{i}]: finite differences {fd:12.5e}  flex {:12.5e}  wgpu {:12.5e}",
                a[i], b[i]
            );
            let off = |g: f32| (f64::from(g) - fd).abs() / fd.abs().max(1e-3);
            worst_flex = worst_flex.max(off(a[i]));
            worst_wgpu = worst_wgpu.max(off(b[i]));
        }
    }
    assert!(
        worst_flex < 0.05 && worst_wgpu < 0.05,
        "relative distance to the finite differences: flex {worst_flex:.3}, wgpu {worst_wgpu:.3}"
    );
}

/// The refine tail of `feature_weight_gradients_…` under each `CpuConv` setting. Before other
/// backends took burn's conv2d for every layer, the default setting (1×1 convolutions as
/// matrix products on every backend) gave converter.pa.weight 1.35 relative off on wgpu and
/// `CpuConv::Burn` (no matrix products) agreed: the run that found the fault's trigger.
#[test]
fn refine_tail_weight_gradients_under_each_convolution_path() {
    let ctx = |net: &RaftStereo, dev: &Device| {
        net.context(cfdnet::model::normalize(images(2, 32, 64, 0.0, dev)))
    };
    let mut bad = vec![];
    for conv in [
        netcore::conv::CpuConv::WinogradF2,
        netcore::conv::CpuConv::Burn,
    ] {
        netcore::conv::set_cpu_conv(conv);
        let name = format!("refine, 1 iteration, {conv:?}");
        let rows = feature_weight_rows(&name, &|net, f1, f2| {
            let c = ctx(net, &f1.device());
            Tensor::cat(net.refine(f1, f2, c, 1, false).disparities, 1)
        });
        if !rows.is_empty() {
            bad.push((conv, rows.len(), rows[0].clone()));
        }
    }
    netcore::conv::set_cpu_conv(netcore::conv::CpuConv::WinogradF2);
    assert!(
        bad.is_empty(),
        "paths under which weight gradients differ: {bad:?}"
    );
}

/// Candidates for the smallest graph that shows the difference: a 1×1 convolution as
/// netcore's matrix-product path writes it (the weight expanded over the batch times a
/// reshaped view of the input), with the input then used again by element-wise ops that
/// burn's fusion may run in place.
#[test]
fn matrix_product_convolution_with_its_input_reused_has_flex_gradients_on_wgpu() {
    let (b, c, o, h, w) = (2usize, 16usize, 8usize, 16usize, 32usize);
    let flat = |t: Tensor<4>| {
        let n: usize = t.dims().iter().product();
        t.reshape([1, 1, 1, n])
    };
    type Case<'a> = (&'a str, Box<Op<'a>>);
    let cases: Vec<Case<'_>> = vec![
        (
            "expand·matmul(reshape(x)), then x·2+1",
            Box::new(move |xs| {
                let x = xs[1].clone() * 1.5;
                let cols = x.clone().reshape([b, c, h * w]);
                let y = xs[0]
                    .clone()
                    .reshape([1, o, c])
                    .expand([b, o, c])
                    .matmul(cols);
                let x2 = x * 2.0 + 1.0;
                Tensor::cat(vec![flat(y.reshape([b, o, h, w])), flat(x2)], 3)
            }),
        ),
        (
            "expand·matmul(reshape(x)), x·2+1 first",
            Box::new(move |xs| {
                let x = xs[1].clone() * 1.5;
                let x2 = x.clone() * 2.0 + 1.0;
                let cols = x.reshape([b, c, h * w]);
                let y = xs[0]
                    .clone()
                    .reshape([1, o, c])
                    .expand([b, o, c])
                    .matmul(cols);
                Tensor::cat(vec![flat(y.reshape([b, o, h, w])), flat(x2)], 3)
            }),
        ),
        (
            "expand·matmul(reshape(x)) alone",
            Box::new(move |xs| {
                let x = xs[1].clone() * 1.5;
                let cols = x.reshape([b, c, h * w]);
                let y = xs[0]
                    .clone()
                    .reshape([1, o, c])
                    .expand([b, o, c])
                    .matmul(cols);
                y.reshape([b, o, h, w])
            }),
        ),
        (
            "matmul(reshape(x)) without expand (batch 1), then x·2+1",
            Box::new(move |xs| {
                let x = xs[1].clone().narrow(0, 0, 1) * 1.5;
                let cols = x.clone().reshape([1, c, h * w]);
                let y = xs[0].clone().reshape([1, o, c]).matmul(cols);
                let x2 = x * 2.0 + 1.0;
                Tensor::cat(vec![flat(y.reshape([1, o, h, w])), flat(x2)], 3)
            }),
        ),
        (
            "expand·matmul(x) of a 4-D x (no reshape), then x·2+1",
            Box::new(move |xs| {
                let x = xs[1].clone().reshape([1, b, c, h * w]) * 1.5;
                let y = xs[0]
                    .clone()
                    .reshape([1, 1, o, c])
                    .expand([1, b, o, c])
                    .matmul(x.clone());
                let x2 = x * 2.0 + 1.0;
                Tensor::cat(vec![flat(y), flat(x2)], 3)
            }),
        ),
        (
            "im2col_conv 1×1, then relu(x)·3 and a second 1×1",
            Box::new(move |xs| {
                let x = xs[1].clone() * 1.5;
                let wt = xs[0].clone().reshape([o, c, 1, 1]);
                let y = netcore::conv::im2col_conv(x.clone(), wt, None, 1, 0);
                let x2 = burn::tensor::activation::relu(x) * 3.0;
                let w2 = xs[0].clone().reshape([o, c, 1, 1]) * 0.5;
                let y2 = netcore::conv::im2col_conv(x2, w2, None, 1, 0);
                Tensor::cat(vec![flat(y), flat(y2)], 3)
            }),
        ),
    ];
    let mut bad = vec![];
    for (name, op) in &cases {
        let (n, fwd, bwd) = compare(name, &[[1, o, c, 1], [b, c, h, w]], op.as_ref());
        if fwd > REL || bwd > REL {
            bad.push((n, fwd, bwd));
        }
    }
    assert!(bad.is_empty(), "graphs whose gradients differ: {bad:?}");
}
