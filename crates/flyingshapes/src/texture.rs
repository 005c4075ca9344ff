//! Procedural textures evaluated in a surface's own 2-D coordinates, so a surface point has the
//! same colour seen from either camera. Each texture is band-limited by a footprint argument
//! (world size of one pixel at that point): detail finer than ~2 pixels fades to its mean, which
//! keeps the images free of aliasing that would break photometric consistency.

/// An integer hash (the 64-bit finaliser of MurmurHash3) mapped to [0, 1).
fn hash2(ix: i64, iy: i64, salt: u64) -> f64 {
    let mut h = (ix as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (iy as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ salt.wrapping_mul(0x1656_67B1_9E37_79F9);
    h ^= h >> 33;
    h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
    h ^= h >> 33;
    h = h.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
    h ^= h >> 33;
    (h >> 11) as f64 / (1u64 << 53) as f64
}

fn smooth(t: f64) -> f64 {
    t * t * (3.0 - 2.0 * t)
}

/// Value noise on the integer lattice with smoothstep interpolation, in [0, 1].
pub fn value_noise(x: f64, y: f64, salt: u64) -> f64 {
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (smooth(x - x0), smooth(y - y0));
    let (ix, iy) = (x0 as i64, y0 as i64);
    let a = hash2(ix, iy, salt);
    let b = hash2(ix + 1, iy, salt);
    let c = hash2(ix, iy + 1, salt);
    let d = hash2(ix + 1, iy + 1, salt);
    let top = a + (b - a) * fx;
    let bot = c + (d - c) * fx;
    top + (bot - top) * fy
}

/// Weight of a feature of wavelength `period` seen with pixel footprint `footprint`: 1 when the
/// feature spans ≥ 4 pixels, fading to 0 at 2 pixels.
fn band(period: f64, footprint: f64) -> f64 {
    let px = period / footprint.max(1e-12);
    ((px - 2.0) / 2.0).clamp(0.0, 1.0)
}

/// Which pattern a surface carries.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Pattern {
    /// Fractal value noise (4 octaves).
    Noise,
    /// Smooth sinusoidal stripes at an angle.
    Stripes {
        /// Direction in radians, from the s axis, across which the stripes vary.
        angle: f64,
    },
    /// Smooth checkerboard (product of sines).
    Checker,
    /// A photograph of the scene's [`PhotoBank`](crate::photo::PhotoBank), rotated and shifted;
    /// `period` is the world size of one photo pixel and `color_a` a per-channel gain.
    Photo {
        /// Which photo of the bank.
        index: usize,
        /// Rotation of the photo's axes from the surface's (s, t) axes, radians.
        angle: f64,
        /// Photo pixel at (s, t) = (0, 0).
        offset: [f64; 2],
    },
}

/// A texture: pattern, base wavelength (world units), two colours, and a salt for the noise.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// Pattern whose value (0…1) blends `color_a` into `color_b`.
    pub pattern: Pattern,
    /// Base wavelength of the pattern in world units.
    pub period: f64,
    /// Colour at pattern value 0, RGB in 0…1.
    pub color_a: [f64; 3],
    /// Colour at pattern value 1, RGB in 0…1.
    pub color_b: [f64; 3],
    /// Seed of the noise, so textures of different surfaces differ.
    pub salt: u64,
    /// Amplitude of fine noise added on top of stripes/checker, so no patch is ambiguous.
    pub grain: f64,
}

