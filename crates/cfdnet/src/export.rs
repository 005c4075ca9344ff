//! RAFT-Stereo and the CFDNet students as ONNX (`fogbench export`): [`RaftStereo::forward`] in
//! test mode written operator by operator, box by box as in [`crate::model`] — encoders,
//! converter, correlation pyramid and its lookup, the unrolled GRU iterations, convex
//! upsampling. Inputs `left`, `right`: `[1, 3, H, W]` in 0…255 with H and W multiples of 32 (the
//! `onnx:` model pads to that); output `disparity`: `[1, 1, H, W]`, positive. Every shape the
//! graph needs is read from its inputs, so one graph serves fixed and dynamic sides.

use crate::checkpoint::{self, Network};
use crate::config::RaftStereoConfig;
use crate::converter::Converter;
use crate::error::CfdError;
use crate::extractor::{ContextEncoder, ContextHead, FeatureEncoder, ResidualBlock, Trunk};
use crate::inference::load_pth;
use crate::model::RaftStereo;
use crate::update::{ConvGru, UpdateBlock};
use burn::prelude::Device;
use onnx::OnnxError;
use onnx::export::layers::{conv, norm};
use onnx::export::{Attr, Dim, Elem, Graph};
use std::path::Path;

/// What the exported graph is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ExportOptions {
    /// Refinement iterations, unrolled.
    pub iters: usize,
    /// `(height, width)` declared by the inputs; `None`: symbolic sides (`height`, `width`).
    pub size: Option<(usize, usize)>,
}

/// The side every input must be a multiple of.
pub const EXPORT_MULTIPLE: usize = 32;

type R = Result<String, OnnxError>;

/// The network a weight file holds (`.cfd` student or converted RAFT-Stereo, official `.pth`)
/// and its default iterations, ready to export; a teacher (four views in) is refused.
pub fn open(path: &Path) -> Result<(RaftStereo, usize), CfdError> {
    let device = Device::flex();
    if path.extension().is_some_and(|e| e == "pth" || e == "pt") {
        let (net, _) = load_pth(path, true, &device)?;
        let iters = net.config.iters;
        return Ok((net, iters));
    }
    let l = checkpoint::load(path, &device)?;
    match l.network {
        Network::Student(s) => Ok((s, l.meta.network.iters)),
        Network::Teacher(_) => Err(CfdError::Weights {
            path: path.to_path_buf(),
            reason: "a CFDNet teacher reads the clean and the foggy pair (four views); export its students, which read one pair".into(),
        }),
    }
}

/// `path`'s network as ONNX bytes, `iters` unrolled (`None`: the weights' own), its inputs
/// `size` = (height, width) or dynamic; and the iterations unrolled.
pub fn export_file(
    path: &Path,
    iters: Option<usize>,
    size: Option<(usize, usize)>,
) -> Result<(Vec<u8>, usize), CfdError> {
    let (net, default_iters) = open(path)?;
    let opts = ExportOptions {
        iters: iters.unwrap_or(default_iters),
        size,
    };
    let bytes = to_onnx(&net, &opts).map_err(|source| CfdError::Export {
        weights: path.to_path_buf(),
        source,
    })?;
    Ok((bytes, opts.iters))
}

fn bad(reason: String) -> OnnxError {
    OnnxError::Export { reason }
}

/// The ONNX model's bytes for `net` (a student or plain RAFT-Stereo) under `opts`.
pub fn to_onnx(net: &RaftStereo, opts: &ExportOptions) -> Result<Vec<u8>, OnnxError> {
    if opts.iters == 0 {
        return Err(bad("iters must be at least 1".into()));
    }
    let multiple = EXPORT_MULTIPLE.max(1 << (net.config.n_downsample + 2));
    if let Some((h, w)) = opts.size
        && (h == 0 || w == 0 || h % multiple != 0 || w % multiple != 0)
    {
        return Err(bad(format!(
            "height {h} and width {w} must be positive multiples of {multiple} (the onnx: model pads pairs to that)"
        )));
    }
    let dims = match opts.size {
        Some((h, w)) => [1, 3, h, w].map(Dim::Fixed).to_vec(),
        None => vec![
            Dim::Fixed(1),
            Dim::Fixed(3),
            Dim::Named("height".into()),
            Dim::Named("width".into()),
        ],
    };
    let mut out_dims = dims.clone();
    out_dims[1] = Dim::Fixed(1);
    let mut g = Graph::new();
    let left = g.input("left", &dims);
    let right = g.input("right", &dims);
    let disparity = forward(&mut g, net, &left, &right, opts.iters)?;
    g.output(&disparity, "disparity", &out_dims);
    let cfg = &net.config;
    Ok(g.finish(
        "raft-stereo",
        &[
            ("fogbench.family", "raft-stereo".to_string()),
            ("fogbench.iters", opts.iters.to_string()),
            (
                "fogbench.input",
                "left, right: [1, 3, H, W], RGB 0-255, H and W multiples of 32".into(),
            ),
            (
                "fogbench.output",
                "disparity: [1, 1, H, W], positive, left view".into(),
            ),
            ("fogbench.config", format!("{cfg:?}")),
        ],
    ))
}

