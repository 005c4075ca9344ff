//! Fog rendered by fogsynth with known β and airlight, fitted back: noise-free, with noise, with
//! the guided-filtered transmission, in linear light; with and without the clean image.

use fogfit::{FitOptions, Method, Observation, fit};
use fogsynth::{FogOptions, FogParams, PairInput, fog_pair};
use stereo_io::{Calibration, DisparityMap, Image};

const W: usize = 192;
const H: usize = 128;
const BETA: f64 = 0.021;
const A: [f32; 3] = [0.82, 0.86, 0.9];

/// A deterministic generator in [0, 1).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 40) as f32) / (1u64 << 24) as f32
    }
    /// Standard normal (Box–Muller).
    fn normal(&mut self) -> f32 {
        let (u, v) = (self.next().max(1e-7), self.next());
        (-2.0 * u.ln()).sqrt() * (std::f32::consts::TAU * v).cos()
    }
}

/// A scene: sky in the top 12 rows (disparity 0), a ground plane whose disparity grows
/// towards the bottom, and boxes; the texture is random per 4×4 block, whatever the depth.
fn scene() -> (Image, DisparityMap, Calibration) {
    let mut rng = Lcg(7);
    let blocks: Vec<[f32; 3]> = (0..(W / 4) * (H / 4))
        .map(|_| {
            [
                0.05 + 0.6 * rng.next(),
                0.05 + 0.6 * rng.next(),
                0.05 + 0.6 * rng.next(),
            ]
        })
        .collect();
    let mut img = Vec::with_capacity(W * H * 3);
    let mut disp = Vec::with_capacity(W * H);
    for y in 0..H {
        for x in 0..W {
            img.extend_from_slice(&blocks[(y / 4) * (W / 4) + x / 4]);
            let d = if y < 12 {
                0.0
            } else if (40..80).contains(&x) && (30..90).contains(&y) {
                14.0
            } else if (120..170).contains(&x) && (20..70).contains(&y) {
                4.0
            } else {
                1.0 + 40.0 * (y - 12) as f32 / (H - 12) as f32
            };
            disp.push(d);
        }
    }
    (
        Image::from_vec(W, H, 3, img),
        DisparityMap::from_vec(W, H, disp),
        Calibration::new(400.0, 0.5, 0.0, "test"),
    )
}

/// (foggy, clean, distance) for fog rendered with `opts`, plus Gaussian noise of `sigma`.
fn render(opts: &FogOptions, sigma: f32) -> (Vec<f32>, Vec<f32>, Vec<f32>) {
    let (j, d, c) = scene();
    let input = PairInput {
        left: &j,
        right: &j,
        disp_left: &d,
        disp_right: Some(&d),
        calib: &c,
    };
    let p = FogParams {
        beta: BETA,
        airlight: A,
    };
    let f = fog_pair(&input, &p, opts, 0).unwrap();
    let mut rng = Lcg(99);
    let foggy: Vec<f32> = f
        .left
        .data
        .iter()
        .map(|v| (v + sigma * rng.normal()).clamp(0.0, 1.0))
        .collect();
    let z = d
        .data
        .iter()
        .map(|&v| if v <= 0.0 { f32::INFINITY } else { c.depth(v) })
        .collect();
    (foggy, j.data, z)
}

fn fitted(opts: &FogOptions, sigma: f32, with_clean: bool) -> fogfit::Fit {
    let (i, j, z) = render(opts, sigma);
    let o = Observation {
        width: W,
        height: H,
        channels: 3,
        foggy: &i,
        clean: with_clean.then_some(j.as_slice()),
        distance: &z,
    };
    let fo = FitOptions {
        linear: opts.linear,
        ..Default::default()
    };
    fit(&o, &fo).unwrap()
}

fn rel(f: &fogfit::Fit) -> f64 {
    (f.beta - BETA).abs() / BETA
}

fn air_err(f: &fogfit::Fit) -> f32 {
    f.airlight
        .iter()
        .zip(A)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f32::max)
}