impl Texture {
    /// Blend factor in [0, 1] at surface coordinates (s, t).
    fn value(&self, s: f64, t: f64, footprint: f64) -> f64 {
        let p = self.period;
        // Stripes and checkers are domain-warped by slow noise (wavelength 3 periods), so they
        // look regular but no two periods are alike: matching stays possible, if not trivial.
        let (s, t) = match self.pattern {
            Pattern::Noise | Pattern::Photo { .. } => (s, t),
            _ => {
                let q = 3.0 * p;
                let ws = value_noise(s / q, t / q, self.salt ^ 0x5151) - 0.5;
                let wt = value_noise(s / q + 17.3, t / q - 4.1, self.salt ^ 0x7373) - 0.5;
                (s + 0.8 * p * ws, t + 0.8 * p * wt)
            }
        };
        let base = match self.pattern {
            Pattern::Noise => {
                let (mut sum, mut norm, mut amp, mut per) = (0.0, 0.0, 1.0, p);
                for o in 0..4 {
                    let w = band(per, footprint) * amp;
                    sum += w * (value_noise(s / per, t / per, self.salt + o) - 0.5);
                    norm += amp;
                    amp *= 0.55;
                    per *= 0.5;
                }
                0.5 + sum / norm * 1.6
            }
            Pattern::Stripes { angle } => {
                let u = s * angle.cos() + t * angle.sin();
                let w = band(p, footprint);
                0.5 + 0.5 * w * (std::f64::consts::TAU * u / p).sin()
            }
            Pattern::Checker => {
                let w = band(p, footprint);
                let k = std::f64::consts::PI / p;
                let v = (k * s).sin() * (k * t).sin();
                0.5 + 0.5 * w * (v * 3.0).tanh()
            }
            // Photos are coloured by `color`, never blended.
            Pattern::Photo { .. } => 0.0,
        };
        let fine = if self.grain > 0.0 {
            let q = p * 0.25;
            band(q, footprint) * self.grain * (value_noise(s / q, t / q, self.salt ^ 0xABCD) - 0.5)
        } else {
            0.0
        };
        (base + fine).clamp(0.0, 1.0)
    }

    /// Linear-RGB-ish colour in [0, 1] at (s, t); photo textures read `photos` (a photo
    /// texture without its bank shows its mean gain as a flat grey).
    pub fn color(
        &self,
        s: f64,
        t: f64,
        footprint: f64,
        photos: Option<&crate::photo::PhotoBank>,
    ) -> [f64; 3] {
        if let Pattern::Photo {
            index,
            angle,
            offset,
        } = self.pattern
        {
            let Some(bank) = photos else {
                return self.color_a.map(|g| (0.5 * g).clamp(0.0, 1.0));
            };
            let (sn, cs) = angle.sin_cos();
            let (u, v) = (cs * s + sn * t, -sn * s + cs * t);
            let c = bank.photo(index).sample(
                u / self.period + offset[0],
                v / self.period + offset[1],
                footprint / self.period,
            );
            return std::array::from_fn(|k| (c[k] * self.color_a[k]).clamp(0.0, 1.0));
        }
        let v = self.value(s, t, footprint);
        std::array::from_fn(|c| self.color_a[c] + (self.color_b[c] - self.color_a[c]) * v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_is_continuous_and_bounded() {
        let mut prev = value_noise(0.0, 0.3, 1);
        for i in 1..1000 {
            let v = value_noise(f64::from(i) * 0.01, 0.3, 1);
            assert!((0.0..=1.0).contains(&v));
            assert!((v - prev).abs() < 0.05, "jump at {i}");
            prev = v;
        }
        assert_eq!(value_noise(3.0, 4.0, 9), hash2(3, 4, 9));
    }

    #[test]
    fn detail_below_two_pixels_fades_to_the_mean() {
        let t = Texture {
            pattern: Pattern::Stripes { angle: 0.0 },
            period: 1.0,
            color_a: [0.0; 3],
            color_b: [1.0; 3],
            salt: 1,
            grain: 0.0,
        };
        let spread = |footprint: f64| {
            let v: Vec<f64> = (0..400)
                .map(|i| t.color(f64::from(i) * 0.037, 0.3, footprint, None)[0])
                .collect();
            let m = v.iter().sum::<f64>() / v.len() as f64;
            (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
        };
        assert_eq!(spread(0.6), 0.0, "period 1.67 px: blurred away");
        assert!(
            spread(0.1) > 0.3,
            "period 10 px: full contrast ({})",
            spread(0.1)
        );
    }
}
