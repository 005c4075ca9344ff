//! The direct convolution, accumulated in f64: the yardstick the fast kernels are tested and
//! benchmarked against, not a fast path.

use crate::Nchw;

/// PyTorch's `conv2d` (cross-correlation) with a k×k kernel, stride 1, zero padding k/2.
/// `weight` is `[out, in, k, k]`; returns `[batch, out, height, width]`.
pub fn conv_same(
    x: &[f32],
    shape: Nchw,
    weight: &[f32],
    out_channels: usize,
    k: usize,
    bias: Option<&[f32]>,
) -> Vec<f32> {
    let Nchw {
        batch,
        channels: c,
        height: h,
        width: w,
    } = shape;
    assert_eq!(x.len(), shape.len(), "input length");
    assert_eq!(weight.len(), out_channels * c * k * k, "weight length");
    let p = (k / 2) as isize;
    let mut y = vec![0f32; batch * out_channels * h * w];
    for b in 0..batch {
        for o in 0..out_channels {
            for i in 0..h {
                for j in 0..w {
                    let mut s = bias.map_or(0.0, |bb| bb[o] as f64);
                    for ci in 0..c {
                        for ki in 0..k {
                            let yy = i as isize + ki as isize - p;
                            if yy < 0 || yy >= h as isize {
                                continue;
                            }
                            for kj in 0..k {
                                let xx = j as isize + kj as isize - p;
                                if xx < 0 || xx >= w as isize {
                                    continue;
                                }
                                let xv = x[((b * c + ci) * h + yy as usize) * w + xx as usize];
                                let wv = weight[((o * c + ci) * k + ki) * k + kj];
                                s += xv as f64 * wv as f64;
                            }
                        }
                    }
                    y[((b * out_channels + o) * h + i) * w + j] = s as f32;
                }
            }
        }
    }
    y
}
