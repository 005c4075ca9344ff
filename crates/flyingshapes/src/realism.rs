//! Camera realism: what a real rig adds to the ideal render. Optics first (vignetting, defocus,
//! motion blur), then the sensor (exposure and white balance, each view its own; Poisson–
//! Gaussian noise), then compression (JPEG). Ground truth is untouched: every effect acts on the
//! colours only, so the disparity stays exact.
//!
//! Each effect is a strength in [`Realism`]; a scene applies each non-zero effect with
//! probability [`Realism::probability`], at a strength drawn uniformly up to it, from its own
//! random stream (the scene's layout draws are unchanged by turning effects on).

use stereo_io::Image;
use stereo_io::seed::Rng;

/// Strengths of the camera effects (`[data.realism]`, `generate --realism`); 0 turns one off.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Realism {
    /// Largest defocus blur, Gaussian σ in pixels, drawn for each view on its own.
    pub defocus: f64,
    /// Longest motion-blur streak in pixels, the same for both views (the rig moves as one).
    pub motion: f64,
    /// Largest sensor-noise σ at mid-grey, in 0…1 units (half of it signal-independent).
    pub noise: f64,
    /// Largest exposure difference between the two views, in stops.
    pub exposure: f64,
    /// Largest deviation of a view's per-channel white-balance gains from 1.
    pub white_balance: f64,
    /// Largest darkening of the image corners by the lens (fraction of the centre's light).
    pub vignette: f64,
    /// Lowest JPEG quality a scene is compressed at (quality drawn up to 95); 0: no JPEG.
    pub jpeg: u8,
    /// The chance that each non-zero effect is applied to a scene.
    pub probability: f64,
}

impl Default for Realism {
    /// Every effect off; probability ½ for those turned on.
    fn default() -> Self {
        Realism {
            defocus: 0.0,
            motion: 0.0,
            noise: 0.0,
            exposure: 0.0,
            white_balance: 0.0,
            vignette: 0.0,
            jpeg: 0,
            probability: 0.5,
        }
    }
}

impl Realism {
    /// The `camera` preset: strengths of a consumer rig and a car's (documented in
    /// docs/datasets.md).
    pub fn camera() -> Self {
        Realism {
            defocus: 1.0,
            motion: 3.0,
            noise: 0.02,
            exposure: 0.3,
            white_balance: 0.08,
            vignette: 0.3,
            jpeg: 70,
            probability: 0.5,
        }
    }

    /// Whether no effect is on.
    pub fn is_off(&self) -> bool {
        self.defocus == 0.0
            && self.motion == 0.0
            && self.noise == 0.0
            && self.exposure == 0.0
            && self.white_balance == 0.0
            && self.vignette == 0.0
            && self.jpeg == 0
    }

