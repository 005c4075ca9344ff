//! Golden tests of fogsynth's output versions: the physical fog (float and one-pass 8-bit paths,
//! the realism options, the encoded PNG), ImageNet-C's fog and the classical densifiers, each on
//! one fixed small input, hashed and compared with the hash its constant holds. A change that
//! alters the bytes fails here with the constant to bump, so the manifest's version (and the
//! bench fog cache keyed on it) never passes old fog for new.

use fogsynth::params::{BetaProfile, Distance, FogOptions, FogParams, SkyPolicy};
use fogsynth::{PairInput, fog_pair, fog_pair_u8};
use matcher::OutputVersion;
use stereo_io::hash::sha256_hex;
use stereo_io::image::{ImageFormat, encode_image};
use stereo_io::{Calibration, DisparityMap, Image};

fn image(w: usize, h: usize, seed: u32) -> Image {
    let mut state = seed;
    let data = (0..w * h * 3)
        .map(|_| {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (state >> 8) as f32 / (1u32 << 24) as f32
        })
        .collect();
    Image::from_vec(w, h, 3, data)
}

/// Disparity falling from 20 px at the top to 2 px at the bottom, the top rows invalid (sky).
fn disparity(w: usize, h: usize) -> DisparityMap {
    let data = (0..w * h)
        .map(|i| {
            let y = i / w;
            if y < 3 {
                f32::NAN
            } else {
                20.0 - 18.0 * y as f32 / h as f32 + (i % w) as f32 * 0.05
            }
        })
        .collect();
    DisparityMap::from_vec(w, h, data)
}

fn floats(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn check(v: OutputVersion, bytes: &[u8]) {
    if let Err(e) = v.check(&sha256_hex(bytes)) {
        panic!("{e}");
    }
}

#[test]
fn physical_fog_is_its_version() {
    let (w, h) = (40, 24);
    let (l, r, d) = (image(w, h, 1), image(w, h, 2), disparity(w, h));
    let mut calib = Calibration::new(200.0, 0.5, 0.0, "golden");
    calib.cx = 20.0;
    calib.cy = 12.0;
    let input = PairInput {
        left: &l,
        right: &r,
        disp_left: &d,
        disp_right: None,
        calib: &calib,
    };
    let params = FogParams {
        beta: 0.05,
        airlight: [0.9, 0.85, 0.8],
    };
    let realism = FogOptions {
        sky: SkyPolicy::Nearest,
        linear: true,
        distance: Distance::Ray,
        guided: Some((2, 1e-3)),
        profile: BetaProfile::Noise {
            scale: 5.0,
            amplitude: 0.5,
            octaves: 2,
            step: 0.5,
        },
    };
    let mut bytes = Vec::new();
    for opts in [FogOptions::default(), realism] {
        let f = fog_pair(&input, &params, &opts, 42).unwrap();
        for img in [&f.left, &f.right] {
            bytes.extend(floats(&img.data));
            bytes.extend(encode_image(img, ImageFormat::Png).unwrap());
        }
        bytes.extend(floats(&f.t_left));
        bytes.extend(floats(&f.t_right));
    }
    let q = |i: &Image| -> Vec<u8> { i.data.iter().map(|v| (v * 255.0).round() as u8).collect() };
    let f8 = fog_pair_u8(
        &q(&l),
        &q(&r),
        3,
        &d,
        None,
        &calib,
        &params,
        &FogOptions::default(),
    )
    .unwrap()
    .expect("the default options take the one-pass path");
    bytes.extend(&f8.left);
    bytes.extend(&f8.right);
    check(fogsynth::FOG_OUTPUT, &bytes);
}

#[test]
fn imagenet_c_fog_is_its_version() {
    let img = image(40, 36, 3);
    let mut bytes = Vec::new();
    for severity in [1, 5] {
        let f = fogsynth::imagenet_c::fog_image(&img, severity, 7).unwrap();
        bytes.extend(floats(&f.data));
    }
    check(fogsynth::IMAGENET_C_OUTPUT, &bytes);
}

#[test]
fn classical_densifiers_are_their_version() {
    let (w, h) = (40, 24);
    let guide = image(w, h, 4);
    // Sparse: every seventh pixel of a slanted plane, as LiDAR leaves it.
    let sparse = DisparityMap::from_vec(
        w,
        h,
        (0..w * h)
            .map(|i| {
                if i % 7 == 0 {
                    10.0 + (i / w) as f32 * 0.3
                } else {
                    f32::NAN
                }
            })
            .collect(),
    );
    let mut bytes = floats(&fogsynth::densify::background_fill(&sparse).data);
    bytes.extend(floats(
        &fogsynth::densify::edge_aware_fill(&sparse, &guide).data,
    ));
    check(fogsynth::DENSIFY_OUTPUT, &bytes);
}

#[test]
fn fog_families_are_distinct() {
    let all = [
        fogsynth::FOG_OUTPUT,
        fogsynth::IMAGENET_C_OUTPUT,
        fogsynth::DENSIFY_OUTPUT,
    ];
    assert_ne!(all[0].tag(), all[1].tag());
    assert_ne!(all[0].tag(), all[2].tag());
    assert!(all.iter().all(|v| v.golden.len() == 64));
}
