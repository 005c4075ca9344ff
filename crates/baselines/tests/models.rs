//! SGM, block matching and DCP on scenes whose truth is known exactly: FlyingShapes pairs and
//! fogsynth fog with a chosen airlight.

use baselines::{BlockMatching, DcpParams, Sgm, SgmParams};
use flyingshapes::scene::SceneConfig;
use matcher::{Matcher, StereoInput};

fn pair(index: usize) -> flyingshapes::Pair {
    let mut cfg = SceneConfig::for_size(256, 160);
    cfg.max_disp = 40.0;
    flyingshapes::render_pair(&cfg, 13, index)
}

/// (bad-3 over predicted non-occluded pixels, density over non-occluded pixels).
fn accuracy(pred: &[f32], p: &flyingshapes::Pair) -> (f64, f64) {
    let (mut n, mut valid, mut bad) = (0, 0, 0);
    for (i, &d) in pred.iter().enumerate() {
        if p.occ_left[i] {
            continue;
        }
        n += 1;
        if d.is_finite() {
            valid += 1;
            if (d - p.disp_left.data[i]).abs() > 3.0 {
                bad += 1;
            }
        }
    }
    (
        f64::from(bad) / f64::from(valid),
        f64::from(valid) / f64::from(n),
    )
}

#[test]
fn sgm_recovers_flyingshapes_disparity() {
    // The default single pass and the two-sweep 8 paths.
    for paths in [SgmParams::default().paths, 8] {
        let sgm = Sgm::new(SgmParams {
            max_disp: 64,
            paths,
            ..Default::default()
        });
        for index in 0..3 {
            let p = pair(index);
            let mut input = StereoInput::new(&p.left, &p.right);
            input.max_disp = Some(64);
            let d = sgm.predict(&input).unwrap();
            let (bad3, density) = accuracy(&d.data, &p);
            assert!(
                bad3 < 0.05 && density > 0.6,
                "{paths} paths, scene {index}: bad-3 {bad3:.4}, density {density:.3}"
            );
        }
    }
}

#[test]
fn four_paths_and_ad_census_also_work() {
    let p = pair(0);
    for params in [
        SgmParams {
            max_disp: 64,
            paths: 4,
            ..Default::default()
        },
        SgmParams {
            max_disp: 64,
            cost: baselines::sgm::cost::CostKind::AdCensus {
                lambda_census: 30.0,
                lambda_ad: 10.0,
            },
            ..Default::default()
        },
        SgmParams {
            max_disp: 64,
            paths: 8,
            cost: baselines::sgm::cost::CostKind::AdCensus {
                lambda_census: 30.0,
                lambda_ad: 10.0,
            },
            ..Default::default()
        },
    ] {
        let d = Sgm::new(params.clone())
            .predict(&StereoInput::new(&p.left, &p.right))
            .unwrap();
        let (bad3, density) = accuracy(&d.data, &p);
        assert!(bad3 < 0.08 && density > 0.5, "{params:?}: {bad3} {density}");
    }
}

#[test]
fn left_right_check_marks_occlusions() {
    let p = pair(1);
    // The default single pass and the two-sweep 8 paths select alike.
    for paths in [SgmParams::default().paths, 8] {
        let with = Sgm::new(SgmParams {
            max_disp: 64,
            paths,
            speckle_size: 0,
            median: false,
            ..Default::default()
        });
        let d = with.predict(&StereoInput::new(&p.left, &p.right)).unwrap();
        let frac = |occ: bool| {
            let (mut n, mut inv) = (0, 0);
            for (i, &o) in p.occ_left.iter().enumerate() {
                // Skip the left border, where nothing can match.
                if o == occ && i % 256 >= 64 {
                    n += 1;
                    inv += usize::from(d.data[i].is_nan());
                }
            }
            inv as f64 / f64::from(n)
        };
        let (occluded, visible) = (frac(true), frac(false));
        assert!(
            occluded > 0.5 && occluded > 3.0 * visible,
            "{paths} paths: invalid: occluded {occluded:.3}, visible {visible:.3}"
        );
        let without = Sgm::new(SgmParams {
            max_disp: 64,
            paths,
            lr_max_diff: -1.0,
            uniqueness: 0,
            speckle_size: 0,
            median: false,
            ..Default::default()
        });
        let d2 = without
            .predict(&StereoInput::new(&p.left, &p.right))
            .unwrap();
        assert!(
            d2.data.iter().skip(64).all(|v| v.is_finite()),
            "{paths} paths: without checks every pixel gets a disparity"
        );
    }
}

