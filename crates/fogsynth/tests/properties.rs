//! Invariants of the fog model on random inputs: transmission lies in [0, 1] and never rises
//! with β or (for the exactly integrated profiles) with depth; β = 0 leaves both views as they
//! were.

use fogsynth::transmission::{ViewGeometry, transmission};
use fogsynth::{BetaProfile, Distance, FogOptions, FogParams, PairInput, fog_pair};
use proptest::prelude::*;
use stereo_io::{Calibration, DisparityMap, Image};

const W: usize = 7;
const H: usize = 5;

fn geometry() -> ViewGeometry {
    let mut c = Calibration::new(50.0, 0.3, 0.0, "test");
    c.cx = 3.0;
    c.cy = 2.0;
    ViewGeometry::left(&c, W, H)
}

/// Depths in metres, some of them sky (infinite).
fn depths() -> impl Strategy<Value = Vec<f32>> {
    prop::collection::vec(
        prop_oneof![9 => 0.01f32..500.0, 1 => Just(f32::INFINITY)],
        W * H,
    )
}

fn profiles() -> impl Strategy<Value = BetaProfile> {
    prop_oneof![
        Just(BetaProfile::Homogeneous),
        (1.0f64..50.0, 0.5f64..5.0, -20.0f64..20.0).prop_map(|(scale, h, p)| {
            BetaProfile::Height {
                scale,
                camera_height: h,
                pitch_deg: p,
            }
        }),
        (1.0f64..30.0, 0.0f64..1.0, 1u32..4).prop_map(|(scale, amplitude, octaves)| {
            BetaProfile::Noise {
                scale,
                amplitude,
                octaves,
                step: 2.0,
            }
        }),
    ]
}

fn options(profile: BetaProfile, ray: bool) -> FogOptions {
    FogOptions {
        profile,
        distance: if ray { Distance::Ray } else { Distance::Planar },
        ..FogOptions::default()
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn transmission_is_a_fraction_that_falls_with_beta(
        z in depths(), profile in profiles(), ray in any::<bool>(),
        b1 in 0.0f64..0.3, db in 0.0f64..0.3, salt in any::<u64>(),
    ) {
        let (g, o) = (geometry(), options(profile, ray));
        let t1 = transmission(&z, &g, b1, &o, salt);
        let t2 = transmission(&z, &g, b1 + db, &o, salt);
        for (a, b) in t1.iter().zip(&t2) {
            prop_assert!((0.0..=1.0).contains(a) && (0.0..=1.0).contains(b));
            prop_assert!(b <= a, "T rose with beta: {a} -> {b}");
        }
    }

    #[test]
    fn transmission_falls_with_depth(
        z in depths(), dz in prop::collection::vec(0.0f32..100.0, W * H),
        exact in prop_oneof![
            Just(BetaProfile::Homogeneous),
            (1.0f64..50.0, 0.5f64..5.0, -20.0f64..20.0).prop_map(|(scale, h, p)| {
                BetaProfile::Height { scale, camera_height: h, pitch_deg: p }
            }),
        ],
        ray in any::<bool>(), beta in 0.0f64..0.3,
    ) {
        let (g, o) = (geometry(), options(exact, ray));
        let far: Vec<f32> = z.iter().zip(&dz).map(|(a, d)| a + d).collect();
        let near_t = transmission(&z, &g, beta, &o, 0);
        let far_t = transmission(&far, &g, beta, &o, 0);
        for (a, b) in near_t.iter().zip(&far_t) {
            prop_assert!(b <= a, "T rose with depth: {a} -> {b}");
        }
    }

    #[test]
    fn no_fog_is_the_identity(
        left in prop::collection::vec(0.0f32..=1.0, W * H * 3),
        right in prop::collection::vec(0.0f32..=1.0, W * H * 3),
        disp in prop::collection::vec(prop_oneof![9 => 0.5f32..20.0, 1 => Just(f32::NAN)], W * H),
        profile in profiles(), ray in any::<bool>(), airlight in 0.0f32..=1.0,
    ) {
        let (l, r) = (Image::from_vec(W, H, 3, left), Image::from_vec(W, H, 3, right));
        let d = DisparityMap::from_vec(W, H, disp);
        let calib = Calibration::new(50.0, 0.3, 0.0, "test");
        let out = fog_pair(
            &PairInput { left: &l, right: &r, disp_left: &d, disp_right: None, calib: &calib },
            &FogParams { beta: 0.0, airlight: [airlight; 3] },
            &options(profile, ray),
            7,
        ).unwrap();
        prop_assert_eq!(&out.left.data, &l.data);
        prop_assert_eq!(&out.right.data, &r.data);
    }
}
