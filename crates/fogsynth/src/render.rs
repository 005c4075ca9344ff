//! The atmospheric scattering model applied to pixels: I = J·T + A·(1 − T).

use crate::params::{Distance, SkyPolicy};
use crate::transmission::ViewGeometry;
use rayon::prelude::*;
use stereo_io::image::LUMA;
use stereo_io::{DisparityMap, Image};

/// sRGB decode (IEC 61966-2-1) of a value in [0, 1].
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// sRGB encode of a linear value in [0, 1].
pub fn linear_to_srgb(c: f32) -> f32 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// Fogs `img` with per-pixel transmission `t` and airlight `a`. Grey images use the BT.601
/// luma of `a`. With `linear`, J and A are decoded from sRGB before blending and the result is
/// encoded back. The output keeps the input's channels and bit depth.
pub fn apply_fog(img: &Image, t: &[f32], a: [f32; 3], linear: bool) -> Image {
    let (w, c) = (img.width, img.channels);
    assert_eq!(t.len(), img.len_pixels());
    let a: Vec<f32> = airlight_for(c, a)[..c].to_vec();
    let a_lin: Vec<f32> = if linear {
        a.iter().map(|&v| srgb_to_linear(v)).collect()
    } else {
        a.clone()
    };
    let mut out = img.clone();
    out.data
        .par_chunks_mut(w * c)
        .zip(img.data.par_chunks(w * c))
        .zip(t.par_chunks(w))
        .for_each(|((dst, src), trow)| {
            if linear {
                for x in 0..w {
                    let tt = trow[x];
                    for k in 0..c {
                        let j = srgb_to_linear(src[x * c + k]);
                        dst[x * c + k] = linear_to_srgb(j * tt + a_lin[k] * (1.0 - tt));
                    }
                }
            } else if c == 3 {
                for ((d, s), &tt) in dst.chunks_exact_mut(3).zip(src.chunks_exact(3)).zip(trow) {
                    let u = 1.0 - tt;
                    d[0] = s[0] * tt + a[0] * u;
                    d[1] = s[1] * tt + a[1] * u;
                    d[2] = s[2] * tt + a[2] * u;
                }
            } else {
                for ((d, s), &tt) in dst.iter_mut().zip(src).zip(trow) {
                    *d = s * tt + a[0] * (1.0 - tt);
                }
            }
        });
    out
}

/// The airlight per channel: grey images take the BT.601 luma of `a`.
fn airlight_for(channels: usize, a: [f32; 3]) -> [f32; 3] {
    if channels == 1 {
        [LUMA[0] * a[0] + LUMA[1] * a[1] + LUMA[2] * a[2]; 3]
    } else {
        a
    }
}

/// The default protocol in one pass per pixel (homogeneous fog, sRGB blend, infinite or
/// clamped sky): disparity → depth → T → blended pixel, returning the image and T. The general
/// path (depth map, transmission, blend) computes the same numbers in three passes; this one
/// exists because fogging is I/O-bound and should stay a small part of a dataset run.
pub fn fog_view_homogeneous(
    img: &Image,
    disp: &DisparityMap,
    geo: &ViewGeometry,
    beta: f64,
    a: [f32; 3],
    sky: SkyPolicy,
    distance: Distance,
) -> (Image, Vec<f32>) {
    let kernel = OnePass::new(img.channels, disp, geo, beta, a, sky, distance);
    let (data, t) = kernel.run(&img.data, |v| v, |v| v);
    (
        Image {
            data,
            ..img.clone_meta()
        },
        t,
    )
}

/// [`fog_view_homogeneous`] on 8-bit pixels (interleaved, `channels` 1 or 3), read as the file
/// readers read them (`v / 255`) and written as the PNG writers write them (`quantize8`): the
/// same arithmetic per pixel, so the same bytes as fogging the float image and quantising it,
/// without the two float images in between (for callers holding 8-bit buffers: Python).
#[allow(clippy::too_many_arguments)]
pub fn fog_view_homogeneous_u8(
    src: &[u8],
    channels: usize,
    disp: &DisparityMap,
    geo: &ViewGeometry,
    beta: f64,
    a: [f32; 3],
    sky: SkyPolicy,
    distance: Distance,
) -> (Vec<u8>, Vec<f32>) {
    assert_eq!(src.len(), disp.width * disp.height * channels);
    let kernel = OnePass::new(channels, disp, geo, beta, a, sky, distance);
    // `v as f32 / 255.0` is how the readers build their table: the same float, and a division
    // vectorises where a table lookup does not.
    kernel.run(src, |v| f32::from(v) / 255.0, stereo_io::image::quantize8)
}

/// One view's one-pass fog, generic over how clean pixels are read and fogged ones written.
struct OnePass<'a> {
    disp: &'a DisparityMap,
    geo: &'a ViewGeometry,
    beta: f64,
    /// Per channel, already reduced to luma for grey images.
    a: [f32; 3],
    sky: SkyPolicy,
    distance: Distance,
    channels: usize,
}