/// [`RaftStereo::forward`] with `test_mode`: the last iteration's upsampled disparity.
fn forward(g: &mut Graph, net: &RaftStereo, left: &str, right: &str, iters: usize) -> R {
    let scale = g.scalar(2.0 / 255.0);
    let one = g.scalar(1.0);
    let normalize = |g: &mut Graph, x: &str| {
        let y = g.mul(x, &scale);
        g.sub(&y, &one)
    };
    let l = normalize(g, left);
    let r = normalize(g, right);
    // Each view through the encoders on its own (burn batches them; every norm treats samples
    // apart at inference, so the values are the same): runtimes plan a batch of one better
    // (tract's convolutions then skip a materialised im2col).
    let (levels, raw) = match &net.fnet {
        Some(f) => {
            let t = trunk(g, &net.cnet.trunk, &l, "cnet.trunk")?;
            let levels = context_heads(g, &net.cnet, &t)?;
            (
                levels,
                [feature_encoder(g, f, &l)?, feature_encoder(g, f, &r)?],
            )
        }
        None => {
            let head =
                net.cnet.conv2.as_ref().ok_or_else(|| {
                    bad("a shared-backbone network without its feature head".into())
                })?;
            let mut levels = Vec::new();
            let mut raw = Vec::new();
            for (i, view) in [&l, &r].into_iter().enumerate() {
                let v = trunk(g, &net.cnet.trunk, view, "cnet.trunk")?;
                if i == 0 {
                    levels = context_heads(g, &net.cnet, &v)?;
                }
                let y = residual(g, &head.res, &v, "cnet.conv2.res")?;
                raw.push(conv(g, &head.conv, &y, "cnet.conv2.conv")?);
            }
            let [a, b] = [raw[0].clone(), raw[1].clone()];
            (levels, [a, b])
        }
    };
    let [f1, f2] = match &net.converter {
        Some(c) => [converter(g, c, &raw[0])?, converter(g, c, &raw[1])?],
        None => raw,
    };
    // The GRUs' initial states and gate biases (`context_from`).
    let cfg = &net.config;
    let mut hidden = Vec::new();
    let mut biases = Vec::new();
    for (l, ((h, c), zqr)) in levels.iter().zip(&net.context_zqr_convs).enumerate() {
        hidden.push(g.tanh(h));
        let c = g.relu(c);
        let gates = conv(g, zqr, &c, &format!("context_zqr_convs.{l}"))?;
        let d = cfg.hidden_dims[l] as i64;
        biases.push([0, 1, 2].map(|k| g.slice(&gates, 1, k * d, (k + 1) * d)));
    }
    refine(g, net, &f1, &f2, hidden, &biases, iters)
}

fn residual(g: &mut Graph, b: &ResidualBlock, x: &str, name: &str) -> R {
    let y = conv(g, &b.conv1, x, &format!("{name}.conv1"))?;
    let y = norm(g, &b.norm1, &y, &format!("{name}.norm1"))?;
    let y = g.relu(&y);
    let y = conv(g, &b.conv2, &y, &format!("{name}.conv2"))?;
    let y = norm(g, &b.norm2, &y, &format!("{name}.norm2"))?;
    let y = g.relu(&y);
    let x = match &b.downsample {
        Some(s) => {
            let x = conv(g, &s.conv, x, &format!("{name}.downsample.conv"))?;
            norm(g, &s.norm, &x, &format!("{name}.downsample.norm"))?
        }
        None => x.to_string(),
    };
    let sum = g.add(&x, &y);
    Ok(g.relu(&sum))
}

