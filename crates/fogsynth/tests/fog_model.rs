//! The fog model against hand-computed pixels, and stereo consistency on FlyingShapes, where
//! both views' disparities and occlusions are exact.

use flyingshapes::scene::SceneConfig;
use fogsynth::params::{BetaProfile, Distance, FogOptions, FogParams};
use fogsynth::transmission::{ViewGeometry, depth_map, transmission};
use fogsynth::warp::warp_left_to_right;
use fogsynth::{PairInput, RightDisparity, fog_pair};
use stereo_io::image::quantize8;
use stereo_io::{Calibration, DisparityMap, Image};

fn uniform_pair(w: usize, h: usize, j: f32, d: f32) -> (Image, DisparityMap) {
    (
        Image::from_vec(w, h, 3, vec![j; w * h * 3]),
        DisparityMap::from_vec(w, h, vec![d; w * h]),
    )
}

#[test]
fn one_pixel_by_hand() {
    // d = 10 px, f = 100 px, B = 0.5 m → Z = 5 m; β = 0.1 → T = e^−0.5.
    let (img, d) = uniform_pair(4, 3, 0.4, 10.0);
    let calib = Calibration::new(100.0, 0.5, 0.0, "hand");
    let p = FogParams {
        beta: 0.1,
        airlight: [0.9; 3],
    };
    let out = fog_pair(
        &PairInput {
            left: &img,
            right: &img,
            disp_left: &d,
            disp_right: Some(&d),
            calib: &calib,
        },
        &p,
        &FogOptions::default(),
        0,
    )
    .unwrap();
    let t = (-0.5f64).exp();
    let want = 0.4 * t + 0.9 * (1.0 - t); // 0.596735…
    assert!((f64::from(out.left.data[0]) - want).abs() < 1e-6);
    assert_eq!(quantize8(out.left.data[0]), 152);
    assert!((f64::from(out.t_left[5]) - t).abs() < 1e-7);
}

#[test]
fn zero_beta_is_identity_and_huge_beta_is_airlight() {
    let pair = flyingshapes::render_pair(&SceneConfig::for_size(64, 48), 1, 0);
    let calib = flyingshapes::calibration(&SceneConfig::for_size(64, 48));
    let input = PairInput {
        left: &pair.left,
        right: &pair.right,
        disp_left: &pair.disp_left,
        disp_right: Some(&pair.disp_right),
        calib: &calib,
    };
    let clear = fog_pair(
        &input,
        &FogParams {
            beta: 0.0,
            airlight: [0.7; 3],
        },
        &FogOptions::default(),
        0,
    )
    .unwrap();
    assert_eq!(clear.left.data, pair.left.data);
    assert_eq!(clear.right.data, pair.right.data);
    let opaque = fog_pair(
        &input,
        &FogParams {
            beta: 1e6,
            airlight: [0.2, 0.5, 0.7],
        },
        &FogOptions::default(),
        0,
    )
    .unwrap();
    for px in opaque.left.data.chunks_exact(3) {
        assert_eq!(px, [0.2, 0.5, 0.7]);
    }
}

#[test]
fn a_scene_point_gets_the_same_transmission_in_both_views() {
    let cfg = SceneConfig::for_size(192, 128);
    let calib = flyingshapes::calibration(&cfg);
    // Planar depth is the same for both views, so homogeneous and height fog give exactly the
    // same T; a noise field fixed in the world is crossed along slightly different rays (the
    // cameras are B apart), so T agrees closely when the field varies slowly relative to B, and
    // not at all if each view drew its own field (the last case must fail the bound).
    let height = BetaProfile::Height {
        scale: 0.5,
        camera_height: cfg.camera_height(),
        pitch_deg: 0.0,
    };
    let noise = BetaProfile::Noise {
        scale: 4.0,
        amplitude: 0.8,
        octaves: 2,
        step: 0.02,
    };
    for (profile, right_salt, tol, must_hold) in [
        (BetaProfile::Homogeneous, 9, 1e-4, true),
        (height, 9, 1e-4, true),
        (noise, 9, 0.01, true),
        (noise, 10, 0.01, false),
    ] {
        let opts = FogOptions {
            profile,
            distance: Distance::Planar,
            ..Default::default()
        };
        let pair = flyingshapes::render_pair(&cfg, 4, 1);
        let (w, h) = (cfg.width, cfg.height);
        let gl = ViewGeometry::left(&calib, w, h);
        let gr = ViewGeometry::right(&calib, w, h);
        let tl = transmission(
            &depth_map(&pair.disp_left, &gl, opts.sky),
            &gl,
            0.3,
            &opts,
            9,
        );
        let tr = transmission(
            &depth_map(&pair.disp_right, &gr, opts.sky),
            &gr,
            0.3,
            &opts,
            right_salt,
        );
        let mut diffs = Vec::new();
        for y in 0..h {
            for x in 1..w - 1 {
                let i = y * w + x;
                let d = pair.disp_left.data[i];
                if pair.occ_left[i]
                    || (pair.disp_left.data[i - 1] - d).abs() > 0.2
                    || (pair.disp_left.data[i + 1] - d).abs() > 0.2
                {
                    continue;
                }
                let xr = (x as f32 - d).round() as usize;
                // Compare at the right pixel whose disparity says it is the same point.
                if (pair.disp_right.data[y * w + xr] - d).abs() > 0.2 {
                    continue;
                }
                diffs.push((tl[i] - tr[y * w + xr]).abs());
            }
        }
        diffs.sort_by(f32::total_cmp);
        let p99 = diffs[diffs.len() * 99 / 100];
        assert!(diffs.len() > 10_000, "{profile:?}: {} pixels", diffs.len());
        assert_eq!(
            p99 < tol,
            must_hold,
            "{profile:?} salt {right_salt}: p99 |ΔT| = {p99}"
        );
    }
}