impl<'a> OnePass<'a> {
    /// The kernel for `channels`-channel views: the airlight reduced to luma for grey ones.
    fn new(
        channels: usize,
        disp: &'a DisparityMap,
        geo: &'a ViewGeometry,
        beta: f64,
        a: [f32; 3],
        sky: SkyPolicy,
        distance: Distance,
    ) -> Self {
        OnePass {
            disp,
            geo,
            beta,
            a: airlight_for(channels, a),
            sky,
            distance,
            channels,
        }
    }

    fn run<S: Copy + Sync, O: Copy + Default + Send>(
        &self,
        src: &[S],
        read: impl Fn(S) -> f32 + Sync,
        write: impl Fn(f32) -> O + Sync,
    ) -> (Vec<O>, Vec<f32>) {
        let (w, c, geo, a) = (self.disp.width, self.channels, self.geo, self.a);
        let fb = (geo.focal * geo.baseline) as f32;
        let doffs = geo.doffs as f32;
        let beta = self.beta as f32;
        // exp(−0·∞) must be 1, not NaN: with no fog every pixel is its own.
        if beta == 0.0 {
            let same = src.iter().map(|&v| write(read(v))).collect();
            return (same, vec![1.0; self.disp.data.len()]);
        }
        // Depth of an invalid pixel under the sky policy (None: infinite, T = 0).
        let z_invalid = match self.sky {
            SkyPolicy::Clamp(d) => Some(fb / (d + doffs)),
            _ => None,
        };
        let mut out = vec![O::default(); src.len()];
        let mut t = vec![0f32; self.disp.data.len()];
        out.par_chunks_mut(w * c)
            .zip(t.par_chunks_mut(w))
            .enumerate()
            // Per task: T spread over the row's channels, and the airlight row.
            .for_each_init(
                || (Vec::new(), Vec::new()),
                |(tc, arow): &mut (Vec<f32>, Vec<f32>), (y, (dst, trow))| {
                    let drow = self.disp.row(y);
                    let src = &src[y * w * c..(y + 1) * w * c];
                    // Pass 1: transmission of the row.
                    match self.distance {
                        Distance::Planar => {
                            for (tv, &d) in trow.iter_mut().zip(drow) {
                                let z = if d.is_finite() && d > 0.0 {
                                    Some(fb / (d + doffs))
                                } else {
                                    z_invalid
                                };
                                *tv = match z {
                                    None => 0.0,
                                    Some(z) => (-beta * z).exp(),
                                };
                            }
                        }
                        Distance::Ray => {
                            let dy = (y as f64 - geo.cy) / geo.focal;
                            for (x, (tv, &d)) in trow.iter_mut().zip(drow).enumerate() {
                                let z = if d.is_finite() && d > 0.0 {
                                    Some(fb / (d + doffs))
                                } else {
                                    z_invalid
                                };
                                *tv = match z {
                                    None => 0.0,
                                    Some(z) => {
                                        let dx = (x as f64 - geo.cx) / geo.focal;
                                        (-beta * z * (1.0 + dx * dx + dy * dy).sqrt() as f32).exp()
                                    }
                                };
                            }
                        }
                    }
                    // Pass 2: blend as one flat loop over the row's values (it vectorises; a
                    // loop over 3-channel pixels does not), with T and A laid out per value.
                    // The arithmetic per value is J·T + A·(1 − T) as before.
                    let (t_of, a_of): (&[f32], &[f32]) = if c == 1 {
                        if arow.len() != w {
                            *arow = vec![a[0]; w];
                        }
                        (trow, arow)
                    } else {
                        tc.resize(w * 3, 0.0);
                        for (dst, &v) in tc.chunks_exact_mut(3).zip(trow.iter()) {
                            dst.fill(v);
                        }
                        if arow.len() != w * 3 {
                            *arow = (0..w).flat_map(|_| a).collect();
                        }
                        (tc, arow)
                    };
                    for (((o, &s), &tv), &av) in dst.iter_mut().zip(src).zip(t_of).zip(a_of) {
                        *o = write(read(s) * tv + av * (1.0 - tv));
                    }
                },
            );
        (out, t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blend_by_hand() {
        let img = Image::from_vec(2, 1, 3, vec![0.2, 0.4, 0.6, 1.0, 0.0, 0.5]);
        let out = apply_fog(&img, &[0.5, 0.0], [0.8, 0.9, 1.0], false);
        let want = [0.5, 0.65, 0.8, 0.8, 0.9, 1.0];
        for (o, w) in out.data.iter().zip(want) {
            assert!((o - w).abs() < 1e-6);
        }
        let same = apply_fog(&img, &[1.0, 1.0], [1.0; 3], true);
        for (o, w) in same.data.iter().zip(&img.data) {
            assert!((o - w).abs() < 1e-5, "linear round trip at T = 1");
        }
        let g = Image::from_vec(1, 1, 1, vec![0.0]);
        assert!((apply_fog(&g, &[0.0], [1.0, 0.0, 0.0], false).data[0] - 0.299).abs() < 1e-6);
        for v in [0.0, 0.01, 0.2, 0.5, 1.0] {
            assert!((linear_to_srgb(srgb_to_linear(v)) - v).abs() < 1e-5);
        }
    }
}
