//! burn's side of the `kernels` crate's Winograd 3×3 convolution: a backend extension with a
//! forward pass on burn-flex tensors and, on `Autodiff<Flex>`, a hand-written backward pass
//! whose two gradients come from the same kernels (`kernels::winograd::conv3x3_input_grad`
//! and `conv3x3_weight_grad`). The bias is added by burn's own ops in training, so its
//! gradient is burn's.
//!
//! Only burn-flex is listed: [`conv3x3`] must only be called on flex tensors (autodiff or
//! not), which `conv::Conv` checks.

use burn::backend::autodiff::checkpoint::base::Checkpointer;
use burn::backend::autodiff::checkpoint::strategy::CheckpointStrategy;
use burn::backend::autodiff::grads::Gradients;
use burn::backend::autodiff::ops::{Backward, Ops, OpsKind};
use burn::backend::flex::FlexTensor;
use burn::backend::ops::FloatTensorOps;
use burn::backend::tensor::FloatTensor;
use burn::backend::{Autodiff, Dispatch, Flex, backend_extension};
use burn::prelude::*;
use burn::tensor::{Shape, TensorData};
use kernels::Nchw;
use kernels::winograd::{self, Tile};
use std::borrow::Cow;

#[backend_extension(Flex, Autodiff)]
pub(crate) trait WinogradBackend: burn::backend::Backend {
    /// `conv2d(x, weight)` with 3×3 weights, stride 1, zero padding 1, in f32.
    fn winograd_conv3x3(
        x: FloatTensor<Self>,
        weight: FloatTensor<Self>,
        tile: Tile,
    ) -> FloatTensor<Self>;
    /// The same with a bias (a separate op: the macro takes no optional tensors).
    fn winograd_conv3x3_bias(
        x: FloatTensor<Self>,
        weight: FloatTensor<Self>,
        bias: FloatTensor<Self>,
        tile: Tile,
    ) -> FloatTensor<Self>;
}

/// `[B, Cin, H, W] → [B, Cout, H, W]`: the 3×3 stride-1 padding-1 convolution by Winograd's
/// minimal filtering, differentiable on `Autodiff<Flex>`.
///
/// # Panics
/// On a tensor of another backend than burn-flex, or not in f32.
pub fn conv3x3(x: Tensor<4>, weight: Tensor<4>, bias: Option<Tensor<1>>, tile: Tile) -> Tensor<4> {
    let (x, weight) = (x.into_dispatch(), weight.into_dispatch());
    Tensor::from_dispatch(match bias {
        Some(b) => {
            <Dispatch as WinogradBackend>::winograd_conv3x3_bias(x, weight, b.into_dispatch(), tile)
        }
        None => <Dispatch as WinogradBackend>::winograd_conv3x3(x, weight, tile),
    })
}

/// A flex tensor's values in row-major order, copied only where its layout is not.
fn values(t: &FlexTensor) -> Cow<'_, [f32]> {
    match t.as_slice::<f32>() {
        Some(s) => Cow::Borrowed(s),
        None => Cow::Owned(
            t.to_contiguous()
                .as_slice::<f32>()
                .expect("an f32 tensor (checked by conv::Conv)")
                .to_vec(),
        ),
    }
}

fn nchw(t: &FlexTensor) -> Nchw {
    let [batch, channels, height, width] = t.layout().shape().dims();
    Nchw {
        batch,
        channels,
        height,
        width,
    }
}

fn flex(values: Vec<f32>, shape: [usize; 4]) -> FlexTensor {
    FlexTensor::from_data(TensorData::new(values, shape))
}

fn forward(
    x: &FlexTensor,
    weight: &FlexTensor,
    bias: Option<&FlexTensor>,
    tile: Tile,
) -> FlexTensor {
    let shape = nchw(x);
    let [o, c, _, _] = weight.layout().shape().dims();
    let bias = bias.map(values);
    let filter = winograd::Filter::new(tile, &values(weight), o, c, bias.as_deref());
    let y = winograd::conv3x3(&values(x), shape, &filter);
    flex(y, [shape.batch, o, shape.height, shape.width])
}

impl WinogradBackend for Flex {
    fn winograd_conv3x3(x: FlexTensor, weight: FlexTensor, tile: Tile) -> FlexTensor {
        forward(&x, &weight, None, tile)
    }

    fn winograd_conv3x3_bias(
        x: FlexTensor,
        weight: FlexTensor,
        bias: FlexTensor,
        tile: Tile,
    ) -> FlexTensor {
        forward(&x, &weight, Some(&bias), tile)
    }
}

/// The backward pass: both gradients by the kernels, from the saved input and weights.
#[derive(Debug)]
struct Conv3x3Backward;

impl Backward<Flex, 2> for Conv3x3Backward {
    type State = (FlexTensor, FlexTensor, Tile);

