//! Augmentation as RAFT-Stereo trains (core/utils/augmentor.py): random spatial scale and
//! stretch with the disparity scaled along x, crops (with optional vertical jitter of the right
//! view), asymmetric colour jitter, and an occlusion eraser on the right view.
//!
//! Every key defaults to "off" so that older configs draw the same batches; RAFT-Stereo's
//! values are named beside each key (`[augment]` in docs/training.md). Each augmentation draws
//! from its own stream of (seed, step, slot), so turning one on leaves the others' draws alone.

use serde::{Deserialize, Serialize};
use stereo_io::image::quantize8;
use stereo_io::seed::Rng;
use stereo_io::{DisparityMap, Image};

/// Random crop and photometric jitter (`[augment]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AugmentConfig {
    /// Crop `[height, width]`; must fit every image (after the smallest scale).
    #[serde(default = "default_crop")]
    pub crop: [usize; 2],
    /// Brightness, contrast and saturation factors drawn from [1 − j, 1 + j]; 0 disables.
    #[serde(default = "default_jitter")]
    pub jitter: f64,
    /// Probability that the right view gets its own jitter (RAFT-Stereo: 0.2).
    #[serde(default = "default_asym")]
    pub asymmetric: f64,
    /// Spatial scale `2^U(lo, hi)` applied before cropping (RAFT-Stereo's README: [−0.2, 0.4];
    /// its argparse default and ours: [0, 0], off). The disparity is scaled with x.
    #[serde(default)]
    pub scale: [f64; 2],
    /// With a scale range: the chance that x and y get their own extra factor `2^U(−s, s)`
    /// with s = `stretch` (RAFT-Stereo: probability 0.8, s = 0.2).
    #[serde(default)]
    pub stretch_prob: f64,
    /// The largest stretch in log2 units (RAFT-Stereo: 0.2).
    #[serde(default)]
    pub stretch: f64,
    /// The chance of erasing 1–2 rectangles of the right view with its mean colour, so the
    /// network meets occlusions it cannot match (RAFT-Stereo: 0.5; ours: 0, off).
    #[serde(default)]
    pub eraser: f64,
    /// Side lengths of the erased rectangles, `[lo, hi]` pixels (RAFT-Stereo: [50, 100] at its
    /// 320×720 crops; scale them with the crop).
    #[serde(default = "default_eraser_size")]
    pub eraser_size: [usize; 2],
    /// The right view's crop moves up or down by up to this many rows, imperfect rectification
    /// (RAFT-Stereo: 2, on unless `--noyjitter`; ours: 0, off).
    #[serde(default)]
    pub yjitter: usize,
}

fn default_crop() -> [usize; 2] {
    [96, 192]
}
fn default_jitter() -> f64 {
    0.2
}
fn default_asym() -> f64 {
    0.2
}
fn default_eraser_size() -> [usize; 2] {
    [50, 100]
}

impl Default for AugmentConfig {
    fn default() -> Self {
        toml::from_str("").expect("defaults parse")
    }
}

impl AugmentConfig {
    /// Checks the ranges (a message naming the key).
    pub fn check(&self) -> Result<(), String> {
        let [lo, hi] = self.scale;
        if !(lo.is_finite() && hi.is_finite() && lo <= hi && lo.abs() <= 3.0 && hi.abs() <= 3.0) {
            return Err(format!(
                "augment.scale = [{lo}, {hi}]: log2 factors with lo ≤ hi, within ±3"
            ));
        }
        for (k, p) in [
            ("stretch_prob", self.stretch_prob),
            ("eraser", self.eraser),
            ("asymmetric", self.asymmetric),
        ] {
            if !(0.0..=1.0).contains(&p) {
                return Err(format!("augment.{k} = {p}: a probability in [0, 1]"));
            }
        }
        if !(0.0..=1.0).contains(&self.stretch) {
            return Err(format!(
                "augment.stretch = {}: log2 units in [0, 1]",
                self.stretch
            ));
        }
        let [a, b] = self.eraser_size;
        if self.eraser > 0.0 && (a == 0 || a > b) {
            return Err(format!(
                "augment.eraser_size = [{a}, {b}]: 1 ≤ lo ≤ hi pixels"
            ));
        }
        Ok(())
    }

    /// Whether the spatial scale is on.
    pub fn scales(&self) -> bool {
        self.scale != [0.0, 0.0]
    }
}