#[test]
fn forward_warp_recovers_the_right_disparity() {
    let cfg = SceneConfig::for_size(256, 160);
    let (mut good, mut total) = (0usize, 0usize);
    for index in 0..3 {
        let pair = flyingshapes::render_pair(&cfg, 21, index);
        let warped = warp_left_to_right(&pair.disp_left);
        for (i, (&wv, &gt)) in warped.data.iter().zip(&pair.disp_right.data).enumerate() {
            // Pixels of the right view that the left camera also sees.
            if pair.occ_right[i] {
                continue;
            }
            total += 1;
            if (wv - gt).abs() <= 0.5 {
                good += 1;
            }
        }
    }
    let frac = good as f64 / total as f64;
    assert!(
        frac > 0.98,
        "warped right disparity within 0.5 px on {frac:.4} of visible pixels"
    );
}

#[test]
fn missing_right_disparity_is_warped_and_reported() {
    let cfg = SceneConfig::for_size(96, 64);
    let pair = flyingshapes::render_pair(&cfg, 2, 0);
    let calib = flyingshapes::calibration(&cfg);
    let out = fog_pair(
        &PairInput {
            left: &pair.left,
            right: &pair.right,
            disp_left: &pair.disp_left,
            disp_right: None,
            calib: &calib,
        },
        &FogParams {
            beta: 0.5,
            airlight: [1.0; 3],
        },
        &FogOptions::default(),
        0,
    )
    .unwrap();
    assert_eq!(out.right_source, RightDisparity::Warped);
}

#[test]
fn guided_and_linear_options_behave() {
    let cfg = SceneConfig::for_size(96, 64);
    let pair = flyingshapes::render_pair(&cfg, 3, 0);
    let calib = flyingshapes::calibration(&cfg);
    let input = PairInput {
        left: &pair.left,
        right: &pair.right,
        disp_left: &pair.disp_left,
        disp_right: Some(&pair.disp_right),
        calib: &calib,
    };
    let p = FogParams {
        beta: 0.4,
        airlight: [1.0; 3],
    };
    let plain = fog_pair(&input, &p, &FogOptions::default(), 0).unwrap();
    let guided = fog_pair(
        &input,
        &p,
        &FogOptions {
            guided: Some((4, 1e-3)),
            ..Default::default()
        },
        0,
    )
    .unwrap();
    assert!(guided.t_left.iter().all(|t| (0.0..=1.0).contains(t)));
    let moved = plain
        .t_left
        .iter()
        .zip(&guided.t_left)
        .filter(|(a, b)| (*a - *b).abs() > 1e-3)
        .count();
    assert!(moved > 0, "the guided filter changes T near edges");
    // Linear light: a mid-grey blended half-way with white is brighter than the sRGB blend.
    let (img, d) = uniform_pair(2, 2, 0.5, 1.0);
    let c = Calibration::new(1.0, 1.0, 0.0, "t");
    let half = FogParams {
        beta: std::f64::consts::LN_2,
        airlight: [1.0; 3],
    };
    let i = PairInput {
        left: &img,
        right: &img,
        disp_left: &d,
        disp_right: Some(&d),
        calib: &c,
    };
    let srgb = fog_pair(&i, &half, &FogOptions::default(), 0).unwrap();
    let lin = fog_pair(
        &i,
        &half,
        &FogOptions {
            linear: true,
            ..Default::default()
        },
        0,
    )
    .unwrap();
    assert!((srgb.left.data[0] - 0.75).abs() < 1e-6);
    assert!(lin.left.data[0] > 0.8, "{}", lin.left.data[0]);
}

#[test]
fn bad_parameters_and_sizes_are_errors() {
    let (img, d) = uniform_pair(4, 3, 0.4, 10.0);
    let (_, small) = uniform_pair(3, 3, 0.4, 10.0);
    let c = Calibration::new(100.0, 0.5, 0.0, "t");
    let ok = FogParams {
        beta: 0.1,
        airlight: [1.0; 3],
    };
    let run = |dl: &DisparityMap, c: &Calibration, p: &FogParams| {
        fog_pair(
            &PairInput {
                left: &img,
                right: &img,
                disp_left: dl,
                disp_right: None,
                calib: c,
            },
            p,
            &FogOptions::default(),
            0,
        )
        .err()
        .map(|e| e.to_string())
    };
    assert!(run(&small, &c, &ok).unwrap().contains("3x3"));
    assert!(
        run(&d, &Calibration::new(0.0, 0.5, 0.0, "zero.txt"), &ok)
            .unwrap()
            .contains("focal")
    );
    assert!(
        run(
            &d,
            &c,
            &FogParams {
                beta: -1.0,
                airlight: [1.0; 3]
            }
        )
        .unwrap()
        .contains("beta")
    );
    assert!(
        run(
            &d,
            &c,
            &FogParams {
                beta: 0.1,
                airlight: [1.5; 3]
            }
        )
        .unwrap()
        .contains("airlight")
    );
}

