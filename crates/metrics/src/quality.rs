//! Dehazing quality of an image against its clean original: PSNR and SSIM (Wang et al. 2004),
//! computed as scikit-image's `peak_signal_noise_ratio` and
//! `structural_similarity(gaussian_weights=True, sigma=1.5, data_range=1, channel_axis=-1)` do:
//! an 11×11 Gaussian window (σ = 1.5, truncated at 3.5 σ) applied with scipy's `reflect`
//! borders, K1 = 0.01, K2 = 0.03, the SSIM map averaged over the pixels at least 5 from the
//! border and over the channels.
//!
//! scikit-image's default takes sample covariances (× N/(N − 1), N = 121) even with Gaussian
//! weights; Wang et al. take population covariances. Both are here ([`Covariance`]); the default
//! is scikit-image's, whose numbers papers report.

use crate::error::{MetricsError, Result};
use stereo_io::Image;

/// How the local variances and covariance are normalised.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Covariance {
    /// scikit-image's default: × N/(N − 1) with N = 121 window taps.
    #[default]
    Sample,
    /// Wang et al. 2004: no correction.
    Population,
}

fn check(a: &Image, b: &Image) -> Result<()> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(MetricsError::Empty(format!(
            "image quality: sizes differ ({}x{} vs {}x{})",
            a.width, a.height, b.width, b.height
        )));
    }
    if a.width == 0 || a.height == 0 {
        return Err(MetricsError::Empty(
            "image quality of an empty image".into(),
        ));
    }
    Ok(())
}

/// RGB planes of an image (grey repeated), values as stored (0…1).
fn planes(img: &Image) -> Vec<Vec<f64>> {
    let n = img.width * img.height;
    let c = img.channels;
    (0..3)
        .map(|k| {
            let k = if c == 1 { 0 } else { k };
            (0..n).map(|i| f64::from(img.data[i * c + k])).collect()
        })
        .collect()
}

/// What an identical image (infinite PSNR) counts as in a mean over images, as dehazing papers
/// average PSNR per image.
pub const PSNR_CAP: f64 = 100.0;

/// Means of PSNR and SSIM over images, as dehazing papers report them: per image, each PSNR
/// capped at [`PSNR_CAP`] (one identical image would make the mean infinite), summed in the
/// order added, divided by the count. The one place the quality means are taken
/// (`fogbench eval --protocol dehaze`, the benchmark's dehazing table, a dehazer's validation).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct QualityMeans {
    psnr: f64,
    ssim: f64,
    samples: usize,
}

impl QualityMeans {
    /// Adds one image's PSNR (capped here) and SSIM.
    pub fn add(&mut self, psnr: f64, ssim: f64) {
        self.psnr += psnr.min(PSNR_CAP);
        self.ssim += ssim;
        self.samples += 1;
    }

    /// Images added.
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// The mean PSNR (dB) and mean SSIM; `None` before any image.
    pub fn means(&self) -> Option<(f64, f64)> {
        let n = self.samples as f64;
        (self.samples > 0).then(|| (self.psnr / n, self.ssim / n))
    }
}

/// PSNR in dB with data range 1 over every channel of every pixel; infinite for equal images
/// (cap it at [`PSNR_CAP`] before averaging: [`QualityMeans`] does).
pub fn psnr(img: &Image, clean: &Image) -> Result<f64> {
    check(img, clean)?;
    let (a, b) = (planes(img), planes(clean));
    let mut se = 0.0;
    let mut n = 0usize;
    for (pa, pb) in a.iter().zip(&b) {
        for (x, y) in pa.iter().zip(pb) {
            se += (x - y) * (x - y);
            n += 1;
        }
    }
    let mse = se / n as f64;
    Ok(if mse == 0.0 {
        f64::INFINITY
    } else {
        10.0 * (1.0 / mse).log10()
    })
}

const SIGMA: f64 = 1.5;
const RADIUS: usize = 5; // int(3.5 · 1.5 + 0.5), as scipy.ndimage derives it

/// scipy.ndimage's normalised 1-D Gaussian kernel.
fn kernel() -> [f64; 2 * RADIUS + 1] {
    let mut k = [0.0; 2 * RADIUS + 1];
    for (i, v) in k.iter_mut().enumerate() {
        let x = i as f64 - RADIUS as f64;
        *v = (-0.5 * x * x / (SIGMA * SIGMA)).exp();
    }
    let s: f64 = k.iter().sum();
    k.iter_mut().for_each(|v| *v /= s);
    k
}

/// scipy's `reflect` (half-sample symmetric: d c b a | a b c d) index into 0..n.
fn reflect(i: isize, n: usize) -> usize {
    let n = n as isize;
    let period = 2 * n;
    let mut m = i.rem_euclid(period);
    if m >= n {
        m = period - 1 - m;
    }
    m as usize
}

/// Separable Gaussian filter of a `w × h` plane.
fn blur(p: &[f64], w: usize, h: usize, k: &[f64]) -> Vec<f64> {
    let r = RADIUS as isize;
    let mut tmp = vec![0.0; w * h];
    for y in 0..h {
        let row = &p[y * w..(y + 1) * w];
        for x in 0..w {
            tmp[y * w + x] = (-r..=r)
                .map(|d| k[(d + r) as usize] * row[reflect(x as isize + d, w)])
                .sum();
        }
    }
    let mut out = vec![0.0; w * h];
    for y in 0..h {
        for x in 0..w {
            out[y * w + x] = (-r..=r)
                .map(|d| k[(d + r) as usize] * tmp[reflect(y as isize + d, h) * w + x])
                .sum();
        }
    }
    out
}