/// The x and y factors of one sample, drawn as RAFT-Stereo draws them: `2^U(lo, hi)` for both,
/// a stretch on top with probability `stretch_prob`, then raised where needed so the crop
/// (plus 8 pixels, as RAFT-Stereo keeps) still fits the scaled image.
pub(crate) fn draw_scale(
    cfg: &AugmentConfig,
    rng: &mut Rng,
    size: (usize, usize),
    crop: [usize; 2],
) -> (f64, f64) {
    let s = 2f64.powf(rng.uniform(cfg.scale[0], cfg.scale[1]));
    let (mut sx, mut sy) = (s, s);
    if cfg.stretch > 0.0 && rng.next_f64() < cfg.stretch_prob {
        sx *= 2f64.powf(rng.uniform(-cfg.stretch, cfg.stretch));
        sy *= 2f64.powf(rng.uniform(-cfg.stretch, cfg.stretch));
    }
    let min_x = (crop[1] as f64 + 8.0) / size.0 as f64;
    let min_y = (crop[0] as f64 + 8.0) / size.1 as f64;
    // Never below the factor at which the crop just fits (the crop itself is checked later).
    (
        sx.max(min_x.min(1.0)).max(crop[1] as f64 / size.0 as f64),
        sy.max(min_y.min(1.0)).max(crop[0] as f64 / size.1 as f64),
    )
}

/// The scaled size of a `w × h` image by (sx, sy), at least 1 pixel a side.
pub(crate) fn scaled_size(w: usize, h: usize, sx: f64, sy: f64) -> (usize, usize) {
    (
        ((w as f64 * sx).round() as usize).max(1),
        ((h as f64 * sy).round() as usize).max(1),
    )
}

/// An image resampled to `size` (antialiased bilinear).
pub(crate) fn scale_image(img: &Image, size: (usize, usize)) -> Image {
    Image::from_vec(
        size.0,
        size.1,
        img.channels,
        imgproc::resize_bilinear(
            &img.data,
            img.width,
            img.height,
            img.channels,
            size.0,
            size.1,
        ),
    )
}

/// A disparity map resampled to `size` by nearest sampling (values never mix across an edge),
/// multiplied by the x factor: a match `d` pixels away is `d·sx` pixels away after scaling.
pub(crate) fn scale_disparity(d: &DisparityMap, size: (usize, usize)) -> DisparityMap {
    let sx = size.0 as f32 / d.width as f32;
    let mut v = imgproc::resize_nearest(&d.data, d.width, d.height, size.0, size.1);
    v.iter_mut().for_each(|x| *x *= sx);
    DisparityMap::from_vec(size.0, size.1, v)
}

/// Planar CHW 0…255 (8-bit quantised) copy of a crop of an image.
pub(crate) fn crop_chw(img: &Image, x0: usize, y0: usize, w: usize, h: usize, out: &mut Vec<f32>) {
    let img = if img.channels == 3 {
        img.clone()
    } else {
        img.to_rgb()
    };
    for c in 0..3 {
        for y in y0..y0 + h {
            let row = img.row(y);
            out.extend((x0..x0 + w).map(|x| f32::from(quantize8(row[x * 3 + c]))));
        }
    }
}

/// Brightness, contrast and saturation factors.
#[derive(Clone, Copy)]
pub(crate) struct Jitter {
    brightness: f32,
    contrast: f32,
    saturation: f32,
}

impl Jitter {
    pub fn draw(rng: &mut Rng, j: f64) -> Self {
        let mut f = || rng.uniform(1.0 - j, 1.0 + j) as f32;
        Jitter {
            brightness: f(),
            contrast: f(),
            saturation: f(),
        }
    }

    /// Applies to a planar RGB 0…255 block of `n` pixels.
    pub fn apply(&self, v: &mut [f32], n: usize) {
        let mean: f32 = {
            let gray: f32 = (0..n)
                .map(|i| 0.299 * v[i] + 0.587 * v[n + i] + 0.114 * v[2 * n + i])
                .sum();
            gray / n as f32
        };
        for i in 0..n {
            let g = 0.299 * v[i] + 0.587 * v[n + i] + 0.114 * v[2 * n + i];
            for c in 0..3 {
                let x = v[c * n + i] * self.brightness;
                let x = g * self.brightness + (x - g * self.brightness) * self.saturation;
                let x = mean * self.brightness + (x - mean * self.brightness) * self.contrast;
                v[c * n + i] = x.clamp(0.0, 255.0).round();
            }
        }
    }
}

/// Rectangles `(x0, y0, w, h)` to erase in a `cw × ch` crop: 1–2 of them with probability
/// `cfg.eraser`, sides drawn in `eraser_size` (clamped to the crop).
pub(crate) fn draw_eraser(
    cfg: &AugmentConfig,
    rng: &mut Rng,
    ch: usize,
    cw: usize,
) -> Vec<(usize, usize, usize, usize)> {
    if cfg.eraser <= 0.0 || rng.next_f64() >= cfg.eraser {
        return Vec::new();
    }
    let [lo, hi] = cfg.eraser_size;
    let n = 1 + rng.below(2) as usize;
    (0..n)
        .map(|_| {
            let side = |rng: &mut Rng, max: usize| {
                (lo + rng.below((hi - lo + 1) as u64) as usize).clamp(1, max)
            };
            let (w, h) = (side(rng, cw), side(rng, ch));
            let x0 = rng.below((cw - w + 1) as u64) as usize;
            let y0 = rng.below((ch - h + 1) as u64) as usize;
            (x0, y0, w, h)
        })
        .collect()
}

