//! FoggyStereo as ONNX: [`FoggyStereo::forward`] and [`FoggyStereo::joint`] box by box —
//! feature trunk, concatenation cost volume, scattering head, fog volume, the two 3-D
//! aggregations (each 3-D convolution written as its 2-D taps over the candidates, shifted and
//! summed, as [`super::volume3d::Conv3`] computes it), fusion and soft-argmin, upsampling.
//! Volumes are `[1, D, C, h, w]` with D (the candidates) fixed by the network, so every shift
//! along D is static; the sides come from the inputs.

use super::FoggyStereo;
use super::SCALE;
use super::fog_volume::{LOG_FLOOR, candidate_disparity};
use super::volume3d::{Aggregation, Block3, Conv3, Hourglass};
use crate::config::Render;
use crate::export::leaky;
use onnx::OnnxError;
use onnx::export::layers::{conv, norm};
use onnx::export::{Attr, Graph};

type R = Result<String, OnnxError>;

/// [`super::cost_volume::concat_volume`]: `[1, D, 2C, h, w]`, candidate i pairing left column
/// x (zero where x < i) with right column x − i (zeros entering at the left); a candidate past
/// the width is all zeros, as there.
fn cost_volume(g: &mut Graph, l: &str, r: &str, candidates: usize) -> String {
    let w = g.sides(l, 3, 4);
    let w = g.squeeze(&w, &[0]);
    let (zero, one) = (g.int(0), g.int(1));
    let cols = g.op("Range", &[&zero, &w, &one], vec![]);
    let cols = g.cast(&cols, onnx::export::Elem::F32);
    let mut planes = Vec::new();
    for i in 0..candidates as i64 {
        let pair = if i == 0 {
            g.concat(&[l, r], 1)
        } else {
            let at = g.scalar(i as f32);
            let keep = g.op("GreaterOrEqual", &[&cols, &at], vec![]);
            let keep = g.cast(&keep, onnx::export::Elem::F32);
            let ls = g.mul(l, &keep);
            let rs = g.pad_axis(r, 4, 3, i, 0);
            let rs = g.slice(&rs, 3, 0, -i);
            g.concat(&[&ls, &rs], 1)
        };
        planes.push(g.unsqueeze(&pair, &[1]));
    }
    let refs: Vec<&str> = planes.iter().map(String::as_str).collect();
    g.concat(&refs, 1)
}

/// [`super::scattering::ScatteringHead::forward`]: (β `[1, 1]`, airlight `[1, 1]`).
fn scattering(g: &mut Graph, n: &FoggyStereo, left: &str) -> Result<(String, String), OnnxError> {
    let s = &n.scattering;
    let mut x = left.to_string();
    for (i, (c, nm)) in s.convs.iter().zip(&s.norms).enumerate() {
        let y = conv(g, c, &x, &format!("scattering.convs.{i}"))?;
        let y = norm(g, nm, &y, &format!("scattering.norms.{i}"))?;
        x = leaky(g, &y);
    }
    let branch = |g: &mut Graph, b: &super::scattering::Branch, name: &str| -> R {
        let y = conv(g, &b.conv, &x, &format!("scattering.{name}.conv"))?;
        let y = leaky(g, &y);
        let y = conv(g, &b.out, &y, &format!("scattering.{name}.out"))?;
        let y = g.reduce_mean(&y, &[3], false);
        Ok(g.reduce_mean(&y, &[2], false)) // [1, 1]
    };
    let b = branch(g, &s.beta, "beta")?;
    let a = branch(g, &s.airlight, "airlight")?;
    let b = g.op("Softplus", &[&b], vec![]);
    let beta = g.mul_scalar(&b, s.beta_scale);
    Ok((beta, g.sigmoid(&a)))
}

/// [`super::fog_volume::fog_volume`]: `[1, D, 4, h/4, w/4]`.
fn fog_volume(g: &mut Graph, n: &FoggyStereo, left: &str, beta: &str, air: &str) -> String {
    let s = SCALE as i64;
    let small = g.op(
        "AveragePool",
        &[left],
        vec![
            Attr::Ints("kernel_shape", vec![s, s]),
            Attr::Ints("strides", vec![s, s]),
        ],
    );
    let grey = g.reduce_mean(&small, &[1], true);
    let x = g.concat(&[&small, &grey], 1);
    let x = g.unsqueeze(&x, &[1]); // [1, 1, 4, h, w]
    let d = n.candidates;
    let inv: Vec<f32> = (0..d)
        .map(|i| 1.0 / candidate_disparity(i, SCALE))
        .collect();
    let inv = g.floats(&[1, d], &inv);
    let tau = g.mul(beta, &inv);
    let top = g.scalar(n.max_optical_depth);
    let tau = g.op("Min", &[&tau, &top], vec![]);
    let shape = g.ints(&[1, d as i64, 1, 1, 1]);
    let tau = g.reshape(&tau, &shape);
    let shape = g.ints(&[1, 1, 1, 1, 1]);
    let a = g.reshape(air, &shape);
    let diff = g.sub(&x, &a);
    match if n.log_render {
        Render::Log
    } else {
        Render::Linear
    } {
        Render::Log => {
            let m = g.op("Abs", &[&diff], vec![]);
            let floor = g.scalar(LOG_FLOOR);
            let m = g.op("Max", &[&m, &floor], vec![]);
            let m = g.op("Log", &[&m], vec![]);
            g.add(&m, &tau)
        }
        Render::Linear => {
            let e = g.op("Exp", &[&tau], vec![]);
            let y = g.mul(&diff, &e);
            g.add(&y, &a)
        }
    }
}

