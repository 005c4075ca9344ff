//! AOD-Net and FFA-Net as ONNX (`fogbench export --model ffa:W`): [`DehazeNet::forward`]
//! operator by operator, box by box as in [`crate::aod`] and [`crate::ffa`], then the clamp to
//! 0…1 that [`crate::inference::Dehazer::dehaze`] applies. Input `hazy`: `[1, 3, H, W]` RGB in
//! 0…1, any size (both networks are fully convolutional); output `dehazed`: the same shape.

use crate::aod::AodNet;
use crate::config::{FFA_MEAN, FFA_STD};
use crate::error::DehazeError;
use crate::ffa::FfaNet;
use crate::inference::Dehazer;
use crate::model::DehazeNet;
use onnx::OnnxError;
use onnx::export::layers::{channel_attention_weights, conv, ffa_block, pixel_attention};
use onnx::export::{Dim, Graph};
use std::path::Path;

type R = Result<String, OnnxError>;

/// The ONNX model's bytes for `net`, its inputs `size` = (height, width) or dynamic.
pub fn to_onnx(net: &DehazeNet, size: Option<(usize, usize)>) -> Result<Vec<u8>, OnnxError> {
    let dims = match size {
        Some((h, w)) if h > 0 && w > 0 => [1, 3, h, w].map(Dim::Fixed).to_vec(),
        Some((h, w)) => {
            return Err(OnnxError::Export {
                reason: format!("height {h} and width {w} must be positive"),
            });
        }
        None => vec![
            Dim::Fixed(1),
            Dim::Fixed(3),
            Dim::Named("height".into()),
            Dim::Named("width".into()),
        ],
    };
    let mut g = Graph::new();
    let hazy = g.input("hazy", &dims);
    let (family, y) = match net {
        DehazeNet::Aod(a) => ("aod-net", aod(&mut g, a, &hazy)?),
        DehazeNet::Ffa(f) => ("ffa-net", ffa(&mut g, f, &hazy)?),
    };
    let (lo, hi) = (g.scalar(0.0), g.scalar(1.0));
    let clamped = g.op("Clip", &[&y, &lo, &hi], vec![]);
    g.output(&clamped, "dehazed", &dims);
    Ok(g.finish(
        family,
        &[
            ("fogbench.family", family.to_string()),
            ("fogbench.input", "hazy: [1, 3, H, W], RGB 0-1".into()),
            ("fogbench.output", "dehazed: [1, 3, H, W], RGB 0-1".into()),
        ],
    ))
}

/// `path`'s dehazer (a `.cfd` of `network`, `aod-net` or `ffa-net`, or FFA-Net's official
/// weights) as ONNX bytes.
pub fn export_file(
    path: &Path,
    network: &str,
    size: Option<(usize, usize)>,
) -> Result<Vec<u8>, DehazeError> {
    let d = Dehazer::open_as(path, "cpu", network)?;
    to_onnx(&d.network, size).map_err(|source| DehazeError::Export {
        weights: path.to_path_buf(),
        source,
    })
}

/// [`AodNet::forward`]: K from the five convolutions, then `ReLU(K·I − K + 1)`.
fn aod(g: &mut Graph, a: &AodNet, x: &str) -> R {
    let c = |g: &mut Graph, m, input: &str, name: &str| {
        let y = conv(g, m, input, name)?;
        Ok::<_, OnnxError>(g.relu(&y))
    };
    let x1 = c(g, &a.conv1, x, "conv1")?;
    let x2 = c(g, &a.conv2, &x1, "conv2")?;
    let cat = g.concat(&[&x1, &x2], 1);
    let x3 = c(g, &a.conv3, &cat, "conv3")?;
    let cat = g.concat(&[&x2, &x3], 1);
    let x4 = c(g, &a.conv4, &cat, "conv4")?;
    let cat = g.concat(&[&x1, &x2, &x3, &x4], 1);
    let k = c(g, &a.conv5, &cat, "conv5")?;
    let kx = g.mul(&k, x);
    let y = g.sub(&kx, &k);
    let one = g.scalar(1.0);
    let y = g.add(&y, &one);
    Ok(g.relu(&y))
}

/// [`FfaNet::forward`]: the optional input normalisation, head, groups, fusion, pixel
/// attention, tail and the global residual.
fn ffa(g: &mut Graph, f: &FfaNet, x: &str) -> R {
    let x1 = if f.normalize_input {
        let mean = g.floats(&[1, 3, 1, 1], &FFA_MEAN);
        let std = g.floats(&[1, 3, 1, 1], &FFA_STD);
        let centred = g.sub(x, &mean);
        g.op("Div", &[&centred, &std], vec![])
    } else {
        x.to_string()
    };
    let mut h = conv(g, &f.pre, &x1, "pre")?;
    let mut outs = Vec::new();
    for (i, group) in f.groups.iter().enumerate() {
        let input = h.clone();
        for (j, b) in group.blocks.iter().enumerate() {
            h = ffa_block(g, b, &h, &format!("groups.{i}.blocks.{j}"))?;
        }
        let t = conv(g, &group.tail, &h, &format!("groups.{i}.tail"))?;
        h = g.add(&t, &input);
        outs.push(h.clone());
    }
    let refs: Vec<&str> = outs.iter().map(String::as_str).collect();
    let cat = g.concat(&refs, 1);
    let w = channel_attention_weights(g, &f.fusion, &cat, "fusion")?;
    let d = f.dim as i64;
    let mut fused = String::new();
    for (i, o) in outs.iter().enumerate() {
        let wi = g.slice(&w, 1, i as i64 * d, (i as i64 + 1) * d);
        let t = g.mul(&wi, o);
        fused = if fused.is_empty() {
            t
        } else {
            g.add(&fused, &t)
        };
    }
    let out = pixel_attention(g, &f.palayer, &fused, "palayer")?;
    let y = conv(g, &f.post1, &out, "post1")?;
    let y = conv(g, &f.post2, &y, "post2")?;
    Ok(g.add(&y, &x1))
}
