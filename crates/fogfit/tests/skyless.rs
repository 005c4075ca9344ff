//! Foggy-only fits where no pixel is opaque: FlyingShapes rooms (floor, walls, boxes, 1–5 m,
//! no sky) and streets (sky at infinity) fogged by fogsynth with known β and airlight, with
//! sensor noise and JPEG; the reported 95 % intervals checked for their coverage.

use flyingshapes::scene::{SceneConfig, SceneKind};
use fogfit::{Fit, FitOptions, Method, Observation, fit};
use fogsynth::{FogOptions, FogParams, PairInput, fog_pair};
use stereo_io::seed::Rng;

/// A scene of `kind` fogged at β with airlight `a`, noise `sigma` and JPEG quality `jpeg`
/// (0: none); the foggy-only fit.
fn fitted(
    kind: SceneKind,
    size: (usize, usize),
    index: usize,
    beta: f64,
    a: [f32; 3],
    noise: f32,
    jpeg: u8,
) -> Fit {
    let mut cfg = SceneConfig::for_size(size.0, size.1);
    cfg.kinds = vec![kind];
    let p = flyingshapes::render_pair(&cfg, 77, index);
    let calib = flyingshapes::calibration(&cfg);
    let input = PairInput {
        left: &p.left,
        right: &p.right,
        disp_left: &p.disp_left,
        disp_right: Some(&p.disp_right),
        calib: &calib,
    };
    let f = fog_pair(
        &input,
        &FogParams { beta, airlight: a },
        &FogOptions::default(),
        0,
    )
    .unwrap();
    let mut left = f.left;
    let mut rng = Rng::new(index as u64 + 1000);
    if noise > 0.0 {
        for v in &mut left.data {
            *v = (*v + noise * rng.normal() as f32).clamp(0.0, 1.0);
        }
    }
    if jpeg > 0 {
        let r = flyingshapes::realism::Realism {
            jpeg,
            probability: 1.0,
            ..Default::default()
        };
        let mut other = left.clone();
        // Quality drawn in [jpeg, 95]: JPEG at least as lossy as `jpeg` allows.
        r.apply(&mut left, &mut other, &mut Rng::new(3));
    }
    let z: Vec<f32> = p
        .disp_left
        .data
        .iter()
        .map(|&d| {
            if d <= 0.0 {
                f32::INFINITY
            } else {
                calib.depth(d)
            }
        })
        .collect();
    let o = Observation {
        width: size.0,
        height: size.1,
        channels: 3,
        foggy: &left.data,
        clean: None,
        distance: &z,
    };
    fit(&o, &FitOptions::default()).unwrap()
}

fn err(f: &Fit, beta: f64, a: [f32; 3]) -> (f64, f32) {
    let ea = f
        .airlight
        .iter()
        .zip(a)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max);
    ((f.beta - beta).abs() / beta, ea)
}

/// The foggy-only fits of `scenes` rooms at each visibility: (β error, A error, β covered,
/// A covered, weak).
fn survey(
    kind: SceneKind,
    visibilities: &[f64],
    scenes: usize,
    noise: f32,
    jpeg: u8,
) -> Vec<(f64, f32, bool, bool, bool)> {
    let a = [0.8f32, 0.82, 0.85];
    let mut out = Vec::new();
    for &v in visibilities {
        let beta = 20f64.ln() / v;
        for i in 0..scenes {
            let f = fitted(kind, (160, 120), i, beta, a, noise, jpeg);
            assert_eq!(f.method, Method::FoggyOnly);
            let (eb, ea) = err(&f, beta, a);
            let covers_b = (f.beta_interval[0]..=f.beta_interval[1]).contains(&beta);
            let covers_a = f
                .airlight_interval
                .iter()
                .zip(a)
                .all(|([lo, hi], t)| (*lo - 1e-6..=*hi + 1e-6).contains(&t));
            eprintln!(
                "{kind:?} V {v} scene {i}: β err {:.1} %, A err {ea:.3}, covered {covers_b}/{covers_a}, {:?}",
                100.0 * eb,
                f.weak()
            );
            out.push((eb, ea, covers_b, covers_a, f.weak().is_some()));
        }
    }
    out
}

#[test]
fn with_sky_every_fit_not_marked_weak_is_accurate_and_intervals_cover_the_truth() {
    let r = survey(SceneKind::Street, &[20.0, 40.0, 80.0], 4, 0.0, 0);
    for (k, &(eb, ea, _, _, weak)) in r.iter().enumerate() {
        assert!(
            weak || (eb < 0.10 && ea < 0.05),
            "street fit {k}: β {eb:.3}, A {ea:.3}, not weak"
        );
    }
    let covered = r.iter().filter(|x| x.2).count();
    assert!(
        covered * 10 >= r.len() * 9,
        "β intervals covered the truth {covered}/{}",
        r.len()
    );
    // At least half of them are usable at all (the sky pins the airlight).
    assert!(r.iter().filter(|x| !x.4).count() * 2 >= r.len());
}

#[test]
fn without_sky_or_clean_image_the_fit_says_it_is_weak() {
    // Rooms 1–5 m deep at visibility 5–30 m, with noise and JPEG on some: the colours of the
    // back wall and the near boxes differ, the quantile curves disagree, and the intervals say
    // so. Measured: 19 of 20 noise-free fits weak (docs/real-fog.md); one is not, 50 % off.
    let mut r = survey(SceneKind::Indoor, &[5.0, 10.0, 20.0, 30.0], 3, 0.0, 0);
    r.extend(survey(SceneKind::Indoor, &[10.0], 2, 0.01, 60));
    let weak = r.iter().filter(|x| x.4).count();
    assert!(weak * 10 >= r.len() * 9, "weak {weak}/{}", r.len());
    let covered = r.iter().filter(|x| x.2).count();
    assert!(
        covered * 10 >= r.len() * 7,
        "β intervals covered the truth {covered}/{}",
        r.len()
    );
}