/// [`Conv3::forward`] on `[1, D, C, h, w]` with D = `d`; returns the output and its D.
fn conv3(
    g: &mut Graph,
    c: &Conv3,
    x: &str,
    d: usize,
    name: &str,
) -> Result<(String, usize), OnnxError> {
    let flat = g.squeeze(x, &[0]); // [D, C, h, w]
    let y = conv(g, &c.taps, &flat, &format!("{name}.taps"))?;
    let y = g.unsqueeze(&y, &[0]); // [1, D, 3·out, h2, w2]
    let o = c.out as i64;
    let tap = |g: &mut Graph, k: i64| g.slice(&y, 2, k * o, (k + 1) * o);
    let mut sum = tap(g, 1);
    if d > 1 {
        // out[z] = tap₋₁(x[z − 1]) + tap₀(x[z]) + tap₊₁(x[z + 1]).
        let t0 = tap(g, 0);
        let t0 = g.slice(&t0, 1, 0, d as i64 - 1);
        let before = g.pad_axis(&t0, 5, 1, 1, 0);
        let t2 = tap(g, 2);
        let t2 = g.slice(&t2, 1, 1, d as i64);
        let after = g.pad_axis(&t2, 5, 1, 0, 1);
        sum = g.add(&sum, &before);
        sum = g.add(&sum, &after);
    }
    if c.stride == 1 {
        return Ok((sum, d));
    }
    let s = c.stride as i64;
    let (st, en, ax, step) = (
        g.ints(&[0]),
        g.ints(&[i64::MAX]),
        g.ints(&[1]),
        g.ints(&[s]),
    );
    let out = g.op("Slice", &[&sum, &st, &en, &ax, &step], vec![]);
    Ok((out, d.div_ceil(c.stride)))
}

fn block3(
    g: &mut Graph,
    b: &Block3,
    x: &str,
    d: usize,
    name: &str,
) -> Result<(String, usize), OnnxError> {
    let (y, d) = conv3(g, &b.conv, x, d, &format!("{name}.conv"))?;
    let flat = g.squeeze(&y, &[0]);
    let flat = norm(g, &b.norm, &flat, &format!("{name}.norm"))?;
    Ok((g.unsqueeze(&flat, &[0]), d))
}

/// [`crate::blocks::upsample_axis`]: bilinear ×2 along `axis` of a rank-`rank` tensor
/// (half-pixel, clamped at the ends), the two phases interleaved.
fn upsample_axis(g: &mut Graph, x: &str, axis: usize, rank: usize) -> String {
    let a = axis as i64;
    let first = g.slice(x, a, 0, 1);
    let most = g.slice(x, a, 0, -1);
    let prev = g.concat(&[&first, &most], a);
    let rest = g.slice(x, a, 1, i64::MAX);
    let last = g.slice(x, a, -1, i64::MAX);
    let next = g.concat(&[&rest, &last], a);
    let (q, t) = (g.scalar(0.25), g.scalar(0.75));
    let xt = g.mul(x, &t);
    let pq = g.mul(&prev, &q);
    let even = g.add(&pq, &xt);
    let nq = g.mul(&next, &q);
    let odd = g.add(&xt, &nq);
    let even = g.unsqueeze(&even, &[a + 1]);
    let odd = g.unsqueeze(&odd, &[a + 1]);
    let both = g.concat(&[&even, &odd], a + 1);
    let lead = g.sides(x, 0, a);
    let n = g.sides(x, a, a + 1);
    let two = g.ints(&[2]);
    let n2 = g.mul(&n, &two);
    let tail = g.sides(x, a + 1, rank as i64);
    let shape = if axis == 0 {
        g.concat(&[&n2, &tail], 0)
    } else {
        g.concat(&[&lead, &n2, &tail], 0)
    };
    g.reshape(&both, &shape)
}