#[test]
fn block_matching_is_a_weaker_but_working_reference() {
    let p = pair(2);
    let bm = BlockMatching {
        params: baselines::BmParams {
            max_disp: 64,
            ..Default::default()
        },
    };
    let d = bm.predict(&StereoInput::new(&p.left, &p.right)).unwrap();
    let (bad3, density) = accuracy(&d.data, &p);
    assert!(bad3 < 0.25 && density > 0.5, "{bad3} {density}");
}

#[test]
fn bad_inputs_are_errors() {
    let p = pair(0);
    let small = stereo_io::Image::new(100, 160, 3);
    let e = Sgm::default()
        .predict(&StereoInput::new(&p.left, &small))
        .unwrap_err()
        .to_string();
    assert!(e.contains("256x160") && e.contains("100x160"), "{e}");
    let narrow = stereo_io::Image::new(50, 20, 1);
    let e = Sgm::default()
        .predict(&StereoInput::new(&narrow, &narrow))
        .unwrap_err()
        .to_string();
    assert!(e.contains("too narrow"), "{e}");
    // Grey and colour inputs both work (grey is read as luma).
    let g = stereo_io::Image::from_vec(256, 160, 1, p.left.to_gray());
    let gr = stereo_io::Image::from_vec(256, 160, 1, p.right.to_gray());
    let a = Sgm::new(SgmParams {
        max_disp: 64,
        ..Default::default()
    });
    let bits = |d: stereo_io::DisparityMap| d.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert!(
        bits(a.predict(&StereoInput::new(&g, &gr)).unwrap())
            == bits(a.predict(&StereoInput::new(&p.left, &p.right)).unwrap())
    );
}

#[test]
fn dcp_recovers_the_airlight_and_raises_contrast() {
    let mut cfg = SceneConfig::for_size(256, 160);
    cfg.sky = true;
    let p = flyingshapes::render_pair(&cfg, 3, 0);
    let calib = flyingshapes::calibration(&cfg);
    let a = [0.85f32, 0.88, 0.92];
    let fog = fogsynth::fog_pair(
        &fogsynth::PairInput {
            left: &p.left,
            right: &p.right,
            disp_left: &p.disp_left,
            disp_right: Some(&p.disp_right),
            calib: &calib,
        },
        &fogsynth::FogParams {
            beta: 0.4,
            airlight: a,
        },
        &fogsynth::FogOptions::default(),
        0,
    )
    .unwrap();
    let d = baselines::dcp::dehaze(&fog.left, &DcpParams::default());
    for c in 0..3 {
        assert!(
            (d.airlight[c] - a[c]).abs() < 0.05,
            "airlight {:?} vs {a:?}",
            d.airlight
        );
    }
    let std = |img: &stereo_io::Image| {
        let g = img.to_gray();
        let m = g.iter().sum::<f32>() / g.len() as f32;
        (g.iter().map(|v| (v - m).powi(2)).sum::<f32>() / g.len() as f32).sqrt()
    };
    assert!(
        std(&d.image) > 1.2 * std(&fog.left),
        "contrast {} vs {}",
        std(&d.image),
        std(&fog.left)
    );
    // Dehazing brings the image back towards the clean one.
    let err = |x: &stereo_io::Image| {
        x.data
            .iter()
            .zip(&p.left.data)
            .map(|(a, b)| (a - b).abs())
            .sum::<f32>()
            / x.data.len() as f32
    };
    assert!(
        err(&d.image) < err(&fog.left),
        "{} vs {}",
        err(&d.image),
        err(&fog.left)
    );
}