fn blocks(g: &mut Graph, bs: &[ResidualBlock], x: &str, name: &str) -> R {
    let mut x = x.to_string();
    for (i, b) in bs.iter().enumerate() {
        x = residual(g, b, &x, &format!("{name}.{i}"))?;
    }
    Ok(x)
}

fn trunk(g: &mut Graph, t: &Trunk, x: &str, name: &str) -> R {
    let y = conv(g, &t.conv1, x, &format!("{name}.conv1"))?;
    let y = norm(g, &t.norm1, &y, &format!("{name}.norm1"))?;
    let y = g.relu(&y);
    let y = blocks(g, &t.layer1, &y, &format!("{name}.layer1"))?;
    let y = blocks(g, &t.layer2, &y, &format!("{name}.layer2"))?;
    blocks(g, &t.layer3, &y, &format!("{name}.layer3"))
}

fn feature_encoder(g: &mut Graph, f: &FeatureEncoder, x: &str) -> R {
    let y = trunk(g, &f.trunk, x, "fnet.trunk")?;
    conv(g, &f.conv2, &y, "fnet.conv2")
}

fn head(g: &mut Graph, h: &ContextHead, x: &str, name: &str) -> R {
    let y = residual(g, &h.res, x, &format!("{name}.res"))?;
    conv(g, &h.conv, &y, &format!("{name}.conv"))
}

/// Per level, finest first: (hidden, context) before their tanh and ReLU.
fn context_heads(
    g: &mut Graph,
    c: &ContextEncoder,
    x: &str,
) -> Result<Vec<(String, String)>, OnnxError> {
    let pair = |g: &mut Graph, hs: &[ContextHead], x: &str, name: &str| {
        Ok::<_, OnnxError>((
            head(g, &hs[0], x, &format!("{name}.0"))?,
            head(g, &hs[1], x, &format!("{name}.1"))?,
        ))
    };
    let mut out = vec![pair(g, &c.outputs08, x, "cnet.outputs08")?];
    if c.outputs16.is_empty() {
        return Ok(out);
    }
    let y = blocks(g, &c.layer4, x, "cnet.layer4")?;
    out.push(pair(g, &c.outputs16, &y, "cnet.outputs16")?);
    if c.outputs32.is_empty() {
        return Ok(out);
    }
    let z = blocks(g, &c.layer5, &y, "cnet.layer5")?;
    out.push((
        conv(g, &c.outputs32[0], &z, "cnet.outputs32.0")?,
        conv(g, &c.outputs32[1], &z, "cnet.outputs32.1")?,
    ));
    Ok(out)
}

fn converter(g: &mut Graph, c: &Converter, f: &str) -> R {
    let gap = |g: &mut Graph, x: &str| g.op("GlobalAveragePool", &[x], vec![]);
    Ok(match c {
        Converter::Paper(m) => {
            let y = conv(g, &m.conv, f, "converter.conv")?;
            let y = g.add(f, &y);
            let pa = conv(g, &m.pa, &y, "converter.pa")?;
            let pa = g.sigmoid(&pa);
            let y = g.mul(&y, &pa);
            let pooled = gap(g, &y);
            let ca = conv(g, &m.ca, &pooled, "converter.ca")?;
            let ca = g.sigmoid(&ca);
            let y = g.mul(&y, &ca);
            g.add(f, &y)
        }
        Converter::Ffa(m) => {
            let y = conv(g, &m.conv1, f, "converter.conv1")?;
            let y = g.relu(&y);
            let y = g.add(&y, f);
            let y = conv(g, &m.conv2, &y, "converter.conv2")?;
            let pooled = gap(g, &y);
            let ca = conv(g, &m.ca1, &pooled, "converter.ca1")?;
            let ca = g.relu(&ca);
            let ca = conv(g, &m.ca2, &ca, "converter.ca2")?;
            let ca = g.sigmoid(&ca);
            let y = g.mul(&y, &ca);
            let pa = conv(g, &m.pa1, &y, "converter.pa1")?;
            let pa = g.relu(&pa);
            let pa = conv(g, &m.pa2, &pa, "converter.pa2")?;
            let pa = g.sigmoid(&pa);
            let y = g.mul(&y, &pa);
            g.add(f, &y)
        }
    })
}

