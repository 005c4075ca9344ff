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
                    let mut s = bias.map_or(0.0, |bb| f64::from(bb[o]));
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
                                s += f64::from(xv) * f64::from(wv);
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

/// The gradients of [`conv_same`] (k×k, stride 1, padding k/2) given the output's gradient
/// `dy` (`[batch, out, height, width]`): `(dx, dweight)`, `dx` like `x`, `dweight` like
/// `weight`. Written from the definition, one sum per element, not from [`conv_same`].
pub fn conv_same_grads(
    x: &[f32],
    shape: Nchw,
    weight: &[f32],
    out_channels: usize,
    k: usize,
    dy: &[f32],
) -> (Vec<f32>, Vec<f32>) {
    let Nchw {
        batch,
        channels: c,
        height: h,
        width: w,
    } = shape;
    assert_eq!(x.len(), shape.len(), "input length");
    assert_eq!(weight.len(), out_channels * c * k * k, "weight length");
    assert_eq!(dy.len(), batch * out_channels * h * w, "gradient length");
    let p = (k / 2) as isize;
    let inside = |v: isize, n: usize| v >= 0 && v < n as isize;
    // dx[b, ci, i, j] = Σ dy[b, o, i − ki + p, j − kj + p] · w[o, ci, ki, kj]
    let mut dx = vec![0f32; x.len()];
    for b in 0..batch {
        for ci in 0..c {
            for i in 0..h {
                for j in 0..w {
                    let mut s = 0f64;
                    for o in 0..out_channels {
                        for ki in 0..k {
                            let yy = i as isize - ki as isize + p;
                            for kj in 0..k {
                                let xx = j as isize - kj as isize + p;
                                if inside(yy, h) && inside(xx, w) {
                                    let g = dy[((b * out_channels + o) * h + yy as usize) * w
                                        + xx as usize];
                                    s += f64::from(g)
                                        * f64::from(weight[((o * c + ci) * k + ki) * k + kj]);
                                }
                            }
                        }
                    }
                    dx[((b * c + ci) * h + i) * w + j] = s as f32;
                }
            }
        }
    }
    // dw[o, ci, ki, kj] = Σ dy[b, o, i, j] · x[b, ci, i + ki − p, j + kj − p]
    let mut dw = vec![0f32; weight.len()];
    for o in 0..out_channels {
        for ci in 0..c {
            for ki in 0..k {
                for kj in 0..k {
                    let mut s = 0f64;
                    for b in 0..batch {
                        for i in 0..h {
                            let yy = i as isize + ki as isize - p;
                            for j in 0..w {
                                let xx = j as isize + kj as isize - p;
                                if inside(yy, h) && inside(xx, w) {
                                    let xv = x[((b * c + ci) * h + yy as usize) * w + xx as usize];
                                    s += f64::from(dy[((b * out_channels + o) * h + i) * w + j])
                                        * f64::from(xv);
                                }
                            }
                        }
                    }
                    dw[((o * c + ci) * k + ki) * k + kj] = s as f32;
                }
            }
        }
    }
    (dx, dw)
}