    fn backward(self, ops: Ops<Self::State, 2>, grads: &mut Gradients, _: &mut Checkpointer) {
        let [node_x, node_w] = ops.parents;
        let dy = grads.consume::<Flex>(&ops.node);
        let (x, weight, tile) = ops.state;
        let shape = nchw(&x);
        let [o, c, _, _] = weight.layout().shape().dims();
        let dy_shape = Nchw {
            channels: o,
            ..shape
        };
        let dy = values(&dy);
        if let Some(node) = node_x {
            let dx = winograd::conv3x3_input_grad(tile, &dy, dy_shape, &values(&weight), c);
            let dims = [shape.batch, c, shape.height, shape.width];
            grads.register::<Flex>(node.id, flex(dx, dims));
        }
        if let Some(node) = node_w {
            let dw = winograd::conv3x3_weight_grad(tile, &values(&x), shape, &dy, o);
            grads.register::<Flex>(node.id, flex(dw, [o, c, 3, 3]));
        }
    }
}

impl<C: CheckpointStrategy> WinogradBackend for Autodiff<Flex, C> {
    fn winograd_conv3x3(
        x: FloatTensor<Self>,
        weight: FloatTensor<Self>,
        tile: Tile,
    ) -> FloatTensor<Self> {
        match Conv3x3Backward
            .prepare::<C>([x.node(), weight.node()])
            .compute_bound()
            .stateful()
        {
            OpsKind::Tracked(prep) => {
                let (xp, wp) = (x.primitive().clone(), weight.primitive().clone());
                let y = forward(&xp, &wp, None, tile);
                prep.finish((xp, wp, tile), y)
            }
            OpsKind::UnTracked(prep) => {
                prep.finish(forward(x.primitive(), weight.primitive(), None, tile))
            }
        }
    }

    /// The bias by burn's tracked ops, so its gradient is burn's.
    fn winograd_conv3x3_bias(
        x: FloatTensor<Self>,
        weight: FloatTensor<Self>,
        bias: FloatTensor<Self>,
        tile: Tile,
    ) -> FloatTensor<Self> {
        let o = bias.primitive().layout().shape().num_elements();
        let y = Self::winograd_conv3x3(x, weight, tile);
        Self::float_add(y, Self::float_reshape(bias, Shape::new([1, o, 1, 1])))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::Distribution;
    use burn::tensor::module::conv2d;
    use burn::tensor::ops::ConvOptions;

    fn max_diff(a: Tensor<4>, b: Tensor<4>) -> f32 {
        (a - b).abs().max().into_scalar()
    }

    /// Forward, input gradient, weight and bias gradients against burn's conv2d on the same
    /// autodiff graph (a loss that weights every output differently).
    #[test]
    fn gradients_equal_burns_convolution() {
        let dev = Device::flex().autodiff();
        dev.seed(5);
        for (cin, cout, h, w, tile) in [
            (16, 24, 9, 11, Tile::F2),
            (20, 16, 6, 13, Tile::F4),
            (3, 5, 4, 4, Tile::F2),
        ] {
            let x: Tensor<4> = Tensor::random([2, cin, h, w], Distribution::Normal(0., 1.), &dev);
            let wt: Tensor<4> =
                Tensor::random([cout, cin, 3, 3], Distribution::Normal(0., 0.2), &dev);
            let b: Tensor<1> = Tensor::random([cout], Distribution::Normal(0., 1.), &dev);
            let probe: Tensor<4> =
                Tensor::random([2, cout, h, w], Distribution::Normal(0., 1.), &dev);
            let run = |ours: bool| {
                let (x, wt, b) = (
                    x.clone().require_grad(),
                    wt.clone().require_grad(),
                    b.clone().require_grad(),
                );
                let y = if ours {
                    conv3x3(x.clone(), wt.clone(), Some(b.clone()), tile)
                } else {
                    let opts = ConvOptions::new([1, 1], [1, 1], [1, 1], 1);
                    conv2d(x.clone(), wt.clone(), Some(b.clone()), opts)
                };
                let grads = (y.clone() * probe.clone()).sum().backward();
                let g4 = |t: &Tensor<4>| t.grad(&grads).expect("a gradient");
                let gb = b.grad(&grads).expect("a bias gradient");
                (y.inner(), g4(&x), g4(&wt), gb)
            };
            let (y0, dx0, dw0, db0) = run(false);
            let (y1, dx1, dw1, db1) = run(true);
            let tol = if tile == Tile::F2 { 2e-5 } else { 2e-4 };
            assert!(max_diff(y0, y1) < tol, "{cin}→{cout} forward");
            assert!(max_diff(dx0, dx1) < tol, "{cin}→{cout} input gradient");
            let dw_scale: f32 = dw0.clone().abs().max().into_scalar();
            assert!(
                max_diff(dw0, dw1) < tol * dw_scale,
                "{cin}→{cout} weight gradient"
            );
            let db: f32 = (db0 - db1).abs().max().into_scalar();
            assert!(db < 1e-3, "{cin}→{cout} bias gradient {db}");
        }
    }
}