/// The correlation pyramid of [`crate::corr::CorrPyramid::new`]: level l `[1, h, w, ⌊w/2^l⌋]`.
fn pyramid(g: &mut Graph, f1: &str, f2: &str, cfg: &RaftStereoConfig) -> Vec<String> {
    let a = g.transpose(f1, &[0, 2, 3, 1]);
    let b = g.transpose(f2, &[0, 2, 1, 3]);
    let prod = g.matmul(&a, &b);
    let root = g.scalar((cfg.feature_dim as f64).sqrt() as f32);
    let mut corr = g.op("Div", &[&prod, &root], vec![]);
    let mut out = vec![corr.clone()];
    for _ in 1..cfg.corr_levels {
        // Average pairs along the right view's x, flooring odd widths.
        corr = g.op(
            "AveragePool",
            &[&corr],
            vec![
                Attr::Ints("kernel_shape", vec![1, 2]),
                Attr::Ints("strides", vec![1, 2]),
            ],
        );
        out.push(corr.clone());
    }
    out
}

/// [`crate::corr::CorrPyramid::lookup`]: `x: [1, h, w]` → `[1, levels·(2r+1), h, w]`.
fn lookup(g: &mut Graph, levels: &[String], x: &str, radius: usize) -> String {
    let taps = 2 * radius as i64 + 1;
    let r = radius as i64;
    let offsets = g.ints(&(-r..r + 2).collect::<Vec<_>>());
    let zero = g.int(0);
    let one = g.ints(&[1]);
    let mut out = Vec::new();
    for (l, corr) in levels.iter().enumerate() {
        let div = g.scalar((1u64 << l) as f32);
        let xl = g.op("Div", &[x, &div], vec![]);
        let x0 = g.op("Floor", &[&xl], vec![]);
        let frac = g.sub(&xl, &x0);
        let frac = g.unsqueeze(&frac, &[3]);
        let base = g.cast(&x0, Elem::I64);
        let base = g.unsqueeze(&base, &[3]);
        let idx = g.add(&base, &offsets); // [1, h, w, taps + 1]
        let w2 = g.sides(corr, 3, 4);
        let last = g.sub(&w2, &one);
        let ge = g.op("GreaterOrEqual", &[&idx, &zero], vec![]);
        let le = g.op("LessOrEqual", &[&idx, &last], vec![]);
        let valid = g.op("And", &[&ge, &le], vec![]);
        let valid = g.cast(&valid, Elem::F32);
        let clamped = g.op("Min", &[&idx, &last], vec![]);
        let clamped = g.op("Max", &[&clamped, &zero], vec![]);
        let picked = g.op(
            "GatherElements",
            &[corr, &clamped],
            vec![Attr::Int("axis", 3)],
        );
        let picked = g.mul(&picked, &valid);
        let lo = g.slice(&picked, 3, 0, taps);
        let hi = g.slice(&picked, 3, 1, taps + 1);
        let step = g.sub(&hi, &lo);
        let step = g.mul(&step, &frac);
        out.push(g.add(&lo, &step));
    }
    let refs: Vec<&str> = out.iter().map(String::as_str).collect();
    let all = g.concat(&refs, 3);
    g.transpose(&all, &[0, 3, 1, 2])
}

/// RAFT-Stereo's `pool2x`: 3×3 average, stride 2, padding counted.
fn pool2x(g: &mut Graph, x: &str) -> String {
    g.op(
        "AveragePool",
        &[x],
        vec![
            Attr::Ints("kernel_shape", vec![3, 3]),
            Attr::Ints("strides", vec![2, 2]),
            Attr::Ints("pads", vec![1, 1, 1, 1]),
            Attr::Int("count_include_pad", 1),
        ],
    )
}

