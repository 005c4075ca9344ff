//! From disparity to transmission: depth per pixel (with the sky policy), the path length the
//! fog acts over, and the optical depth τ = ∫β along it for each β profile. T = exp(−τ).
//!
//! Coordinates are the left camera's (x right, y down, z forward); the right camera sits at
//! (B, 0, 0). A fog field fixed in these coordinates is seen identically from both views.

use crate::params::{BetaProfile, Distance, FogOptions, SkyPolicy};
use rayon::prelude::*;
use stereo_io::{Calibration, DisparityMap};

/// Where one view's camera is and how it projects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewGeometry {
    pub(crate) width: usize,
    pub(crate) height: usize,
    pub(crate) focal: f64,
    pub(crate) cx: f64,
    pub(crate) cy: f64,
    pub(crate) doffs: f64,
    pub(crate) baseline: f64,
    /// x of the camera centre in left-camera coordinates: 0 (left) or B (right).
    pub(crate) origin_x: f64,
}

impl ViewGeometry {
    fn new(c: &Calibration, width: usize, height: usize, right: bool) -> Self {
        let cx = if c.cx.is_finite() {
            c.cx
        } else {
            (width as f64 - 1.0) / 2.0
        };
        let cy = if c.cy.is_finite() {
            c.cy
        } else {
            (height as f64 - 1.0) / 2.0
        };
        ViewGeometry {
            width,
            height,
            focal: c.focal,
            // Middlebury's right principal point is cx0 + doffs.
            cx: if right { cx + c.doffs } else { cx },
            cy,
            doffs: c.doffs,
            baseline: c.baseline,
            origin_x: if right { c.baseline } else { 0.0 },
        }
    }

    /// The left view of a `width`×`height` px pair; an unset (NaN) principal point is the image
    /// centre.
    pub fn left(c: &Calibration, width: usize, height: usize) -> Self {
        Self::new(c, width, height, false)
    }

    /// The right view: camera centre at (B, 0, 0), principal point shifted by `doffs`.
    pub fn right(c: &Calibration, width: usize, height: usize) -> Self {
        Self::new(c, width, height, true)
    }

    /// Viewing direction through pixel (x, y), scaled to unit z.
    fn dir(&self, x: usize, y: usize) -> [f64; 3] {
        [
            (x as f64 - self.cx) / self.focal,
            (y as f64 - self.cy) / self.focal,
            1.0,
        ]
    }
}

/// Depth Z = f·B/(d + doffs) per pixel; invalid disparity (NaN, ≤ 0, inf) follows `sky`
/// (infinite depth, a fixed disparity, or the nearest valid depth).
pub fn depth_map(disp: &DisparityMap, geo: &ViewGeometry, sky: SkyPolicy) -> Vec<f32> {
    let fb = (geo.focal * geo.baseline) as f32;
    let doffs = geo.doffs as f32;
    let valid = |d: f32| d.is_finite() && d > 0.0;
    let mut z: Vec<f32> = disp
        .data
        .par_iter()
        .map(|&d| {
            if valid(d) {
                fb / (d + doffs)
            } else {
                match sky {
                    SkyPolicy::Clamp(c) => fb / (c + doffs),
                    SkyPolicy::Infinite | SkyPolicy::Nearest => f32::INFINITY,
                }
            }
        })
        .collect();
    if sky == SkyPolicy::Nearest {
        let mask: Vec<bool> = disp.data.iter().map(|&d| valid(d)).collect();
        imgproc::nearest_fill(&mut z, disp.width, disp.height, &mask);
    }
    z
}

