//! FoggyStereo's cost volume "built by warping features": at each disparity candidate the left
//! features beside the right ones warped by it. At 1/4 resolution the candidates are whole
//! pixels, so the warp is a shift (zero where it leaves the image, in both halves, as PSMNet's).

use burn::prelude::*;

/// `[B, C, h, w]` left and right features → `[B, D, 2C, h, w]`, candidate `i` shifting the right
/// features `i` columns.
pub fn concat_volume(left: Tensor<4>, right: Tensor<4>, candidates: usize) -> Tensor<5> {
    let [b, c, h, w] = left.dims();
    let dev = left.device();
    let slices = (0..candidates)
        .map(|i| {
            if i == 0 {
                return Tensor::cat(vec![left.clone(), right.clone()], 1);
            }
            if i >= w {
                return Tensor::zeros([b, 2 * c, h, w], &dev);
            }
            let zero = Tensor::zeros([b, c, h, i], &dev);
            let l = Tensor::cat(vec![zero.clone(), left.clone().narrow(3, i, w - i)], 3);
            let r = Tensor::cat(vec![zero, right.clone().narrow(3, 0, w - i)], 3);
            Tensor::cat(vec![l, r], 1)
        })
        .collect();
    Tensor::stack(slices, 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn candidate_i_pairs_left_column_x_with_right_column_x_minus_i() {
        let dev = Device::flex();
        let row = |v: Vec<f32>| Tensor::<4>::from_data(TensorData::new(v, [1, 1, 1, 4]), &dev);
        let v = concat_volume(
            row(vec![1.0, 2.0, 3.0, 4.0]),
            row(vec![5.0, 6.0, 7.0, 8.0]),
            3,
        );
        assert_eq!(v.dims(), [1, 3, 2, 1, 4]);
        let got: Vec<f32> = v.into_data().try_to_vec().unwrap();
        #[rustfmt::skip]
        let want = [
            1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, // i = 0
            0.0, 2.0, 3.0, 4.0, 0.0, 5.0, 6.0, 7.0, // i = 1
            0.0, 0.0, 3.0, 4.0, 0.0, 0.0, 5.0, 6.0, // i = 2
        ];
        assert_eq!(got, want);
    }
}