/// Bilinear resize with aligned corners to `like`'s sides ([`crate::update::interp`]).
fn interp(g: &mut Graph, x: &str, like: &str) -> String {
    let nc = g.sides(x, 0, 2);
    let hw = g.sides(like, 2, 4);
    let sizes = g.concat(&[&nc, &hw], 0);
    g.op(
        "Resize",
        &[x, "", "", &sizes],
        vec![
            Attr::Str("mode", "linear"),
            Attr::Str("coordinate_transformation_mode", "align_corners"),
        ],
    )
}

fn gru(g: &mut Graph, m: &ConvGru, h: &str, bias: &[String; 3], x: &[String], name: &str) -> R {
    let mut parts: Vec<&str> = vec![h];
    parts.extend(x.iter().map(String::as_str));
    let hx = g.concat(&parts, 1);
    let z = conv(g, &m.convz, &hx, &format!("{name}.convz"))?;
    let z = g.add(&z, &bias[0]);
    let z = g.sigmoid(&z);
    let r = conv(g, &m.convr, &hx, &format!("{name}.convr"))?;
    let r = g.add(&r, &bias[1]);
    let r = g.sigmoid(&r);
    let rh = g.mul(&r, h);
    let mut parts: Vec<&str> = vec![&rh];
    parts.extend(x.iter().map(String::as_str));
    let rhx = g.concat(&parts, 1);
    let q = conv(g, &m.convq, &rhx, &format!("{name}.convq"))?;
    let q = g.add(&q, &bias[2]);
    let q = g.tanh(&q);
    let d = g.sub(&q, h);
    let d = g.mul(&z, &d);
    Ok(g.add(h, &d))
}

fn motion(g: &mut Graph, u: &UpdateBlock, flow: &str, corr: &str) -> R {
    let e = &u.encoder;
    let n = "update_block.encoder";
    let c = conv(g, &e.convc1, corr, &format!("{n}.convc1"))?;
    let c = g.relu(&c);
    let c = conv(g, &e.convc2, &c, &format!("{n}.convc2"))?;
    let c = g.relu(&c);
    let f = conv(g, &e.convf1, flow, &format!("{n}.convf1"))?;
    let f = g.relu(&f);
    let f = conv(g, &e.convf2, &f, &format!("{n}.convf2"))?;
    let f = g.relu(&f);
    let cf = g.concat(&[&c, &f], 1);
    let out = conv(g, &e.conv, &cf, &format!("{n}.conv"))?;
    let out = g.relu(&out);
    Ok(g.concat(&[&out, flow], 1))
}

/// [`UpdateBlock::step`]: coarse, then mid, then fine, as `levels` (fine, mid, coarse) says.
fn step(
    g: &mut Graph,
    u: &UpdateBlock,
    net: &mut [String],
    bias: &[[String; 3]],
    motion_in: Option<(&str, &str)>,
    levels: [bool; 3],
) -> Result<(), OnnxError> {
    let [fine, mid, coarse] = levels;
    if coarse && let Some(m) = &u.gru32 {
        let x = vec![pool2x(g, &net[1])];
        net[2] = gru(g, m, &net[2], &bias[2], &x, "update_block.gru32")?;
    }
    if mid && let Some(m) = &u.gru16 {
        let mut x = vec![pool2x(g, &net[0])];
        if u.gru32.is_some() {
            x.push(interp(g, &net[2], &net[1]));
        }
        net[1] = gru(g, m, &net[1], &bias[1], &x, "update_block.gru16")?;
    }
    if fine && let Some((flow, corr)) = motion_in {
        let mut x = vec![motion(g, u, flow, corr)?];
        if u.gru16.is_some() {
            x.push(interp(g, &net[1], &net[0]));
        }
        net[0] = gru(g, &u.gru08, &net[0], &bias[0], &x, "update_block.gru08")?;
    }
    Ok(())
}