/// Smooth 3-D value noise in [0, 1] on the integer lattice.
fn value_noise3(p: [f64; 3], salt: u64) -> f64 {
    let h = |x: i64, y: i64, z: i64| -> f64 {
        let mut v = (x as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
            ^ (y as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
            ^ (z as u64).wrapping_mul(0x1656_67B1_9E37_79F9)
            ^ salt;
        v ^= v >> 33;
        v = v.wrapping_mul(0xff51_afd7_ed55_8ccd);
        v ^= v >> 33;
        v = v.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
        v ^= v >> 33;
        (v >> 11) as f64 / (1u64 << 53) as f64
    };
    let f = p.map(f64::floor);
    let i = f.map(|v| v as i64);
    let s = [0, 1, 2].map(|k| {
        let t = p[k] - f[k];
        t * t * (3.0 - 2.0 * t)
    });
    let mut acc = 0.0;
    for dz in 0..2 {
        for dy in 0..2 {
            for dx in 0..2 {
                let w = (if dx == 1 { s[0] } else { 1.0 - s[0] })
                    * (if dy == 1 { s[1] } else { 1.0 - s[1] })
                    * (if dz == 1 { s[2] } else { 1.0 - s[2] });
                acc += w * h(i[0] + dx, i[1] + dy, i[2] + dz);
            }
        }
    }
    acc
}

/// Fractal noise in [−1, 1].
pub fn fbm3(p: [f64; 3], octaves: u32, salt: u64) -> f64 {
    let (mut sum, mut norm, mut amp, mut freq) = (0.0, 0.0, 1.0, 1.0);
    for o in 0..octaves {
        sum +=
            amp * (2.0 * value_noise3(p.map(|v| v * freq), salt.wrapping_add(u64::from(o))) - 1.0);
        norm += amp;
        amp *= 0.5;
        freq *= 2.0;
    }
    sum / norm
}

/// (1 − e^(−x)) / x, the mean of e^(−s·x) over s ∈ [0, 1]; 1 at x = 0.
fn mean_exp(x: f64) -> f64 {
    if x.abs() < 1e-12 {
        1.0
    } else {
        -(-x).exp_m1() / x
    }
}

/// Per-pixel transmission T = exp(−τ) for depth map `z` seen from `geo`.
/// `beta` is the homogeneous β, the ground-level β (height profile) or the mean β (noise).
pub fn transmission(
    z: &[f32],
    geo: &ViewGeometry,
    beta: f64,
    opts: &FogOptions,
    salt: u64,
) -> Vec<f32> {
    let (w, h) = (geo.width, geo.height);
    assert_eq!(z.len(), w * h);
    let mut t = vec![0f32; w * h];
    t.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        for (x, out) in row.iter_mut().enumerate() {
            let zz = f64::from(z[y * w + x]);
            let d = geo.dir(x, y);
            let dlen = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            // Path length per unit of depth for the chosen distance.
            let per_z = match opts.distance {
                Distance::Planar => 1.0,
                Distance::Ray => dlen,
            };
            let tau = optical_depth(zz, d, dlen, per_z, geo, beta, &opts.profile, salt);
            *out = (-tau).exp() as f32;
        }
    });
    t
}

