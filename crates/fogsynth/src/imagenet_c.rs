//! ImageNet-C's fog (Hendrycks & Dietterich 2019), as the `imagecorruptions` 1.1.2 package
//! computes it: a diamond-square plasma fractal added to the image and the contrast squeezed.
//! It ignores depth, so it is the contrast to physically based fog: the corruption every other
//! robustness benchmark uses.
//!
//! Byte-identical to `np.random.seed(seed); corrupt(image, corruption_name='fog',
//! severity=s)`: numpy's legacy MT19937 seeded by `init_genrand(seed)`, its 53-bit doubles,
//! `uniform(-w, w)` as `-w + 2w·u` in C order, the fractal's float64 arithmetic in numpy's
//! order, and `np.uint8`'s truncation (tested against the package in tests/cli_imagenet_c.rs).

/// The fog's `(c0, wibble decay)` per severity 1–5 (`imagecorruptions.corruptions.fog`).
pub const SEVERITIES: [(f64, f64); 5] =
    [(1.5, 2.0), (2.0, 2.0), (2.5, 1.7), (2.5, 1.5), (3.0, 1.4)];

/// Why an image cannot be fogged the ImageNet-C way.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ImagenetCError {
    /// Severity outside 1–5.
    #[error("ImageNet-C severity {0}: must be 1, 2, 3, 4 or 5")]
    Severity(u32),
    /// The package refuses images under 32 pixels a side.
    #[error("ImageNet-C fog needs at least 32×32 pixels, the image is {0}×{1}")]
    TooSmall(usize, usize),
    /// The seed does not fit numpy's 32-bit legacy seed.
    #[error("seed {0}: numpy's legacy seed is at most 2^32 − 1")]
    Seed(u64),
}

/// numpy's legacy `RandomState` generator (MT19937).
struct Mt19937 {
    key: [u32; 624],
    pos: usize,
}

impl Mt19937 {
    /// `mt19937_seed`: Knuth's initialisation, as `np.random.seed(int)` does.
    fn new(seed: u32) -> Self {
        let mut key = [0u32; 624];
        key[0] = seed;
        for i in 1..624 {
            let prev = key[i - 1];
            key[i] = 1_812_433_253u32
                .wrapping_mul(prev ^ (prev >> 30))
                .wrapping_add(i as u32);
        }
        Mt19937 { key, pos: 624 }
    }

    fn regenerate(&mut self) {
        const UPPER: u32 = 0x8000_0000;
        const LOWER: u32 = 0x7fff_ffff;
        const MATRIX: u32 = 0x9908_b0df;
        for i in 0..624 {
            let y = (self.key[i] & UPPER) | (self.key[(i + 1) % 624] & LOWER);
            let mut v = self.key[(i + 397) % 624] ^ (y >> 1);
            if y & 1 == 1 {
                v ^= MATRIX;
            }
            self.key[i] = v;
        }
        self.pos = 0;
    }

    fn next_u32(&mut self) -> u32 {
        if self.pos == 624 {
            self.regenerate();
        }
        let mut y = self.key[self.pos];
        self.pos += 1;
        y ^= y >> 11;
        y ^= (y << 7) & 0x9d2c_5680;
        y ^= (y << 15) & 0xefc6_0000;
        y ^ (y >> 18)
    }

    /// `mt19937_next_double`: 53 random bits in [0, 1).
    fn next_f64(&mut self) -> f64 {
        let a = f64::from(self.next_u32() >> 5);
        let b = f64::from(self.next_u32() >> 6);
        (a * 67_108_864.0 + b) / 9_007_199_254_740_992.0
    }
}

/// A square float64 map, row-major.
struct Map {
    n: usize,
    v: Vec<f64>,
}

impl Map {
    /// The strided sub-grid `[r0::step, c0::step]`, copied (numpy's views, read before any
    /// write that could alias them).
    fn grid(&self, r0: usize, c0: usize, step: usize) -> (usize, Vec<f64>) {
        let k = (self.n - r0)
            .div_ceil(step)
            .min((self.n - c0).div_ceil(step));
        let mut out = Vec::with_capacity(k * k);
        for i in 0..k {
            for j in 0..k {
                out.push(self.v[(r0 + i * step) * self.n + c0 + j * step]);
            }
        }
        (k, out)
    }

    fn put(&mut self, r0: usize, c0: usize, step: usize, k: usize, vals: &[f64]) {
        for i in 0..k {
            for j in 0..k {
                self.v[(r0 + i * step) * self.n + c0 + j * step] = vals[i * k + j];
            }
        }
    }
}

/// `np.roll(a, shift, axis)` of a k×k array: out[i, j] = a[i − shift, j] (axis 0).
fn roll(a: &[f64], k: usize, shift: isize, axis: usize) -> Vec<f64> {
    let m = k as isize;
    let mut out = vec![0.0; k * k];
    for i in 0..k {
        for j in 0..k {
            let (si, sj) = if axis == 0 {
                (((i as isize - shift).rem_euclid(m)) as usize, j)
            } else {
                (i, ((j as isize - shift).rem_euclid(m)) as usize)
            };
            out[i * k + j] = a[si * k + sj];
        }
    }
    out
}

fn add(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x + y).collect()
}

/// `array / 4 + wibble * np.random.uniform(-wibble, wibble, array.shape)`.
fn wibbled_mean(a: &[f64], wibble: f64, rng: &mut Mt19937) -> Vec<f64> {
    let (low, range) = (-wibble, wibble - -wibble);
    a.iter()
        .map(|&x| x / 4.0 + wibble * (low + range * rng.next_f64()))
        .collect()
}