/// [`RaftStereo::refine`] in test mode.
fn refine(
    g: &mut Graph,
    net: &RaftStereo,
    f1: &str,
    f2: &str,
    mut hidden: Vec<String>,
    bias: &[[String; 3]],
    iters: usize,
) -> R {
    let cfg = &net.config;
    let u = &net.update_block;
    let levels = pyramid(g, f1, f2, cfg);
    // coords0: x of every coarse pixel, `[1, h, w]`.
    let w = g.sides(f1, 3, 4);
    let w = g.squeeze(&w, &[0]);
    let (zero, one) = (g.int(0), g.int(1));
    let xs = g.op("Range", &[&zero, &w, &one], vec![]);
    let xs = g.cast(&xs, Elem::F32);
    let lead = g.ints(&[1]);
    let hw = g.sides(f1, 2, 4);
    let shape = g.concat(&[&lead, &hw], 0);
    let coords0 = g.op("Expand", &[&xs, &shape], vec![]);
    let mut coords1 = coords0.clone();
    let n = cfg.n_gru_layers;
    let mut mask = String::new();
    for itr in 0..iters {
        let corr = lookup(g, &levels, &coords1, cfg.corr_radius);
        let dx = g.sub(&coords1, &coords0);
        let flow_x = g.unsqueeze(&dx, &[1]);
        let zeros = g.sub(&flow_x, &flow_x);
        let flow = g.concat(&[&flow_x, &zeros], 1);
        if cfg.slow_fast_gru {
            if n == 3 {
                step(g, u, &mut hidden, bias, None, [false, false, true])?;
            }
            if n >= 2 {
                step(g, u, &mut hidden, bias, None, [false, true, n == 3])?;
            }
        }
        step(
            g,
            u,
            &mut hidden,
            bias,
            Some((&flow, &corr)),
            [true, n >= 2, n == 3],
        )?;
        let h0 = hidden[0].clone();
        let d = conv(g, &u.flow_head.conv1, &h0, "update_block.flow_head.conv1")?;
        let d = g.relu(&d);
        let delta = conv(g, &u.flow_head.conv2, &d, "update_block.flow_head.conv2")?;
        let dx = g.slice(&delta, 1, 0, 1);
        let dx = g.squeeze(&dx, &[1]);
        coords1 = g.add(&coords1, &dx);
        if itr + 1 == iters {
            let m = conv(g, &u.mask.conv1, &h0, "update_block.mask.conv1")?;
            let m = g.relu(&m);
            let m = conv(g, &u.mask.conv2, &m, "update_block.mask.conv2")?;
            mask = g.mul_scalar(&m, 0.25);
        }
    }
    let dx = g.sub(&coords1, &coords0);
    let flow_x = g.unsqueeze(&dx, &[1]);
    let up = convex_upsample(g, &flow_x, &mask, cfg.factor());
    Ok(g.neg(&up))
}

/// [`crate::upsample::convex_upsample`]: `[1, 1, h, w]`, `[1, 9f², h, w]` → `[1, 1, fh, fw]`.
fn convex_upsample(g: &mut Graph, flow: &str, mask: &str, f: usize) -> String {
    let fi = f as i64;
    let hw = g.sides(mask, 2, 4);
    let lead = g.ints(&[1, 9, fi * fi]);
    let shape = g.concat(&[&lead, &hw], 0);
    let m = g.reshape(mask, &shape);
    let m = g.softmax(&m, 1);
    // unfold4d's 3×3 patches (zero padding) as a convolution with one-hot kernels: patch
    // k = 3·ki + kj.
    let mut onehot = vec![0f32; 81];
    for k in 0..9 {
        onehot[k * 9 + k] = 1.0;
    }
    let kernel = g.floats(&[9, 1, 3, 3], &onehot);
    let scaled = g.mul_scalar(flow, f as f32);
    let patches = g.op(
        "Conv",
        &[&scaled, &kernel],
        vec![
            Attr::Ints("kernel_shape", vec![3, 3]),
            Attr::Ints("pads", vec![1, 1, 1, 1]),
        ],
    );
    let lead = g.ints(&[1, 9, 1]);
    let shape = g.concat(&[&lead, &hw], 0);
    let patches = g.reshape(&patches, &shape);
    let prod = g.mul(&m, &patches);
    let up = g.reduce_sum(&prod, &[1], false); // [1, f², h, w]
    let lead = g.ints(&[1, fi, fi]);
    let shape = g.concat(&[&lead, &hw], 0);
    let up = g.reshape(&up, &shape);
    let up = g.transpose(&up, &[0, 3, 1, 4, 2]); // [1, h, f, w, f]
    let factor = g.ints(&[fi]);
    let full = g.mul(&hw, &factor);
    let lead = g.ints(&[1, 1]);
    let shape = g.concat(&[&lead, &full], 0);
    g.reshape(&up, &shape)
}