fn hourglass(
    g: &mut Graph,
    h: &Hourglass,
    x: &str,
    d: usize,
    name: &str,
) -> Result<String, OnnxError> {
    let mut levels = vec![(x.to_string(), d)];
    for (k, pair) in h.down.chunks(2).enumerate() {
        let (prev, dp) = levels.last().cloned().expect("the input level");
        let (y, dy) = block3(g, &pair[0], &prev, dp, &format!("{name}.down.{}", 2 * k))?;
        let y = g.relu(&y);
        let (y, dy) = block3(g, &pair[1], &y, dy, &format!("{name}.down.{}", 2 * k + 1))?;
        levels.push((g.relu(&y), dy));
    }
    let (mut y, mut dy) = levels.pop().expect("the deepest level");
    for (k, block) in h.up.iter().enumerate() {
        let (skip, ds) = levels.pop().expect("one skip per up stage");
        let mut up = y.clone();
        for axis in [1, 3, 4] {
            up = upsample_axis(g, &up, axis, 5);
        }
        // The doubled candidates of an odd count are one too many: keep the skip's.
        if 2 * dy != ds {
            up = g.slice(&up, 1, 0, ds as i64);
        }
        let (z, _) = block3(g, block, &up, ds, &format!("{name}.up.{k}"))?;
        let z = g.add(&z, &skip);
        y = g.relu(&z);
        dy = ds;
    }
    Ok(y)
}

fn aggregation(g: &mut Graph, a: &Aggregation, x: &str, d: usize, name: &str) -> R {
    let mut x = x.to_string();
    for (k, b) in a.pre.iter().enumerate() {
        let (y, _) = block3(g, b, &x, d, &format!("{name}.pre.{k}"))?;
        x = g.relu(&y);
    }
    hourglass(g, &a.hourglass, &x, d, &format!("{name}.hourglass"))
}

/// `[1, D, C, h, w]` weighted by its variance over D (`var_bias(1) · v`).
fn variance_weighted(g: &mut Graph, v: &str) -> String {
    let m = g.reduce_mean(v, &[1], true);
    let c = g.sub(v, &m);
    let sq = g.mul(&c, &c);
    let var = g.reduce_mean(&sq, &[1], true);
    g.mul(&var, v)
}

/// Disparity `[1, 1, H, W]`, transmission `[1, 1, H, W]`, airlight `[1, 1]`.
pub(crate) fn forward(
    g: &mut Graph,
    n: &FoggyStereo,
    l: &str,
    r: &str,
) -> Result<[String; 3], OnnxError> {
    let trunk = |g: &mut Graph, x: &str| -> R {
        let f = &n.features;
        let y = res_block(g, &f.half, x, "features.half")?;
        let y = res_block(g, &f.quarter, &y, "features.quarter")?;
        let y = res_block(g, &f.refine, &y, "features.refine")?;
        conv(g, &f.unary, &y, "features.unary")
    };
    // Each view on its own (burn batches them; the norms treat samples apart at inference).
    let (fl, fr) = (trunk(g, l)?, trunk(g, r)?);
    let d = n.candidates;
    let cost = cost_volume(g, &fl, &fr, d);
    let (beta, air) = scattering(g, n, l)?;
    let fog = fog_volume(g, n, l, &beta, &air);
    let cost = aggregation(g, &n.cost, &cost, d, "cost")?;
    let fog = aggregation(g, &n.fog, &fog, d, "fog")?;
    let wc = variance_weighted(g, &cost);
    let wf = variance_weighted(g, &fog);
    let mut x = g.concat(&[&wc, &wf], 2);
    for (k, b) in n.fusion.blocks.iter().enumerate() {
        let (y, _) = block3(g, b, &x, d, &format!("fusion.blocks.{k}"))?;
        x = g.relu(&y);
    }
    let (c, _) = conv3(g, &n.fusion.cost, &x, d, "fusion.cost")?;
    let c = g.squeeze(&c, &[2]); // [1, D, h, w]
    // Soft-argmin over the candidates.
    let p = g.softmax(&c, 1);
    let values: Vec<f32> = (0..d).map(|i| (SCALE * i) as f32).collect();
    let values = g.floats(&[1, d, 1, 1], &values);
    let pv = g.mul(&p, &values);
    let quarter = g.reduce_sum(&pv, &[1], true);
    let mut disp = quarter;
    for _ in 0..2 {
        for axis in [2, 3] {
            disp = upsample_axis(g, &disp, axis, 4);
        }
    }
    // [`FoggyStereo::joint`]'s transmission: exp(−min(β / max(d, 1), τ_max)).
    let one = g.scalar(1.0);
    let dd = g.op("Max", &[&disp, &one], vec![]);
    let shape = g.ints(&[1, 1, 1, 1]);
    let b = g.reshape(&beta, &shape);
    let ratio = g.op("Div", &[&b, &dd], vec![]);
    let top = g.scalar(n.max_optical_depth);
    let ratio = g.op("Min", &[&ratio, &top], vec![]);
    let neg = g.neg(&ratio);
    let t = g.op("Exp", &[&neg], vec![]);
    Ok([disp, t, air])
}

fn res_block(g: &mut Graph, b: &crate::blocks::ResBlock, x: &str, name: &str) -> R {
    crate::export::res_block(g, b, x, name)
}