/// `plasma_fractal(mapsize, wibbledecay)`: a `mapsize`² map in [0, 1] (mapsize a power of 2).
fn plasma_fractal(mapsize: usize, decay: f64, rng: &mut Mt19937) -> Vec<f64> {
    let mut m = Map {
        n: mapsize,
        v: vec![0.0; mapsize * mapsize],
    };
    let mut step = mapsize;
    let mut wibble = 100.0f64;
    while step >= 2 {
        let h = step / 2;
        // Squares: the mean of each square's corners.
        let (k, corner) = m.grid(0, 0, step);
        let mut acc = add(&corner, &roll(&corner, k, -1, 0));
        acc = add(&acc, &roll(&acc, k, -1, 1));
        let sq = wibbled_mean(&acc, wibble, rng);
        m.put(h, h, step, k, &sq);
        // Diamonds: the means of the centres and corners around each edge midpoint.
        let (_, dr) = m.grid(h, h, step);
        let (_, ul) = m.grid(0, 0, step);
        let lt = add(
            &add(&dr, &roll(&dr, k, 1, 0)),
            &add(&ul, &roll(&ul, k, -1, 1)),
        );
        let top = wibbled_mean(&lt, wibble, rng);
        m.put(0, h, step, k, &top);
        let tt = add(
            &add(&dr, &roll(&dr, k, 1, 1)),
            &add(&ul, &roll(&ul, k, -1, 0)),
        );
        let left = wibbled_mean(&tt, wibble, rng);
        m.put(h, 0, step, k, &left);
        step /= 2;
        wibble /= decay;
    }
    let min = m.v.iter().copied().fold(f64::INFINITY, f64::min);
    m.v.iter_mut().for_each(|x| *x -= min);
    let max = m.v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    m.v.iter_mut().for_each(|x| *x /= max);
    m.v
}

/// ImageNet-C fog of an 8-bit RGB image (`width × height × 3`, interleaved) at `severity`
/// with numpy seed `seed`; the fractal is the same for every channel (and for both views of a
/// pair given the same seed: a fog in screen space, not in the scene).
pub fn fog_rgb8(
    rgb: &[u8],
    width: usize,
    height: usize,
    severity: u32,
    seed: u64,
) -> Result<Vec<u8>, ImagenetCError> {
    let (c0, decay) = match severity {
        1..=5 => SEVERITIES[severity as usize - 1],
        s => return Err(ImagenetCError::Severity(s)),
    };
    if width < 32 || height < 32 {
        return Err(ImagenetCError::TooSmall(width, height));
    }
    let seed = u32::try_from(seed).map_err(|_| ImagenetCError::Seed(seed))?;
    assert_eq!(rgb.len(), width * height * 3, "an RGB8 buffer");
    // `next_power_of_2(max(H, W, 3))`.
    let map_size = width.max(height).max(3).next_power_of_two();
    let mut rng = Mt19937::new(seed);
    let plasma = plasma_fractal(map_size, decay, &mut rng);
    let max_val = rgb
        .iter()
        .map(|&v| f64::from(v) / 255.0)
        .fold(0.0, f64::max);
    let mut out = Vec::with_capacity(rgb.len());
    for y in 0..height {
        for x in 0..width {
            let add = c0 * plasma[y * map_size + x];
            for c in 0..3 {
                let v = f64::from(rgb[(y * width + x) * 3 + c]) / 255.0 + add;
                let v = (v * max_val / (max_val + c0)).clamp(0.0, 1.0) * 255.0;
                // `np.uint8` of a float in [0, 255] truncates.
                out.push(v as u8);
            }
        }
    }
    Ok(out)
}

/// [`fog_rgb8`] of a float image (quantised to 8 bits first, as the package takes uint8; grey
/// images are stacked to three channels as `corrupt` does).
pub fn fog_image(
    img: &stereo_io::Image,
    severity: u32,
    seed: u64,
) -> Result<stereo_io::Image, ImagenetCError> {
    let out = fog_rgb8(&img.to_rgb8(), img.width, img.height, severity, seed)?;
    Ok(stereo_io::Image::from_rgb8(img.width, img.height, &out))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_generator_is_numpys_mt19937() {
        // The reference MT19937's first outputs for init_genrand(5489).
        let mut m = Mt19937::new(5489);
        assert_eq!((m.next_u32(), m.next_u32()), (3_499_211_612, 581_869_302));
        // np.random.seed(0); np.random.random() prints 0.5488135039273248.
        assert_eq!(Mt19937::new(0).next_f64(), 0.548_813_503_927_324_8);
    }

    #[test]
    fn the_fractal_spans_zero_to_one() {
        let p = plasma_fractal(64, 2.0, &mut Mt19937::new(3));
        let (lo, hi) = p
            .iter()
            .fold((f64::INFINITY, 0f64), |(a, b), &v| (a.min(v), b.max(v)));
        assert_eq!((lo, hi), (0.0, 1.0));
    }

    #[test]
    fn fog_never_exceeds_the_image_maximum_and_refuses_bad_input() {
        let img = vec![20u8; 64 * 40 * 3];
        let out = fog_rgb8(&img, 64, 40, 3, 1).unwrap();
        // max_val = 20/255; every pixel becomes (20/255 + c0·p)·max_val/(max_val + c0) ≤ max_val.
        assert!(out.iter().all(|&v| v <= 20));
        assert_eq!(
            fog_rgb8(&img, 64, 40, 6, 1),
            Err(ImagenetCError::Severity(6))
        );
        assert_eq!(
            fog_rgb8(&vec![0; 31 * 40 * 3], 31, 40, 1, 1),
            Err(ImagenetCError::TooSmall(31, 40))
        );
        assert_eq!(
            fog_rgb8(&img, 64, 40, 1, 1 << 33),
            Err(ImagenetCError::Seed(1 << 33))
        );
    }
}
