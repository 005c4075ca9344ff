//! Convex upsampling (RAFT-Stereo's `upsample_flow`): each full-resolution pixel is a softmax-
//! weighted combination of the 3×3 coarse neighbourhood of its cell, the flow scaled by the
//! factor. Written at rank ≤ 5 so every backend runs it.

use burn::prelude::*;
use burn::tensor::activation::softmax;
use burn::tensor::module::unfold4d;
use burn::tensor::ops::UnfoldOptions;

/// `flow: [B, 1, h, w]` (the x component), `mask: [B, 9·f², h, w]` → `[B, 1, f·h, f·w]`.
pub fn convex_upsample(flow: Tensor<4>, mask: Tensor<4>, factor: usize) -> Tensor<4> {
    let [b, _, h, w] = flow.dims();
    let f = factor;
    // Mask channel k·f² + i·f + j: neighbour k, sub-row i, sub-column j.
    let mask = softmax(mask.reshape([b, 9, f * f, h, w]), 1);
    let patches = unfold4d(
        flow.mul_scalar(f as f64),
        [3, 3],
        UnfoldOptions::new([1, 1], [1, 1], [1, 1]),
    ) // [B, 9, h·w]
    .reshape([b, 9, 1, h, w]);
    let up = (mask * patches).sum_dim(1).reshape([b, f, f, h, w]); // [B, f(i), f(j), h, w]
    up.permute([0, 3, 1, 4, 2]).reshape([b, 1, h * f, w * f])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_weights_average_the_neighbourhood_and_scale() {
        let dev = Device::flex();
        // 2×2 flow, all-zero mask → every sub-pixel is the mean of its 3×3 (zero-padded)
        // neighbourhood times f.
        let flow: Tensor<4> = Tensor::from_data(
            TensorData::new(vec![1.0f32, 2.0, 3.0, 4.0], [1, 1, 2, 2]),
            &dev,
        );
        let mask = Tensor::zeros([1, 9 * 4, 2, 2], &dev);
        let up: Vec<f32> = convex_upsample(flow, mask, 2)
            .into_data()
            .try_to_vec::<f32>()
            .unwrap();
        assert_eq!(up.len(), 16);
        let mean = 10.0 / 9.0 * 2.0; // every cell sees all four values plus five zeros
        for v in &up {
            assert!((v - mean).abs() < 1e-5, "{v}");
        }
    }

    #[test]
    fn a_one_hot_mask_picks_the_centre_in_the_right_sub_pixel_order() {
        let dev = Device::flex();
        let flow: Tensor<4> =
            Tensor::from_data(TensorData::new(vec![1.0f32, 2.0], [1, 1, 1, 2]), &dev);
        // Large weight on the centre neighbour (k = 4) for sub-pixels (0,0),(0,1),(1,0) and on
        // the right neighbour (k = 5) for (1,1).
        let f = 2;
        let mut m = vec![0.0f32; 9 * f * f * 2];
        for px in 0..2 {
            for sub in 0..4 {
                let k = if sub == 3 { 5 } else { 4 };
                m[(k * f * f + sub) * 2 + px] = 50.0;
            }
        }
        let mask = Tensor::from_data(TensorData::new(m, [1, 36, 1, 2]), &dev);
        let up: Vec<f32> = convex_upsample(flow, mask, 2)
            .into_data()
            .try_to_vec::<f32>()
            .unwrap();
        // Output 2×4: row 0 = [2, 2, 4, 4]; row 1 = [2, right of px0 = 4, 4, right of px1 = 0].
        let want = [2.0, 2.0, 4.0, 4.0, 2.0, 4.0, 4.0, 0.0];
        for (a, b) in up.iter().zip(want) {
            assert!((a - b).abs() < 1e-4, "{up:?}");
        }
    }
}
