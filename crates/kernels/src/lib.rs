//! CPU kernels for the convolutions fogbench's networks spend their time in, on plain `f32`
//! slices in NCHW order: the 3×3 stride-1 convolution by Winograd's minimal filtering,
//! F(2×2, 3×3) and F(4×4, 3×3), and its two gradients for training ([`winograd`]), and a plain
//! direct convolution and its gradients from their definitions, which they are tested against
//! ([`reference`](mod@reference)). Results depend only on the inputs and shapes, never on the
//! thread count.
//!
//! It is not a tensor library and knows nothing of burn or autodiff: `netcore::conv` decides
//! when a network's convolution runs here (inference and training on burn's CPU backend) and
//! `netcore::winograd` moves tensors to and from these slices and wires the gradients into
//! burn's autodiff.

#![warn(missing_docs)]

pub mod reference;
pub mod winograd;

/// An NCHW activation's dimensions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Nchw {
    /// Images in the batch (N).
    pub batch: usize,
    /// Channels per image (C).
    pub channels: usize,
    /// Rows, in pixels (H).
    pub height: usize,
    /// Columns, in pixels (W).
    pub width: usize,
}

impl Nchw {
    /// Values in the tensor: N·C·H·W.
    pub(crate) fn len(&self) -> usize {
        self.batch * self.channels * self.height * self.width
    }

    /// Whether any dimension is zero.
    pub(crate) fn is_empty(&self) -> bool {
        self.len() == 0
    }
}