/// Mean SSIM of one plane pair over the pixels at least [`RADIUS`] from the border.
fn ssim_plane(x: &[f64], y: &[f64], w: usize, h: usize, cov: Covariance) -> f64 {
    let k = kernel();
    let taps = ((2 * RADIUS + 1) * (2 * RADIUS + 1)) as f64;
    let norm = match cov {
        Covariance::Sample => taps / (taps - 1.0),
        Covariance::Population => 1.0,
    };
    let prod = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(p, q)| p * q).collect::<Vec<_>>();
    let (ux, uy) = (blur(x, w, h, &k), blur(y, w, h, &k));
    let uxx = blur(&prod(x, x), w, h, &k);
    let uyy = blur(&prod(y, y), w, h, &k);
    let uxy = blur(&prod(x, y), w, h, &k);
    let (c1, c2) = ((0.01f64).powi(2), (0.03f64).powi(2));
    let (mut sum, mut n) = (0.0, 0usize);
    for yy in RADIUS..h.saturating_sub(RADIUS) {
        for xx in RADIUS..w.saturating_sub(RADIUS) {
            let i = yy * w + xx;
            let vx = norm * (uxx[i] - ux[i] * ux[i]);
            let vy = norm * (uyy[i] - uy[i] * uy[i]);
            let vxy = norm * (uxy[i] - ux[i] * uy[i]);
            let a1 = 2.0 * ux[i] * uy[i] + c1;
            let a2 = 2.0 * vxy + c2;
            let b1 = ux[i] * ux[i] + uy[i] * uy[i] + c1;
            let b2 = vx + vy + c2;
            sum += (a1 * a2) / (b1 * b2);
            n += 1;
        }
    }
    sum / n as f64
}

/// SSIM of `img` against `clean`, the mean over the three colour channels. Images must be at
/// least 11 pixels on each side (the window).
pub fn ssim(img: &Image, clean: &Image, cov: Covariance) -> Result<f64> {
    check(img, clean)?;
    let (w, h) = (img.width, img.height);
    if w < 2 * RADIUS + 1 || h < 2 * RADIUS + 1 {
        return Err(MetricsError::Empty(format!(
            "SSIM needs at least 11x11 pixels, the image is {w}x{h}"
        )));
    }
    let (a, b) = (planes(img), planes(clean));
    let s: f64 = a
        .iter()
        .zip(&b)
        .map(|(pa, pb)| ssim_plane(pa, pb, w, h, cov))
        .sum();
    Ok(s / 3.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(w: usize, h: usize, f: impl Fn(usize, usize, usize) -> f32) -> Image {
        let mut v = Vec::with_capacity(w * h * 3);
        for y in 0..h {
            for x in 0..w {
                for c in 0..3 {
                    v.push(f(x, y, c));
                }
            }
        }
        Image::from_vec(w, h, 3, v)
    }

    #[test]
    fn quality_means_cap_each_psnr_before_averaging() {
        let mut m = QualityMeans::default();
        assert_eq!(m.means(), None);
        m.add(f64::INFINITY, 1.0);
        m.add(20.0, 0.5);
        assert_eq!(m.samples(), 2);
        assert_eq!(m.means(), Some(((PSNR_CAP + 20.0) / 2.0, 0.75)));
    }

    #[test]
    fn psnr_of_a_constant_offset_is_minus_twenty_log_of_it() {
        let a = img(16, 12, |x, y, c| ((x + 2 * y + c) % 7) as f32 / 10.0);
        let b = img(16, 12, |x, y, c| ((x + 2 * y + c) % 7) as f32 / 10.0 + 0.1);
        // MSE = 0.01 → 20 dB.
        assert!((psnr(&a, &b).unwrap() - 20.0).abs() < 1e-6);
        assert_eq!(psnr(&a, &a).unwrap(), f64::INFINITY);
    }

    #[test]
    fn ssim_is_one_for_equal_images_and_follows_the_luminance_term_for_flat_ones() {
        let a = img(20, 16, |x, y, c| ((x * 3 + y * 5 + c) % 11) as f32 / 11.0);
        assert!((ssim(&a, &a, Covariance::Sample).unwrap() - 1.0).abs() < 1e-12);
        // Two flat images μx = 0.2, μy = 0.4: zero variances, SSIM = (2μxμy + C1)/(μx² + μy² + C1).
        let f = img(20, 16, |_, _, _| 0.2);
        let g = img(20, 16, |_, _, _| 0.4);
        let c1 = 1e-4;
        let want = (2.0 * 0.2 * 0.4 + c1) / (0.04 + 0.16 + c1);
        let got = ssim(&f, &g, Covariance::Population).unwrap();
        assert!((got - want).abs() < 1e-6, "{got} vs {want}");
        assert!(
            ssim(
                &img(8, 8, |_, _, _| 0.0),
                &img(8, 8, |_, _, _| 0.0),
                Covariance::Sample
            )
            .is_err()
        );
    }

    #[test]
    fn reflect_matches_scipy() {
        // n = 4: … 1 0 | 0 1 2 3 | 3 2 …
        let got: Vec<usize> = (-3..7).map(|i| reflect(i, 4)).collect();
        assert_eq!(got, vec![2, 1, 0, 0, 1, 2, 3, 3, 2, 1]);
        let k = kernel();
        assert!((k.iter().sum::<f64>() - 1.0).abs() < 1e-15 && k[5] > k[4]);
    }
}