    /// Parses `off`, `camera`, or `KEY=VALUE,…` (keys as the fields; `camera,noise=0.05`
    /// starts from the preset).
    pub fn parse(s: &str) -> Result<Realism, String> {
        let mut r = Realism::default();
        for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            match part {
                "off" => r = Realism::default(),
                "camera" => r = Realism::camera(),
                kv => {
                    let (k, v) = kv.split_once('=').ok_or_else(|| {
                        format!("realism: {kv:?} is neither a preset (off, camera) nor KEY=VALUE")
                    })?;
                    let num: f64 = v
                        .parse()
                        .map_err(|_| format!("realism: {k}={v}: not a number"))?;
                    if !num.is_finite() || num < 0.0 {
                        return Err(format!("realism: {k}={v}: must be finite and ≥ 0"));
                    }
                    match k {
                        "defocus" => r.defocus = num,
                        "motion" => r.motion = num,
                        "noise" => r.noise = num,
                        "exposure" => r.exposure = num,
                        "white_balance" => r.white_balance = num,
                        "vignette" => r.vignette = num,
                        "jpeg" => r.jpeg = num as u8,
                        "probability" => r.probability = num,
                        other => {
                            return Err(format!(
                                "realism: unknown key {other:?} (defocus, motion, noise, exposure, white_balance, vignette, jpeg, probability)"
                            ));
                        }
                    }
                }
            }
        }
        r.check()?;
        Ok(r)
    }

    /// Checks the ranges where an effect would destroy the image or is undefined.
    pub fn check(&self) -> Result<(), String> {
        let bad = |what: &str| Err(format!("realism: {what}"));
        if !(0.0..=1.0).contains(&self.probability) {
            return bad("probability must be in [0, 1]");
        }
        if self.jpeg > 95 {
            return bad("jpeg is the lowest quality, 1–95 (0 = off)");
        }
        if !(0.0..1.0).contains(&self.vignette) {
            return bad("vignette must be in [0, 1)");
        }
        if self.defocus > 20.0 || self.motion > 64.0 {
            return bad("defocus is at most 20 px (σ) and motion at most 64 px");
        }
        Ok(())
    }

    /// Applies the effects drawn from `rng` to both views (same size, RGB).
    pub fn apply(&self, left: &mut Image, right: &mut Image, rng: &mut Rng) {
        if self.is_off() {
            return;
        }
        let p = self.probability;
        let on = |strength: f64, rng: &mut Rng| strength > 0.0 && rng.next_f64() < p;
        if on(self.vignette, rng) {
            let v = rng.uniform(0.0, self.vignette);
            vignette(left, v);
            vignette(right, v);
        }
        if on(self.defocus, rng) {
            gaussian_blur(left, rng.uniform(0.0, self.defocus));
            gaussian_blur(right, rng.uniform(0.0, self.defocus));
        }
        if on(self.motion, rng) {
            let len = rng.uniform(0.0, self.motion);
            let angle = rng.uniform(0.0, std::f64::consts::PI);
            motion_blur(left, len, angle);
            motion_blur(right, len, angle);
        }
        if on(self.exposure, rng) || on(self.white_balance, rng) {
            let stops = rng.uniform(-self.exposure, self.exposure) / 2.0;
            for (img, sign) in [(&mut *left, 1.0), (&mut *right, -1.0)] {
                let g = 2f64.powf(sign * stops);
                let wb: [f64; 3] = std::array::from_fn(|_| {
                    1.0 + rng.uniform(-self.white_balance, self.white_balance)
                });
                gains(img, std::array::from_fn(|c| (g * wb[c]) as f32));
            }
        }
        if on(self.noise, rng) {
            let sigma = rng.uniform(0.0, self.noise);
            noise(left, sigma, rng);
            noise(right, sigma, rng);
        }
        if self.jpeg > 0 && rng.next_f64() < p {
            let q = self.jpeg + rng.below(u64::from(96 - self.jpeg)) as u8;
            jpeg(left, q);
            jpeg(right, q);
        }
    }
}

fn vignette(img: &mut Image, strength: f64) {
    let (w, h, c) = (img.width, img.height, img.channels);
    let (cx, cy) = ((w as f64 - 1.0) / 2.0, (h as f64 - 1.0) / 2.0);
    let r2max = cx * cx + cy * cy;
    for y in 0..h {
        for x in 0..w {
            let r2 = ((x as f64 - cx).powi(2) + (y as f64 - cy).powi(2)) / r2max.max(1e-9);
            let k = (1.0 - strength * r2) as f32;
            for v in &mut img.data[(y * w + x) * c..(y * w + x + 1) * c] {
                *v *= k;
            }
        }
    }
}

fn gains(img: &mut Image, g: [f32; 3]) {
    let c = img.channels;
    for px in img.data.chunks_mut(c) {
        for (k, v) in px.iter_mut().enumerate() {
            *v = (*v * g[k.min(2)]).clamp(0.0, 1.0);
        }
    }
}