/// Fills the rectangles of a planar CHW crop with the crop's mean colour (RAFT-Stereo's
/// eraser: the mean over the whole image, taken before any rectangle is filled).
pub(crate) fn erase(v: &mut [f32], ch: usize, cw: usize, rects: &[(usize, usize, usize, usize)]) {
    if rects.is_empty() {
        return;
    }
    let n = ch * cw;
    let mean: [f32; 3] =
        std::array::from_fn(|c| v[c * n..(c + 1) * n].iter().sum::<f32>() / n as f32);
    for &(x0, y0, w, h) in rects {
        for (c, &m) in mean.iter().enumerate() {
            for y in y0..y0 + h {
                let row = c * n + y * cw;
                v[row + x0..row + x0 + w].fill(m.round());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scaled_disparity_is_the_match_distance_in_the_scaled_image() {
        // A 4-px-wide map doubled: each value copied twice and doubled.
        let d = DisparityMap::from_vec(4, 1, vec![1.0, 2.0, 3.0, f32::INFINITY]);
        let s = scale_disparity(&d, (8, 1));
        assert_eq!(
            s.data,
            vec![2.0, 2.0, 4.0, 4.0, 6.0, 6.0, f32::INFINITY, f32::INFINITY]
        );
        // Stretching y alone leaves the disparities as they are.
        let t = scale_disparity(&d, (4, 3));
        assert_eq!(&t.data[..4], &[1.0, 2.0, 3.0, f32::INFINITY]);
    }

    #[test]
    fn scale_factors_follow_the_range_and_keep_the_crop_inside() {
        let cfg = AugmentConfig {
            scale: [-0.2, 0.4],
            stretch_prob: 0.8,
            stretch: 0.2,
            ..Default::default()
        };
        let mut rng = Rng::new(1);
        let (mut lo, mut hi) = (f64::INFINITY, 0f64);
        for _ in 0..2000 {
            let (sx, sy) = draw_scale(&cfg, &mut rng, (400, 200), [96, 192]);
            assert!(sx >= 200.0 / 400.0 && sy >= 104.0 / 200.0);
            lo = lo.min(sx);
            hi = hi.max(sx);
        }
        // 2^−0.2·2^−0.2 = 0.758 to 2^0.4·2^0.2 = 1.516 in x.
        assert!(lo > 0.75 && lo < 0.80, "{lo}");
        assert!(hi > 1.45 && hi < 1.52, "{hi}");
        // A crop wider than the scaled image raises the factor to fit it plus 8 px.
        let (sx, _) = draw_scale(&cfg, &mut rng, (200, 200), [96, 192]);
        assert!(sx >= 1.0, "{sx}");
    }

    #[test]
    fn the_eraser_fills_with_the_mean_taken_before_filling() {
        let (ch, cw) = (2, 4);
        let n = ch * cw;
        let mut v: Vec<f32> = (0..3 * n).map(|i| (i % n) as f32 * 10.0).collect();
        erase(&mut v, ch, cw, &[(1, 0, 2, 2)]);
        // Mean of 0, 10, …, 70 = 35; columns 1–2 of both rows in every channel.
        for c in 0..3 {
            assert_eq!(
                &v[c * n..(c + 1) * n],
                &[0.0, 35.0, 35.0, 30.0, 40.0, 35.0, 35.0, 70.0]
            );
        }
    }

    #[test]
    fn eraser_rectangles_stay_inside_the_crop() {
        let cfg = AugmentConfig {
            eraser: 1.0,
            eraser_size: [10, 300],
            ..Default::default()
        };
        let mut rng = Rng::new(3);
        for _ in 0..500 {
            let r = draw_eraser(&cfg, &mut rng, 32, 48);
            assert!((1..=2).contains(&r.len()));
            for (x0, y0, w, h) in r {
                assert!(x0 + w <= 48 && y0 + h <= 32 && w >= 1 && h >= 1);
            }
        }
    }

    #[test]
    fn check_names_the_key() {
        let bad = AugmentConfig {
            scale: [0.4, -0.2],
            ..Default::default()
        };
        assert!(bad.check().unwrap_err().contains("augment.scale"));
        let bad = AugmentConfig {
            eraser: 1.5,
            ..Default::default()
        };
        assert!(bad.check().unwrap_err().contains("augment.eraser"));
    }
}