#[test]
fn fused_default_path_equals_the_general_path() {
    use fogsynth::params::SkyPolicy;
    use fogsynth::render::{apply_fog, fog_view_homogeneous};
    let cfg = SceneConfig::for_size(128, 96);
    let mut pair = flyingshapes::render_pair(&cfg, 8, 0);
    // Some invalid pixels, to exercise the sky policies.
    for i in (0..pair.disp_left.data.len()).step_by(7) {
        pair.disp_left.data[i] = f32::NAN;
    }
    let mut calib = flyingshapes::calibration(&cfg);
    calib.doffs = 3.0;
    let g = ViewGeometry::left(&calib, cfg.width, cfg.height);
    for sky in [SkyPolicy::Infinite, SkyPolicy::Clamp(0.1)] {
        for distance in [Distance::Planar, Distance::Ray] {
            let opts = FogOptions {
                sky,
                distance,
                ..Default::default()
            };
            let (img, t) = fog_view_homogeneous(
                &pair.left,
                &pair.disp_left,
                &g,
                0.3,
                [0.8, 0.9, 1.0],
                sky,
                distance,
            );
            let t2 = transmission(&depth_map(&pair.disp_left, &g, sky), &g, 0.3, &opts, 0);
            let img2 = apply_fog(&pair.left, &t2, [0.8, 0.9, 1.0], false);
            let dt = t
                .iter()
                .zip(&t2)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f32::max);
            let di = img
                .data
                .iter()
                .zip(&img2.data)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f32::max);
            assert!(
                dt < 1e-5 && di < 1e-5,
                "{sky:?} {distance:?}: ΔT {dt}, Δpixel {di}"
            );
        }
    }
}

/// The 8-bit path gives the bytes of the float path quantised as the PNG writers quantise,
/// for grey and RGB, both skies it serves, both distances, a warped and a given right view; it
/// declines the options it does not serve.
#[test]
fn eight_bit_pairs_match_the_float_path() {
    use fogsynth::params::SkyPolicy;
    let (w, h) = (37, 11);
    let mut state = 0x9e37_79b9_u32;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        state
    };
    let calib = Calibration::new(300.0, 0.4, 1.5, "test");
    for c in [1usize, 3] {
        let bytes: Vec<u8> = (0..w * h * c).map(|_| next() as u8).collect();
        let right: Vec<u8> = (0..w * h * c).map(|_| next() as u8).collect();
        let disp = DisparityMap::from_vec(
            w,
            h,
            (0..w * h)
                .map(|i| {
                    if i % 7 == 0 {
                        f32::NAN
                    } else {
                        (next() % 4000) as f32 / 100.0
                    }
                })
                .collect(),
        );
        let float =
            |b: &[u8]| Image::from_vec(w, h, c, b.iter().map(|&v| f32::from(v) / 255.0).collect());
        let (fl, fr) = (float(&bytes), float(&right));
        for (sky, distance, given) in [
            (SkyPolicy::Infinite, Distance::Planar, false),
            (SkyPolicy::Clamp(0.1), Distance::Ray, true),
        ] {
            let opts = FogOptions {
                sky,
                distance,
                ..FogOptions::default()
            };
            let p = FogParams {
                beta: 0.07,
                airlight: [0.9, 0.8, 0.7],
            };
            let dr = given.then_some(&disp);
            let want = fog_pair(
                &PairInput {
                    left: &fl,
                    right: &fr,
                    disp_left: &disp,
                    disp_right: dr,
                    calib: &calib,
                },
                &p,
                &opts,
                0,
            )
            .unwrap();
            let got = fogsynth::fog_pair_u8(&bytes, &right, c, &disp, dr, &calib, &p, &opts)
                .unwrap()
                .expect("the one-pass options");
            let q = |i: &Image| i.data.iter().map(|&v| quantize8(v)).collect::<Vec<u8>>();
            assert_eq!(got.left, q(&want.left), "{c} channel(s), {sky:?}");
            assert_eq!(got.right, q(&want.right), "{c} channel(s), {sky:?}");
            assert_eq!(got.t_left, want.t_left);
            assert_eq!(got.right_source, want.right_source);
        }
        let guided = FogOptions {
            guided: Some((2, 1e-3)),
            ..FogOptions::default()
        };
        let p = FogParams {
            beta: 0.07,
            airlight: [1.0; 3],
        };
        let declined = fogsynth::fog_pair_u8(&bytes, &right, c, &disp, None, &calib, &p, &guided);
        assert!(declined.unwrap().is_none());
    }
}