/// Separable Gaussian blur, edges clamped.
fn gaussian_blur(img: &mut Image, sigma: f64) {
    if sigma < 0.2 {
        return;
    }
    let r = (3.0 * sigma).ceil() as isize;
    let mut k: Vec<f32> = (-r..=r)
        .map(|i| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp() as f32)
        .collect();
    let sum: f32 = k.iter().sum();
    k.iter_mut().for_each(|v| *v /= sum);
    let (w, h, c) = (img.width as isize, img.height as isize, img.channels);
    let src = img.data.clone();
    let mut mid = vec![0f32; src.len()];
    for y in 0..h {
        for x in 0..w {
            for ch in 0..c {
                let mut acc = 0f32;
                for (j, &kv) in k.iter().enumerate() {
                    let xx = (x + j as isize - r).clamp(0, w - 1);
                    acc += kv * src[((y * w + xx) as usize) * c + ch];
                }
                mid[((y * w + x) as usize) * c + ch] = acc;
            }
        }
    }
    for y in 0..h {
        for x in 0..w {
            for ch in 0..c {
                let mut acc = 0f32;
                for (j, &kv) in k.iter().enumerate() {
                    let yy = (y + j as isize - r).clamp(0, h - 1);
                    acc += kv * mid[((yy * w + x) as usize) * c + ch];
                }
                img.data[((y * w + x) as usize) * c + ch] = acc;
            }
        }
    }
}

/// Mean of bilinear samples along a streak of `len` pixels at `angle`, centred on each pixel.
fn motion_blur(img: &mut Image, len: f64, angle: f64) {
    if len < 1.0 {
        return;
    }
    let n = len.ceil() as usize + 1;
    let (dx, dy) = (angle.cos(), angle.sin());
    let (w, h, c) = (img.width, img.height, img.channels);
    let src = img.data.clone();
    let at = |x: f64, y: f64, ch: usize| {
        let x = x.clamp(0.0, (w - 1) as f64);
        let y = y.clamp(0.0, (h - 1) as f64);
        let (x0, y0) = (x.floor() as usize, y.floor() as usize);
        let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
        let (fx, fy) = ((x - x0 as f64) as f32, (y - y0 as f64) as f32);
        let p = |xx: usize, yy: usize| src[(yy * w + xx) * c + ch];
        let top = p(x0, y0) + (p(x1, y0) - p(x0, y0)) * fx;
        let bot = p(x0, y1) + (p(x1, y1) - p(x0, y1)) * fx;
        top + (bot - top) * fy
    };
    for y in 0..h {
        for x in 0..w {
            for ch in 0..c {
                let mut acc = 0f32;
                for i in 0..n {
                    let t = (i as f64 / (n - 1) as f64 - 0.5) * len;
                    acc += at(x as f64 + t * dx, y as f64 + t * dy, ch);
                }
                img.data[(y * w + x) * c + ch] = acc / n as f32;
            }
        }
    }
}

/// Poisson–Gaussian noise with σ(x)² = a·x + b, σ(½) = `sigma`, half the variance at mid-grey
/// signal-independent.
fn noise(img: &mut Image, sigma: f64, rng: &mut Rng) {
    let b = sigma * sigma / 2.0;
    let a = (sigma * sigma - b) / 0.5;
    for v in img.data.iter_mut() {
        let s = (a * f64::from(*v).max(0.0) + b).sqrt();
        *v = (f64::from(*v) + s * rng.normal()).clamp(0.0, 1.0) as f32;
    }
}

