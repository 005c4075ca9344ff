//! netcore's layers as ONNX operators: a [`Conv`] is one `Conv`, a [`Norm`] the operator
//! that computes the same (batch norm from its running statistics, as inference uses them),
//! and the attention layers FFA-Net's blocks and CFDNet's converter share.

use super::graph::{Attr, Graph};
use crate::error::OnnxError;
use burn::module::Param;
use burn::prelude::*;
use netcore::attention::{ChannelAttention, FfaBlock, PixelAttention};
use netcore::conv::Conv;
use netcore::norm::Norm;

/// A tensor's values as f32, or an export error naming the weight.
pub fn values<const D: usize>(t: Tensor<D>, name: &str) -> Result<Vec<f32>, OnnxError> {
    t.into_data()
        .convert::<f32>()
        .try_to_vec::<f32>()
        .map_err(|e| OnnxError::Export {
            reason: format!("weight {name}: {e:?}"),
        })
}

/// A parameter stored as the initializer `name`.
pub fn param<const D: usize>(
    g: &mut Graph,
    p: &Param<Tensor<D>>,
    name: &str,
) -> Result<String, OnnxError> {
    let t = p.val();
    let dims = t.dims();
    Ok(g.weight(name, &dims, &values(t, name)?))
}

/// `conv(x)` with the weights stored under `name.weight`, `name.bias`.
pub fn conv(g: &mut Graph, c: &Conv, x: &str, name: &str) -> Result<String, OnnxError> {
    let w = param(g, &c.weight, &format!("{name}.weight"))?;
    let b = match &c.bias {
        Some(b) => param(g, b, &format!("{name}.bias"))?,
        None => String::new(),
    };
    let [_, _, kh, kw] = c.weight.val().dims();
    let (s, p) = (c.stride as i64, c.padding as i64);
    let mut inputs = vec![x, w.as_str()];
    if !b.is_empty() {
        inputs.push(b.as_str());
    }
    Ok(g.op(
        "Conv",
        &inputs,
        vec![
            Attr::Ints("kernel_shape", vec![kh as i64, kw as i64]),
            Attr::Ints("strides", vec![s, s]),
            Attr::Ints("pads", vec![p, p, p, p]),
        ],
    ))
}

/// `norm(x)` for `x: [N, C, H, W]`; the norm's parameters under `name.*`.
pub fn norm(g: &mut Graph, n: &Norm, x: &str, name: &str) -> Result<String, OnnxError> {
    Ok(match n {
        Norm::None(_) => x.to_string(),
        Norm::Batch(b) => {
            let scale = param(g, &b.gamma, &format!("{name}.weight"))?;
            let bias = param(g, &b.beta, &format!("{name}.bias"))?;
            let rm = b.running_mean.value();
            let rv = b.running_var.value();
            let c = rm.dims()[0];
            let mean_name = format!("{name}.running_mean");
            let var_name = format!("{name}.running_var");
            let mean = g.weight(&mean_name, &[c], &values(rm, &mean_name)?);
            let var = g.weight(&var_name, &[c], &values(rv, &var_name)?);
            g.op(
                "BatchNormalization",
                &[x, &scale, &bias, &mean, &var],
                vec![Attr::Float("epsilon", b.epsilon as f32)],
            )
        }
        Norm::Instance(i) => {
            let c = i.num_channels;
            let (scale, bias) = affine(g, i.gamma.as_ref(), i.beta.as_ref(), c, name)?;
            g.op(
                "InstanceNormalization",
                &[x, &scale, &bias],
                vec![Attr::Float("epsilon", i.epsilon as f32)],
            )
        }
        Norm::Group(gn) => {
            // Instance norm over [N, G, C/G·H·W], then the per-channel affine: the form every
            // runtime has (GroupNormalization's scale changed meaning between opsets).
            let groups = gn.num_groups;
            let shape = g.op("Shape", &[x], vec![]);
            let flat_shape = g.ints(&[0, groups as i64, -1]);
            let flat = g.reshape(x, &flat_shape);
            let ones = g.floats(&[groups], &vec![1.0; groups]);
            let zeros = g.floats(&[groups], &vec![0.0; groups]);
            let normed = g.op(
                "InstanceNormalization",
                &[&flat, &ones, &zeros],
                vec![Attr::Float("epsilon", gn.epsilon as f32)],
            );
            let y = g.reshape(&normed, &shape);
            match (&gn.gamma, &gn.beta) {
                (Some(gamma), Some(beta)) if gn.affine => {
                    let c = gn.num_channels;
                    let s = values(gamma.val(), name)?;
                    let b = values(beta.val(), name)?;
                    let s = g.weight(&format!("{name}.weight"), &[c, 1, 1], &s);
                    let b = g.weight(&format!("{name}.bias"), &[c, 1, 1], &b);
                    let y = g.mul(&y, &s);
                    g.add(&y, &b)
                }
                _ => y,
            }
        }
    })
}

/// An instance norm's scale and bias: its own, or ones and zeros without affine parameters.
fn affine(
    g: &mut Graph,
    gamma: Option<&Param<Tensor<1>>>,
    beta: Option<&Param<Tensor<1>>>,
    c: usize,
    name: &str,
) -> Result<(String, String), OnnxError> {
    Ok(match (gamma, beta) {
        (Some(s), Some(b)) => (
            param(g, s, &format!("{name}.weight"))?,
            param(g, b, &format!("{name}.bias"))?,
        ),
        _ => (g.floats(&[c], &vec![1.0; c]), g.floats(&[c], &vec![0.0; c])),
    })
}

/// [`ChannelAttention::weights`]: `σ(up(ReLU(down(mean over W, then H))))`, `[N, C, 1, 1]`.
pub fn channel_attention_weights(
    g: &mut Graph,
    a: &ChannelAttention,
    x: &str,
    name: &str,
) -> Result<String, OnnxError> {
    // Over W, then H, as `ChannelAttention::weights` averages.
    let pooled = g.reduce_mean(x, &[3], true);
    let pooled = g.reduce_mean(&pooled, &[2], true);
    let y = conv(g, &a.down, &pooled, &format!("{name}.down"))?;
    let y = g.relu(&y);
    let y = conv(g, &a.up, &y, &format!("{name}.up"))?;
    Ok(g.sigmoid(&y))
}

/// [`PixelAttention::forward`]: `x · σ(up(ReLU(down x)))`.
pub fn pixel_attention(
    g: &mut Graph,
    a: &PixelAttention,
    x: &str,
    name: &str,
) -> Result<String, OnnxError> {
    let y = conv(g, &a.down, x, &format!("{name}.down"))?;
    let y = g.relu(&y);
    let y = conv(g, &a.up, &y, &format!("{name}.up"))?;
    let w = g.sigmoid(&y);
    Ok(g.mul(x, &w))
}

/// [`FfaBlock::forward`]: `x + PA(CA(conv2(x + ReLU(conv1 x))))`.
pub fn ffa_block(g: &mut Graph, b: &FfaBlock, x: &str, name: &str) -> Result<String, OnnxError> {
    let y = conv(g, &b.conv1, x, &format!("{name}.conv1"))?;
    let y = g.relu(&y);
    let y = g.add(&y, x);
    let y = conv(g, &b.conv2, &y, &format!("{name}.conv2"))?;
    let w = channel_attention_weights(g, &b.calayer, &y, &format!("{name}.calayer"))?;
    let y = g.mul(&y, &w);
    let y = pixel_attention(g, &b.palayer, &y, &format!("{name}.palayer"))?;
    Ok(g.add(&y, x))
}
