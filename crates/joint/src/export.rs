//! The joint networks as ONNX (`fogbench export --model sdnet:W`): SDNet's and SSMDNet's
//! forward passes box by box as in [`crate::encoder`], [`crate::decoder`], [`crate::blocks`]
//! and [`crate::airlight`], FoggyStereo's in `foggystereo::export`. Inputs `left`, `right`:
//! `[1, 3, H, W]` RGB in 0…1, H and W multiples of 64 (FoggyStereo: 32; `onnx:…,range=1,pad=64`
//! pads to that); outputs `disparity` `[1, 1, H, W]` (the finest scale's, in pixels),
//! `transmission` `[1, 1, H, W]` and `airlight` `[1, 1]`.

use crate::airlight::AirlightHead;
use crate::blocks::{ConvAct, Deconv, ResBlock};
use crate::config::{FOGGYSTEREO_MULTIPLE, SDNET_MULTIPLE};
use crate::decoder::{Decoder, Stage};
use crate::encoder::{Deep, DehazeEncoder, StereoEncoder};
use crate::error::JointError;
use crate::inference::JointMatcher;
use crate::model::JointNet;
use onnx::OnnxError;
use onnx::export::layers::{conv, ffa_block, norm, param};
use onnx::export::{Attr, Dim, Graph};
use std::path::Path;

type R = Result<String, OnnxError>;

fn bad(reason: String) -> OnnxError {
    OnnxError::Export { reason }
}

/// The ONNX model's bytes for `net`, its inputs `size` = (height, width) or dynamic.
pub fn to_onnx(net: &JointNet, size: Option<(usize, usize)>) -> Result<Vec<u8>, OnnxError> {
    let m = match net {
        JointNet::Foggystereo(_) => FOGGYSTEREO_MULTIPLE,
        _ => SDNET_MULTIPLE,
    };
    if let Some((h, w)) = size
        && (h == 0 || w == 0 || h % m != 0 || w % m != 0)
    {
        return Err(bad(format!(
            "height {h} and width {w} must be positive multiples of {m} (onnx:…,pad={m} pads pairs to that)"
        )));
    }
    let (hd, wd) = match size {
        Some((h, w)) => (Dim::Fixed(h), Dim::Fixed(w)),
        None => (Dim::Named("height".into()), Dim::Named("width".into())),
    };
    let dims = |c: usize| vec![Dim::Fixed(1), Dim::Fixed(c), hd.clone(), wd.clone()];
    let mut g = Graph::new();
    let left = g.input("left", &dims(3));
    let right = g.input("right", &dims(3));
    let (family, [d, t, a]) = match net {
        JointNet::Sdnet(n) => ("sdnet", sdnet(&mut g, n, &left, &right)?),
        JointNet::Ssmdnet(n) => ("ssmdnet", ssmdnet(&mut g, n, &left, &right)?),
        JointNet::Foggystereo(n) => (
            "foggystereo",
            crate::foggystereo::export::forward(&mut g, n, &left, &right)?,
        ),
    };
    g.output(&d, "disparity", &dims(1));
    g.output(&t, "transmission", &dims(1));
    g.output(&a, "airlight", &[Dim::Fixed(1), Dim::Fixed(1)]);
    Ok(g.finish(
        family,
        &[
            ("fogbench.family", family.to_string()),
            (
                "fogbench.input",
                format!("left, right: [1, 3, H, W], RGB 0-1, H and W multiples of {m}"),
            ),
            (
                "fogbench.output",
                "disparity, transmission: [1, 1, H, W]; airlight: [1, 1]".into(),
            ),
        ],
    ))
}

/// `path`'s joint network as ONNX bytes.
pub fn export_file(path: &Path, size: Option<(usize, usize)>) -> Result<Vec<u8>, JointError> {
    let m = JointMatcher::open("export", path, "cpu")?;
    to_onnx(&m.network, size).map_err(|source| JointError::Export {
        weights: path.to_path_buf(),
        source,
    })
}

/// LeakyReLU with the joint networks' slope, 0.1.
pub(crate) fn leaky(g: &mut Graph, x: &str) -> String {
    g.op("LeakyRelu", &[x], vec![Attr::Float("alpha", 0.1)])
}

fn conv_act(g: &mut Graph, c: &ConvAct, x: &str, name: &str) -> R {
    let y = conv(g, &c.conv, x, &format!("{name}.conv"))?;
    Ok(leaky(g, &y))
}

pub(crate) fn res_block(g: &mut Graph, b: &ResBlock, x: &str, name: &str) -> R {
    let y = conv(g, &b.conv1, x, &format!("{name}.conv1"))?;
    let y = norm(g, &b.norm1, &y, &format!("{name}.norm1"))?;
    let y = g.relu(&y);
    let y = conv(g, &b.conv2, &y, &format!("{name}.conv2"))?;
    let y = norm(g, &b.norm2, &y, &format!("{name}.norm2"))?;
    let s = conv(g, &b.shortcut, x, &format!("{name}.shortcut"))?;
    let sum = g.add(&y, &s);
    Ok(g.relu(&sum))
}