#[allow(clippy::too_many_arguments)]
fn optical_depth(
    z: f64,
    d: [f64; 3],
    dlen: f64,
    per_z: f64,
    geo: &ViewGeometry,
    beta: f64,
    profile: &BetaProfile,
    salt: u64,
) -> f64 {
    if beta == 0.0 {
        return 0.0;
    }
    match *profile {
        BetaProfile::Homogeneous => beta * z * per_z,
        BetaProfile::Height {
            scale,
            camera_height,
            pitch_deg,
        } => {
            let (s, c) = pitch_deg.to_radians().sin_cos();
            // Height drop per unit depth along the ray (world "down" is (0, cos θ, sin θ)).
            let drop_per_z = d[1] * c + d[2] * s;
            // Both camera centres lie on the x axis, at the camera height.
            let b0 = beta * (-camera_height / scale).exp();
            if z.is_finite() {
                let rise = -drop_per_z * z;
                b0 * z * per_z * mean_exp(rise / scale)
            } else if drop_per_z < 0.0 {
                // A rising ray to infinity crosses a finite amount of fog.
                b0 * per_z * scale / -drop_per_z
            } else {
                f64::INFINITY
            }
        }
        BetaProfile::Noise {
            scale,
            amplitude,
            octaves,
            step,
        } => {
            if !z.is_finite() {
                return f64::INFINITY;
            }
            let ray_len = z * dlen;
            let n = ((ray_len / step).ceil() as usize).clamp(1, 100_000);
            let mut acc = 0.0;
            for i in 0..n {
                let sz = z * (i as f64 + 0.5) / n as f64;
                let p = [geo.origin_x + d[0] * sz, d[1] * sz, sz].map(|v| v / scale);
                acc += (1.0 + amplitude * fbm3(p, octaves, salt)).max(0.0);
            }
            beta * z * per_z * acc / n as f64
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geo() -> ViewGeometry {
        ViewGeometry {
            width: 3,
            height: 3,
            focal: 100.0,
            cx: 1.0,
            cy: 1.0,
            doffs: 0.0,
            baseline: 0.5,
            origin_x: 0.0,
        }
    }

    #[test]
    fn homogeneous_planar_and_ray_by_hand() {
        let g = geo();
        let z = vec![10.0f32; 9];
        let mut o = FogOptions::default();
        let t = transmission(&z, &g, 0.05, &o, 0);
        assert!((f64::from(t[4]) - (-0.5f64).exp()).abs() < 1e-7);
        assert_eq!(t[0], t[4], "planar depth: same T across the image");
        o.distance = Distance::Ray;
        let t = transmission(&z, &g, 0.05, &o, 0);
        let l = 10.0 * (1.0f64 + 2.0 / 1e4).sqrt();
        assert!((f64::from(t[0]) - (-0.05 * l).exp()).abs() < 1e-7);
    }

    #[test]
    fn height_profile_integrates_exactly() {
        let g = geo();
        // Pixel (1, 2) looks down by 1/100 per unit depth: from height 1.5 to 1.5 − 0.1 at z = 10.
        let z = vec![10.0f32; 9];
        let o = FogOptions {
            profile: BetaProfile::Height {
                scale: 2.0,
                camera_height: 1.5,
                pitch_deg: 0.0,
            },
            ..Default::default()
        };
        let t = transmission(&z, &g, 0.1, &o, 0);
        // Numerical integral of 0.1·exp(−h/2) over z ∈ [0, 10], h = 1.5 − z/100.
        let n = 100_000;
        let tau: f64 = (0..n)
            .map(|i| {
                let zz = 10.0 * (f64::from(i) + 0.5) / f64::from(n);
                0.1 * (-(1.5 - zz / 100.0) / 2.0).exp() * 10.0 / f64::from(n)
            })
            .sum();
        assert!(
            (f64::from(t[7]) - (-tau).exp()).abs() < 1e-6,
            "{} vs {}",
            t[7],
            (-tau).exp()
        );
        // Looking up at the sky (pixel row 0 rises 1/100 per unit depth): finite fog.
        let inf = vec![f32::INFINITY; 9];
        let t = transmission(&inf, &g, 0.1, &o, 0);
        let expect = (-(0.1 * (-0.75f64).exp() * 2.0 / 0.01)).exp();
        assert!((f64::from(t[1]) - expect).abs() < 1e-6);
        assert_eq!(t[4], 0.0, "horizontal ray to infinity: opaque");
    }

    #[test]
    fn noise_profile_averages_to_the_homogeneous_value_over_long_paths() {
        let g = geo();
        let z = vec![400.0f32; 9];
        let o = FogOptions {
            profile: BetaProfile::Noise {
                scale: 2.0,
                amplitude: 0.5,
                octaves: 3,
                step: 0.25,
            },
            ..Default::default()
        };
        let t = transmission(&z, &g, 0.01, &o, 7);
        let tau = -f64::from(t[4]).ln();
        assert!((tau - 4.0).abs() < 0.4, "{tau}");
        assert!(fbm3([0.3, 0.7, 1.1], 3, 1).abs() <= 1.0);
    }

    #[test]
    fn sky_policies() {
        let d = DisparityMap::from_vec(3, 1, vec![10.0, f32::NAN, -1.0]);
        let mut g = geo();
        g.width = 3;
        g.height = 1;
        let z = depth_map(&d, &g, SkyPolicy::Infinite);
        assert_eq!(z, vec![5.0, f32::INFINITY, f32::INFINITY]);
        let z = depth_map(&d, &g, SkyPolicy::Clamp(0.1));
        assert_eq!(z, vec![5.0, 500.0, 500.0]);
        let z = depth_map(&d, &g, SkyPolicy::Nearest);
        assert_eq!(z, vec![5.0, 5.0, 5.0]);
        g.doffs = 10.0;
        assert_eq!(depth_map(&d, &g, SkyPolicy::Infinite)[0], 2.5);
    }
}