/// Compresses and decompresses at JPEG quality `q` (8-bit, as a camera's file would be).
fn jpeg(img: &mut Image, q: u8) {
    let (w, h) = (img.width, img.height);
    let bytes = img.to_rgb8();
    let mut out = Vec::new();
    let enc = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, q.max(1));
    let ok = image::ImageEncoder::write_image(
        enc,
        &bytes,
        w as u32,
        h as u32,
        image::ExtendedColorType::Rgb8,
    )
    .is_ok();
    // Encoding an in-memory RGB buffer of valid size cannot fail; if it ever did, the image
    // stays uncompressed rather than being lost.
    if !ok {
        return;
    }
    if let Ok(d) = image::load_from_memory_with_format(&out, image::ImageFormat::Jpeg) {
        *img = Image::from_rgb8(w, h, d.to_rgb8().as_raw());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(w: usize, h: usize) -> Image {
        Image::from_vec(
            w,
            h,
            3,
            (0..w * h)
                .flat_map(|i| {
                    let v = (i % w) as f32 / w as f32;
                    [v, 0.5, 1.0 - v]
                })
                .collect(),
        )
    }

    #[test]
    fn blur_keeps_a_constant_image_and_smooths_a_step() {
        let mut flat = Image::from_vec(9, 7, 3, vec![0.4; 9 * 7 * 3]);
        gaussian_blur(&mut flat, 1.5);
        assert!(flat.data.iter().all(|&v| (v - 0.4).abs() < 1e-6));
        let mut step = Image::from_vec(
            10,
            1,
            1,
            (0..10).map(|x| if x < 5 { 0.0 } else { 1.0 }).collect(),
        );
        gaussian_blur(&mut step, 1.0);
        // Symmetric kernel: the two pixels either side of the edge sum to 1.
        assert!((step.data[4] + step.data[5] - 1.0).abs() < 1e-6);
        assert!(step.data[4] > 0.1 && step.data[5] < 0.9);
    }

    #[test]
    fn horizontal_motion_blur_of_a_ramp_keeps_the_ramp_inside() {
        let mut img = ramp(32, 4);
        let before = img.clone();
        motion_blur(&mut img, 4.0, 0.0);
        // A linear ramp is its own mean over a symmetric streak, away from the clamped edges.
        for x in 4..28 {
            let i = (32 + x) * 3;
            assert!((img.data[i] - before.data[i]).abs() < 1e-5, "x {x}");
        }
    }

    #[test]
    fn vignetting_darkens_corners_by_its_strength_and_leaves_the_centre() {
        let mut img = Image::from_vec(5, 5, 1, vec![1.0; 25]);
        vignette(&mut img, 0.3);
        assert!((img.data[12] - 1.0).abs() < 1e-6);
        assert!((img.data[0] - 0.7).abs() < 1e-6);
    }

    #[test]
    fn noise_has_the_requested_spread_at_mid_grey() {
        let mut img = Image::from_vec(200, 100, 1, vec![0.5; 20_000]);
        noise(&mut img, 0.05, &mut Rng::new(4));
        let n = img.data.len() as f64;
        let m = img.data.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
        let sd = (img
            .data
            .iter()
            .map(|&v| (f64::from(v) - m).powi(2))
            .sum::<f64>()
            / n)
            .sqrt();
        assert!((m - 0.5).abs() < 0.002, "{m}");
        assert!((sd - 0.05).abs() < 0.002, "{sd}");
    }

    #[test]
    fn jpeg_changes_a_textured_image_a_little() {
        let mut img = ramp(48, 32);
        let before = img.clone();
        jpeg(&mut img, 40);
        let diff: f32 = img
            .data
            .iter()
            .zip(&before.data)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f32::max);
        assert!(diff > 0.0 && diff < 0.2, "{diff}");
    }

    #[test]
    fn the_same_stream_gives_the_same_pair_and_off_changes_nothing() {
        let r = Realism::camera();
        let (mut a, mut b) = (ramp(24, 16), ramp(24, 16));
        let (mut c, mut d) = (ramp(24, 16), ramp(24, 16));
        r.apply(&mut a, &mut b, &mut Rng::new(9));
        r.apply(&mut c, &mut d, &mut Rng::new(9));
        assert_eq!((a.data.clone(), b.data.clone()), (c.data, d.data));
        let (mut e, mut f) = (ramp(24, 16), ramp(24, 16));
        Realism::default().apply(&mut e, &mut f, &mut Rng::new(9));
        assert_eq!(e.data, ramp(24, 16).data);
    }

    #[test]
    fn parse_reads_presets_and_keys_and_names_what_is_wrong() {
        let r = Realism::parse("camera,noise=0.05").unwrap();
        assert_eq!((r.noise, r.defocus), (0.05, 1.0));
        assert!(Realism::parse("off").unwrap().is_off());
        let e = Realism::parse("blur=2").unwrap_err();
        assert!(e.contains("blur") && e.contains("defocus"), "{e}");
        assert!(Realism::parse("probability=2").is_err());
        assert!(Realism::parse("noise=-1").is_err());
    }
}