fn deconv(g: &mut Graph, d: &Deconv, x: &str, name: &str) -> R {
    let c = &d.conv;
    let w = param(g, &c.weight, &format!("{name}.weight"))?;
    let mut inputs = vec![x.to_string(), w];
    if let Some(b) = &c.bias {
        inputs.push(param(g, b, &format!("{name}.bias"))?);
    }
    let refs: Vec<&str> = inputs.iter().map(String::as_str).collect();
    let i = |v: [usize; 2]| v.iter().map(|&x| x as i64).collect::<Vec<_>>();
    let [ph, pw] = c.padding;
    let y = g.op(
        "ConvTranspose",
        &refs,
        vec![
            Attr::Ints("kernel_shape", i(c.kernel_size)),
            Attr::Ints("strides", i(c.stride)),
            Attr::Ints("dilations", i(c.dilation)),
            Attr::Ints("pads", vec![ph as i64, pw as i64, ph as i64, pw as i64]),
            Attr::Ints("output_padding", i(c.padding_out)),
            Attr::Int("group", c.groups as i64),
        ],
    );
    Ok(leaky(g, &y))
}

/// Bilinear ×2 without aligned corners ([`crate::blocks::upsample2`]).
fn upsample2(g: &mut Graph, x: &str) -> String {
    let scales = g.floats(&[4], &[1.0, 1.0, 2.0, 2.0]);
    g.op(
        "Resize",
        &[x, "", &scales],
        vec![
            Attr::Str("mode", "linear"),
            Attr::Str("coordinate_transformation_mode", "half_pixel"),
        ],
    )
}

/// The three encoder scales (1/2, 1/4, 1/8) of a trunk.
fn trunk(
    g: &mut Graph,
    t: &crate::encoder::Trunk,
    x: &str,
    name: &str,
) -> Result<[String; 3], OnnxError> {
    let s2 = conv_act(g, &t.conv1, x, &format!("{name}.conv1"))?;
    let s4 = res_block(g, &t.res2, &s2, &format!("{name}.res2"))?;
    let s8 = res_block(g, &t.res3, &s4, &format!("{name}.res3"))?;
    Ok([s2, s4, s8])
}

/// [`crate::correlation::correlation`]: `candidates` planes, plane d the channel mean of
/// left·right shifted right by d (zeros entering at the left).
fn correlation(g: &mut Graph, l: &str, r: &str, candidates: usize) -> String {
    let pad = candidates as i64 - 1;
    let padded = g.pad_axis(r, 4, 3, pad, 0);
    let mut planes = Vec::new();
    for d in 0..candidates as i64 {
        // Columns pad − d … (its width) − d of the padded view: the right view's width.
        let end = if d == 0 { i64::MAX } else { -d };
        let shifted = g.slice(&padded, 3, pad - d, end);
        let prod = g.mul(l, &shifted);
        planes.push(g.reduce_mean(&prod, &[1], true));
    }
    let refs: Vec<&str> = planes.iter().map(String::as_str).collect();
    g.concat(&refs, 1)
}

/// The stereo encoder's (1/2, 1/4, 1/8) features of the left view.
fn stereo_encoder(
    g: &mut Graph,
    e: &StereoEncoder,
    l: &str,
    r: &str,
) -> Result<[String; 3], OnnxError> {
    // Each view on its own (burn batches them; the norms treat samples apart at inference).
    let [s2, s4, l8] = trunk(g, &e.trunk, l, "stereo.trunk")?;
    let [_, _, r8] = trunk(g, &e.trunk, r, "stereo.trunk")?;
    let corr = correlation(g, &l8, &r8, e.candidates);
    let red = conv_act(g, &e.redirect, &l8, "stereo.redirect")?;
    let x8 = g.concat(&[&red, &corr], 1);
    let s8 = res_block(g, &e.res3_1, &x8, "stereo.res3_1")?;
    Ok([s2, s4, s8])
}

fn dehaze_encoder(g: &mut Graph, e: &DehazeEncoder, l: &str) -> Result<[String; 3], OnnxError> {
    let [s2, s4, s8] = trunk(g, &e.trunk, l, "dehaze.trunk")?;
    let s8 = res_block(g, &e.res3_1, &s8, "dehaze.res3_1")?;
    Ok([s2, s4, s8])
}

/// (1/16, 1/32, 1/64).
fn deep(g: &mut Graph, d: &Deep, x: &str, name: &str) -> Result<[String; 3], OnnxError> {
    let s16 = res_block(g, &d.res4, x, &format!("{name}.res4"))?;
    let s16 = res_block(g, &d.res4_1, &s16, &format!("{name}.res4_1"))?;
    let s32 = res_block(g, &d.res5, &s16, &format!("{name}.res5"))?;
    let s32 = res_block(g, &d.res5_1, &s32, &format!("{name}.res5_1"))?;
    let s64 = res_block(g, &d.res6, &s32, &format!("{name}.res6"))?;
    let s64 = res_block(g, &d.res6_1, &s64, &format!("{name}.res6_1"))?;
    Ok([s16, s32, s64])
}

