//! DispNetC's 1-D correlation at 1/8 resolution, as SDNet uses it: for each of `D` candidate
//! disparities the channel mean of the left features times the right features shifted by it.

use burn::prelude::*;
use burn::tensor::ops::PadMode;

/// `[B, C, H, W]` twice → `[B, D, H, W]`: `corr[d](y, x) = mean_c L(y, x) · R(y, x − d)`, zero
/// where `x − d` falls off the image.
pub fn correlation(left: Tensor<4>, right: Tensor<4>, candidates: usize) -> Tensor<4> {
    let w = left.dims()[3];
    let pad = candidates - 1;
    let r = right.pad((pad, 0, 0, 0), PadMode::Constant(0.0));
    let planes: Vec<Tensor<4>> = (0..candidates)
        .map(|d| (left.clone() * r.clone().narrow(3, pad - d, w)).mean_dim(1))
        .collect();
    Tensor::cat(planes, 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_plane_is_the_channel_mean_of_the_shifted_product() {
        let dev = Device::flex();
        // Two channels, one row of four pixels.
        let l = vec![1.0f32, 2.0, 3.0, 4.0, 0.0, 1.0, 0.0, 1.0];
        let r = vec![5.0f32, 6.0, 7.0, 8.0, 2.0, 2.0, 2.0, 2.0];
        let t = |v: Vec<f32>| Tensor::<4>::from_data(TensorData::new(v, [1, 2, 1, 4]), &dev);
        let c: Vec<f32> = correlation(t(l), t(r), 3)
            .into_data()
            .try_to_vec::<f32>()
            .unwrap();
        // d = 0: ((1·5 + 0·2)/2, (2·6 + 1·2)/2, (3·7 + 0)/2, (4·8 + 1·2)/2)
        // d = 1: x = 0 off the image; (2·5 + 2)/2, (3·6)/2, (4·7 + 2)/2
        // d = 2: two off; (3·5)/2, (4·6 + 2)/2
        let want = [
            2.5, 7.0, 10.5, 17.0, //
            0.0, 6.0, 9.0, 15.0, //
            0.0, 0.0, 7.5, 13.0,
        ];
        assert_eq!(c, want);
    }
}
