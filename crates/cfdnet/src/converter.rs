//! The attentive feature converter: pixel-wise and channel-wise attention over the matching
//! features, in the paper's form or FFA-Net's (its cited template, anchors §2.3).

use crate::config::ConverterKind;
use crate::conv::Conv;
use crate::norm::{Init, conv};
use burn::prelude::*;
use burn::tensor::activation::{relu, sigmoid};
use burn::tensor::module::adaptive_avg_pool2d;

/// The paper's converter, F̃ = F + (F + Conv(F)) ⊗ PA ⊗ CA, with the attention maps taken one
/// after the other from the feature they rescale: PA = σ(Conv3×3) → `[B,1,H,W]`, then
/// CA = σ(Conv1×1(avgpool)) → `[B,C,1,1]`.
#[derive(Module, Debug)]
pub struct PaperConverter {
    pub(crate) conv: Conv,
    pub(crate) pa: Conv,
    pub(crate) ca: Conv,
}

/// FFA-Net's block: y = conv2(ReLU(conv1 F) + F), then CA and PA as 1×1 bottlenecks with
/// reduction r (CA first), and F̃ = F + y.
#[derive(Module, Debug)]
pub struct FfaConverter {
    pub(crate) conv1: Conv,
    pub(crate) conv2: Conv,
    pub(crate) ca1: Conv,
    pub(crate) ca2: Conv,
    pub(crate) pa1: Conv,
    pub(crate) pa2: Conv,
}

/// A converter of either form; a network without one holds `None` instead.
#[allow(clippy::large_enum_variant)]
#[derive(Module, Debug)]
pub enum Converter {
    /// [`ConverterKind::Paper`]: full-width convs, no bottleneck.
    Paper(PaperConverter),
    /// [`ConverterKind::Ffa`]: attention through 1×1 bottlenecks `C / converter_reduction`
    /// channels wide (at least 1).
    Ffa(FfaConverter),
}

impl Converter {
    /// `None` for [`ConverterKind::None`].
    pub fn new(kind: ConverterKind, c: usize, reduction: usize, device: &Device) -> Option<Self> {
        let d = Init::Default;
        match kind {
            ConverterKind::None => None,
            ConverterKind::Paper => Some(Converter::Paper(PaperConverter {
                conv: conv([c, c], 3, 1, d, device),
                pa: conv([c, 1], 3, 1, d, device),
                ca: conv([c, c], 1, 1, d, device),
            })),
            ConverterKind::Ffa => {
                let r = (c / reduction).max(1);
                Some(Converter::Ffa(FfaConverter {
                    conv1: conv([c, c], 3, 1, d, device),
                    conv2: conv([c, c], 3, 1, d, device),
                    ca1: conv([c, r], 1, 1, d, device),
                    ca2: conv([r, c], 1, 1, d, device),
                    pa1: conv([c, r], 1, 1, d, device),
                    pa2: conv([r, 1], 1, 1, d, device),
                }))
            }
        }
    }

    /// `[B, C, H, W] → [B, C, H, W]`
    pub fn forward(&self, f: Tensor<4>) -> Tensor<4> {
        match self {
            Converter::Paper(m) => {
                let y = f.clone() + m.conv.forward(f.clone());
                let y = y.clone() * sigmoid(m.pa.forward(y));
                let y = y.clone() * sigmoid(m.ca.forward(adaptive_avg_pool2d(y, [1, 1])));
                f + y
            }
            Converter::Ffa(m) => {
                let y = relu(m.conv1.forward(f.clone())) + f.clone();
                let y = m.conv2.forward(y);
                let ca = sigmoid(
                    m.ca2
                        .forward(relu(m.ca1.forward(adaptive_avg_pool2d(y.clone(), [1, 1])))),
                );
                let y = y * ca;
                let pa = sigmoid(m.pa2.forward(relu(m.pa1.forward(y.clone()))));
                f + y * pa
            }
        }
    }
}