fn stage(g: &mut Graph, s: &Stage, x: &str, skips: &[String], name: &str) -> R {
    let up = deconv(g, &s.up, x, &format!("{name}.up"))?;
    let mut parts: Vec<&str> = vec![&up];
    parts.extend(skips.iter().map(String::as_str));
    let cat = g.concat(&parts, 1);
    conv_act(g, &s.iconv, &cat, &format!("{name}.iconv"))
}

/// [`Decoder::forward`]: the finest output (disparity after its ReLU, or transmission after
/// its sigmoid).
fn decoder(
    g: &mut Graph,
    dec: &Decoder,
    x: &str,
    shallow: &[String; 3],
    deep: Option<&[String; 3]>,
    name: &str,
) -> R {
    let mut skips: Vec<Option<String>> = vec![];
    if let Some([s16, s32, _]) = deep {
        skips.push(Some(s32.clone()));
        skips.push(Some(s16.clone()));
    }
    let [s2, s4, s8] = shallow;
    skips.extend([Some(s8.clone()), Some(s4.clone()), Some(s2.clone()), None]);
    let transmission = dec.heads.len() == 1;
    let first_pred = dec.stages.len() - 4;
    let mut x = x.to_string();
    let mut last: Option<String> = None;
    for (i, (st, skip)) in dec.stages.iter().zip(skips).enumerate() {
        let mut inputs: Vec<String> = skip.into_iter().collect();
        if let Some(p) = last.as_ref().filter(|_| !transmission) {
            let up = upsample2(g, p);
            inputs.push(g.mul_scalar(&up, 2.0));
        }
        x = stage(g, st, &x, &inputs, &format!("{name}.stages.{i}"))?;
        if !transmission && i >= first_pred {
            let k = i - first_pred;
            let p = conv(g, &dec.heads[k], &x, &format!("{name}.heads.{k}"))?;
            last = Some(g.relu(&p));
        }
    }
    if transmission {
        let t = conv(g, &dec.heads[0], &x, &format!("{name}.heads.0"))?;
        Ok(g.sigmoid(&t))
    } else {
        last.ok_or_else(|| bad("a disparity decoder without heads".into()))
    }
}

fn airlight(g: &mut Graph, a: &AirlightHead, x: &str) -> R {
    let mut x = x.to_string();
    for (i, (c, n)) in a.convs.iter().zip(&a.norms).enumerate() {
        let y = conv(g, c, &x, &format!("airlight.convs.{i}"))?;
        let y = norm(g, n, &y, &format!("airlight.norms.{i}"))?;
        x = g.relu(&y);
    }
    let pooled = g.reduce_mean(&x, &[3], false);
    let pooled = g.reduce_mean(&pooled, &[2], false); // [1, C]
    let w = param(g, &a.fc.weight, "airlight.fc.weight")?; // [C, 1]
    let y = g.matmul(&pooled, &w);
    let y = match &a.fc.bias {
        Some(b) => {
            let b = param(g, b, "airlight.fc.bias")?;
            g.add(&y, &b)
        }
        None => y,
    };
    Ok(g.sigmoid(&y))
}

fn sdnet(
    g: &mut Graph,
    n: &crate::sdnet::SdNet,
    l: &str,
    r: &str,
) -> Result<[String; 3], OnnxError> {
    let s = stereo_encoder(g, &n.stereo, l, r)?;
    let sd = deep(g, &n.stereo_deep, &s[2], "stereo_deep")?;
    let d = dehaze_encoder(g, &n.dehaze, l)?;
    let dd = deep(g, &n.dehaze_deep, &d[2], "dehaze_deep")?;
    let bottom = g.concat(&[&sd[2], &dd[2]], 1);
    let disp = decoder(g, &n.disparity, &bottom, &s, Some(&sd), "disparity")?;
    let t = decoder(g, &n.transmission, &bottom, &d, Some(&dd), "transmission")?;
    let a = airlight(g, &n.airlight, l)?;
    Ok([disp, t, a])
}

fn ssmdnet(
    g: &mut Graph,
    n: &crate::ssmdnet::SsmdNet,
    l: &str,
    r: &str,
) -> Result<[String; 3], OnnxError> {
    let s = stereo_encoder(g, &n.stereo, l, r)?;
    let d = dehaze_encoder(g, &n.dehaze, l)?;
    let fs = ffa_block(g, &n.fusion, &s[2], "fusion")?;
    let fd = ffa_block(g, &n.fusion, &d[2], "fusion")?;
    let fused = g.add(&fs, &fd);
    let [s16, s32, s64] = deep(g, &n.unet.down, &fused, "unet.down")?;
    let x = stage(g, &n.unet.up32, &s64, &[s32], "unet.up32")?;
    let x = stage(g, &n.unet.up16, &x, &[s16], "unet.up16")?;
    let disp = decoder(g, &n.disparity, &x, &s, None, "disparity")?;
    let t = decoder(g, &n.transmission, &x, &d, None, "transmission")?;
    let a = airlight(g, &n.airlight, l)?;
    Ok([disp, t, a])
}