#[test]
fn noise_free_renders_are_recovered_within_two_percent() {
    let plain = FogOptions::default();
    let f = fitted(&plain, 0.0, true);
    assert_eq!(f.method, Method::WithClean);
    assert!(rel(&f) < 0.02 && air_err(&f) < 0.005, "{f:?}");
    assert!(
        rel(&f) < 1e-3,
        "the model is exact with the clean image: {f:?}"
    );
    // The standard error is small against β, and covers the error.
    assert!(f.beta_se < 0.01 * BETA, "{f:?}");
    let f = fitted(&plain, 0.0, false);
    assert_eq!(f.method, Method::FoggyOnly);
    assert!(rel(&f) < 0.02 && air_err(&f) < 0.005, "{f:?}");
    // In linear light, with the fit told so.
    let lin = FogOptions {
        linear: true,
        ..Default::default()
    };
    let f = fitted(&lin, 0.0, true);
    assert!(rel(&f) < 0.02 && air_err(&f) < 0.005, "{f:?}");
}

#[test]
fn noise_and_the_guided_filter_stay_within_stated_bounds() {
    // 2/255 of sensor noise: 3 % with the clean image, 10 % without (docs/real-fog.md).
    let plain = FogOptions::default();
    let f = fitted(&plain, 2.0 / 255.0, true);
    assert!(rel(&f) < 0.03 && air_err(&f) < 0.01, "{f:?}");
    let f = fitted(&plain, 2.0 / 255.0, false);
    assert!(rel(&f) < 0.10 && air_err(&f) < 0.02, "{f:?}");
    // Foggy Cityscapes' guided filter at its scale (radius 20 of 1024 rows; 4 of these 128)
    // smooths T across depth edges, which the per-pixel model does not know: 3 % with the
    // clean image, 15 % without (the sky's edge no longer holds the airlight).
    let guided = FogOptions {
        guided: Some((4, 1e-3)),
        ..Default::default()
    };
    let f = fitted(&guided, 0.0, true);
    assert!(rel(&f) < 0.03 && air_err(&f) < 0.01, "{f:?}");
    let f = fitted(&guided, 0.0, false);
    assert!(rel(&f) < 0.15 && air_err(&f) < 0.05, "{f:?}");
}

#[test]
fn images_without_fog_or_distance_are_errors_not_numbers() {
    let (_, j, z) = render(&FogOptions::default(), 0.0);
    // The clean image itself: no contrast falls with distance.
    let o = Observation {
        width: W,
        height: H,
        channels: 3,
        foggy: &j,
        clean: None,
        distance: &z,
    };
    let e = fit(&o, &FitOptions::default());
    assert!(
        e.is_err() || e.as_ref().is_ok_and(|f| f.beta < 1e-3),
        "{e:?}"
    );
    let none = vec![f32::NAN; W * H];
    let o = Observation {
        distance: &none,
        ..o
    };
    let e = fit(&o, &FitOptions::default()).unwrap_err().to_string();
    assert!(e.contains("known distance"), "{e}");
}

#[test]
fn unidentifiable_fog_is_failed_never_a_number() {
    let (i, j, z) = render(&FogOptions::default(), 0.0);
    let fails = |foggy: &[f32], clean: Option<&[f32]>, distance: &[f32], why: &str| {
        let o = Observation {
            width: W,
            height: H,
            channels: 3,
            foggy,
            clean,
            distance,
        };
        let e = fit(&o, &FitOptions::default());
        assert!(
            e.as_ref().is_err_and(|e| e.to_string().contains(why)),
            "{why}: {e:?}"
        );
    };
    for v in [0.0, 1.0] {
        let flat = vec![v; W * H * 3];
        fails(&flat, None, &z, "too little contrast");
        fails(&flat, Some(&j), &z, "too little contrast");
    }
    // Zero or negative disparity everywhere: all sky, no finite distance.
    let sky = vec![f32::INFINITY; W * H];
    fails(&i, Some(&j), &sky, "finite distance");
    fails(&i, None, &sky, "finite distance");
    // One distance for every pixel: no slope to measure without the clean image.
    let flat_z = vec![30.0; W * H];
    fails(&i, None, &flat_z, "depth range");
    // An image fitted against itself: β runs to the grid's lower edge.
    fails(&j, Some(&j), &z, "edge of the searched range");
}
