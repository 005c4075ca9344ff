//! Every protocol on hand-derived tiny maps, and each aggregation (pooled, per image, per
//! batch, per bin) on two images whose answers differ between the aggregations.

use metrics::protocols::RaftSet;
use metrics::{EvalSample, Protocol, evaluate};
use stereo_io::DisparityMap;

const N: f32 = f32::NAN;

fn map(w: usize, v: &[f32]) -> DisparityMap {
    DisparityMap::from_vec(w, v.len() / w, v.to_vec())
}

fn run(p: &Protocol, samples: Vec<EvalSample>) -> Vec<(String, f64)> {
    let ids: Vec<String> = samples.iter().map(|s| s.id.clone()).collect();
    let load = |id: &str| Ok(samples.iter().find(|s| s.id == id).cloned());
    evaluate(p, &ids, &load, &|| {}).unwrap().summary
}

fn get(r: &[(String, f64)], k: &str) -> f64 {
    r.iter()
        .find(|(n, _)| n == k)
        .unwrap_or_else(|| panic!("no {k} in {r:?}"))
        .1
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

/// Image A: 4 valid pixels with errors 0, 0, 0, 4; image B: 1 pixel with error 0.5.
/// Pooled EPE = 4.5/5 = 0.9; per-image mean EPE = (1 + 0.5)/2 = 0.75.
fn two_images() -> Vec<EvalSample> {
    let a = EvalSample::new(
        "a",
        map(4, &[10.0, 10.0, 10.0, 14.0]),
        map(4, &[10.0, 10.0, 10.0, 10.0]),
    );
    let b = EvalSample::new("b", map(2, &[20.5, 3.0]), map(2, &[20.0, N]));
    vec![a, b]
}

#[test]
fn sceneflow_pools_pixels_and_masks_at_192() {
    let r = run(&Protocol::SceneFlow, two_images());
    assert!(close(get(&r, "epe"), 0.9));
    assert!(close(get(&r, "bad1"), 1.0 / 5.0));
    assert!(close(get(&r, "bad3"), 1.0 / 5.0));
    assert!(close(get(&r, "d1"), 1.0 / 5.0), "4 px on 10 px is > 5 %");
    // gt ≥ 192 is outside the SceneFlow mask but inside `all`.
    let s = EvalSample::new("c", map(2, &[0.0, 200.0]), map(2, &[192.0, 190.0]));
    let r = run(&Protocol::SceneFlow, vec![s.clone()]);
    assert!(close(get(&r, "epe"), 10.0));
    let r = run(&Protocol::All { max_disp: None }, vec![s]);
    assert!(close(get(&r, "epe"), (192.0 + 10.0) / 2.0));
}

#[test]
fn drivingstereo_pools_and_averages_per_image() {
    let p = Protocol::parse("drivingstereo", None).unwrap();
    let r = run(&p, two_images());
    // Pooled: 5 valid pixels, errors 0, 0, 0, 4, 0.5.
    assert!(close(get(&r, "epe"), 0.9));
    assert!(close(get(&r, "bad1"), 0.2) && close(get(&r, "bad2"), 0.2));
    assert!(close(get(&r, "bad3"), 0.2) && close(get(&r, "d1"), 0.2));
    // Per image: A has EPE 1 and one pixel of 4 > 3 px in 4; B EPE 0.5, none.
    assert!(close(get(&r, "epe_img"), 0.75));
    assert!(close(get(&r, "d1_img"), (0.25 + 0.0) / 2.0));
    assert!(close(get(&r, "bad1_img"), 0.125));
    // 0 (no LiDAR return) and ≥ 192 are outside the mask; an image with no valid pixel is left
    // out of the per-image mean (pooled counts are unaffected).
    let c = EvalSample::new("c", map(3, &[5.0, 7.0, 1.0]), map(3, &[0.0, 192.0, N]));
    let mut with_c = two_images();
    with_c.push(c);
    let r = run(&p, with_c);
    assert!(close(get(&r, "epe"), 0.9) && close(get(&r, "epe_img"), 0.75));
    assert_eq!(p.name(), "drivingstereo");
}

#[test]
fn raft_stereo_averages_epe_per_image_but_pools_outliers() {
    let r = run(&Protocol::RaftStereo(RaftSet::Things), two_images());
    assert!(close(get(&r, "epe"), 0.75));
    assert!(close(get(&r, "bad1"), 1.0 / 5.0), "pooled: 1 of 5 pixels");
    let r = run(&Protocol::RaftStereo(RaftSet::Middlebury), two_images());
    assert!(
        close(get(&r, "bad2"), (0.25 + 0.0) / 2.0),
        "per image: 1/4 and 0/1"
    );
    let r = run(&Protocol::RaftStereo(RaftSet::Kitti), two_images());
    assert!(close(get(&r, "bad3"), 1.0 / 5.0));
    // RAFT's KITTI "D1" has no 5 % term (so it is `bad3`): 3.5 px on 100 px counts, where
    // the devkit's D1 does not count it.
    let s = EvalSample::new("k", map(1, &[103.5]), map(1, &[100.0]));
    assert!(close(
        get(
            &run(&Protocol::RaftStereo(RaftSet::Kitti), vec![s.clone()]),
            "bad3"
        ),
        1.0
    ));
    assert!(close(
        get(
            &run(&Protocol::Kitti2015 { interpolate: true }, vec![s]),
            "d1"
        ),
        0.0
    ));
}

#[test]
fn dssmd_matches_the_authors_formulas() {
    // P1_metric counts every pixel (invalid GT read as 0); P1_Value and D1 only gt > 0; EPE
    // 0 < gt < 192; each divides by (count + 1e-6).
    let s = EvalSample::new(
        "a",
        map(4, &[10.0, 0.5, 300.0, 12.0]),
        map(4, &[10.0, N, 200.0, 10.0]),
    );
    let r = run(
        &Protocol::Dssmd {
            kitti: false,
            batch: 1,
        },
        vec![s.clone()],
    );
    assert!(close(get(&r, "epe"), 2.0 / (2.0 + 1e-6)));
    assert!(
        close(get(&r, "p1"), 2.0 / 4.0),
        "|0.5 − 0| is not > 1; 100 and 2 are"
    );
    assert!(close(get(&r, "p1_value"), 2.0 / (3.0 + 1e-6)));
    assert!(
        close(get(&r, "d1"), 1.0 / (3.0 + 1e-6)),
        "2 px on 10 is not > 3 px"
    );
    let rk = run(
        &Protocol::Dssmd {
            kitti: true,
            batch: 1,
        },
        vec![s],
    );
    assert!(
        close(get(&rk, "epe"), 102.0 / (3.0 + 1e-6)),
        "KITTI variant: gt < 320"
    );
    // Batches pool within, then average weighted by size.
    let per_image = run(
        &Protocol::Dssmd {
            kitti: false,
            batch: 1,
        },
        two_images(),
    );
    let batched = run(
        &Protocol::Dssmd {
            kitti: false,
            batch: 2,
        },
        two_images(),
    );
    assert!((get(&per_image, "epe") - 0.75).abs() < 1e-6);
    assert!((get(&batched, "epe") - 0.9).abs() < 1e-6);
}

#[test]
fn kitti2015_interpolates_and_pools_with_fg_bg() {
    // Row: GT everywhere; prediction has a hole between 10 and 4 (filled with min = 4).
    let mut s = EvalSample::new(
        "a",
        map(4, &[10.0, N, N, 4.0]),
        map(4, &[10.0, 10.0, 4.0, 4.0]),
    );
    s.foreground = Some(vec![true, true, false, false]);
    let r = run(&Protocol::Kitti2015 { interpolate: true }, vec![s.clone()]);
    // Pixel 1: 4 vs 10 → outlier (fg). Pixel 2: 4 vs 4.
    assert!(close(get(&r, "d1"), 0.25));
    assert!(close(get(&r, "d1_fg"), 0.5) && close(get(&r, "d1_bg"), 0.0));
    assert!(
        close(get(&r, "d1_result"), 0.0),
        "only originally valid pixels"
    );
    assert!(close(get(&r, "density"), 0.5));
    // The MATLAB demo scores the hole as disparity 0: two outliers.
    let m = run(&Protocol::Kitti2015 { interpolate: false }, vec![s]);
    assert!(close(get(&m, "d1"), 0.5));
    // Pooling over images: 1 outlier of 4 and 1 of 1 → 2/5, not the per-image mean 0.625.
    let a = EvalSample::new("a", map(4, &[20.0, 10.0, 10.0, 10.0]), map(4, &[10.0; 4]));
    let b = EvalSample::new("b", map(1, &[20.0]), map(1, &[10.0]));
    let r = run(&Protocol::Kitti2015 { interpolate: true }, vec![a, b]);
    assert!(close(get(&r, "d1"), 0.4));
}

#[test]
fn kitti2012_averages_per_image_on_noc_and_all() {
    let mut a = EvalSample::new("a", map(4, &[20.0, 10.0, 10.0, 10.0]), map(4, &[10.0; 4]));
    a.gt_noc = Some(map(4, &[N, 10.0, 10.0, 10.0]));
    let mut b = EvalSample::new("b", map(1, &[20.0]), map(1, &[10.0]));
    b.gt_noc = Some(map(1, &[10.0]));
    let r = run(&Protocol::Kitti2012, vec![a, b]);
    assert!(
        close(get(&r, "bad3_all"), (0.25 + 1.0) / 2.0),
        "per image, then averaged"
    );
    assert!(close(get(&r, "bad3_noc"), (0.0 + 1.0) / 2.0));
    assert!(close(get(&r, "epe_all"), (2.5 + 10.0) / 2.0));
    assert!(close(get(&r, "bad5_all"), get(&r, "bad3_all")));
}

#[test]
fn middlebury_and_eth3d_use_their_masks() {
    let mut s = EvalSample::new(
        "a",
        map(4, &[13.0, 10.0, 10.0, N]),
        map(4, &[10.0, 10.0, 11.5, 10.0]),
    );
    s.noc_mask = Some(vec![false, true, true, true]);
    s.all_mask = Some(vec![true, true, true, false]);
    let r = run(&Protocol::Middlebury, vec![s.clone()]);
    // nonocc: pixels 1, 2, 3 with errors 0, 1.5, 10 (invalid → 0); all: pixels 0, 1, 2.
    assert!(close(get(&r, "bad2_nonocc"), 1.0 / 3.0));
    assert!(close(get(&r, "avgerr_nonocc"), 11.5 / 3.0));
    assert!(close(get(&r, "bad2_all"), 1.0 / 3.0));
    assert!(close(get(&r, "avgerr_all"), 4.5 / 3.0));
    let e = run(&Protocol::Eth3d, vec![s]);
    assert!(close(get(&e, "bad1"), 2.0 / 3.0) && close(get(&e, "bad2"), 1.0 / 3.0));
}

#[test]
fn nan_inf_and_negative_predictions_never_crash() {
    let s = EvalSample::new(
        "a",
        map(4, &[N, f32::INFINITY, -5.0, f32::NEG_INFINITY]),
        map(4, &[10.0, 10.0, 10.0, 10.0]),
    );
    for name in Protocol::NAMES {
        let p = Protocol::parse(name, None).unwrap();
        if matches!(p, Protocol::PixelAccurate(_) | Protocol::Depth) {
            continue;
        }
        let r = run(&p, vec![s.clone()]);
        assert!(r.iter().all(|(_, v)| !v.is_infinite()), "{name}: {r:?}");
    }
    let r = run(&Protocol::SceneFlow, vec![s]);
    assert!(
        close(get(&r, "epe"), 10.0 * 3.0 / 4.0 + 15.0 / 4.0),
        "invalid → 0, negative kept"
    );
}

#[test]
fn wrong_sizes_and_unknown_protocols_are_errors() {
    let s = EvalSample::new("a", map(2, &[1.0, 2.0]), map(1, &[1.0]));
    let e = Protocol::SceneFlow.score(&s).unwrap_err().to_string();
    assert!(e.contains("2x1") && e.contains("1x1"), "{e}");
    assert!(
        Protocol::parse("kitti", None)
            .unwrap_err()
            .to_string()
            .contains("unknown protocol")
    );
    assert!(Protocol::parse("dssmd:batch=x", None).is_err());
    assert_eq!(
        Protocol::parse("dssmd:batch=4", None).unwrap().name(),
        "dssmd:batch=4"
    );
    let empty = evaluate(&Protocol::SceneFlow, &[], &|_| Ok(None), &|| {});
    assert!(
        empty
            .unwrap_err()
            .to_string()
            .contains("nothing to evaluate")
    );
}

#[test]
fn pixelaccurate_crops_fills_and_bins() {
    let (w, h) = (1920usize, 1024usize);
    // GT 10 m everywhere except a band at 27 m; the prediction is 11 m with a NaN hole and a
    // strip inside the crop margin that must not count.
    let gt: Vec<f32> = (0..w * h)
        .map(|i| if (i / w) < 600 { 10.0 } else { 27.0 })
        .collect();
    let mut pred = vec![11.0f32; w * h];
    pred[700 * w + 800] = f32::NAN;
    for y in 0..270 {
        pred[y * w + 500] = 100.0;
    }
    let mut s = EvalSample::new(
        "scene1_day_clear_0",
        DisparityMap::from_vec(w, h, pred),
        DisparityMap::new_invalid(w, h),
    );
    s.depth_gt = Some(gt);
    s.pred_is_depth = true;
    let r = run(&Protocol::PixelAccurate(None), vec![s.clone()]);
    let rows_10 = f64::from(600 - 270);
    let rows_27 = f64::from(1024 - 20 - 600);
    let mae = (rows_10 * 1.0 + rows_27 * 16.0) / (rows_10 + rows_27);
    assert!(
        (get(&r, "mae") - mae).abs() < 1e-6,
        "{} vs {mae}",
        get(&r, "mae")
    );
    // Binned (corrected): two bins, MAE 1 and 16, averaged with equal weight.
    let b = run(
        &Protocol::PixelAccurate(Some(metrics::depth::Binning::Corrected)),
        vec![s.clone()],
    );
    assert!((get(&b, "mae") - 8.5).abs() < 1e-6);
    // The anchor's off-by-one never evaluates [26, 28): only the 10 m bin is left.
    let a = run(
        &Protocol::PixelAccurate(Some(metrics::depth::Binning::Anchor)),
        vec![s],
    );
    assert!((get(&a, "mae") - 1.0).abs() < 1e-6);
}

/// A sample with everything any protocol reads: noc ground truth and masks, a foreground map,
/// a calibration and metric depth, large enough for PixelAccurateDepth's crop.
fn full_sample() -> EvalSample {
    let (w, h) = (400, 320);
    let gt: Vec<f32> = (0..w * h).map(|i| 5.0 + (i % 97) as f32 * 0.5).collect();
    let pred: Vec<f32> = gt
        .iter()
        .enumerate()
        .map(|(i, g)| g + [0.0, 0.4, 2.5, -6.0][i % 4])
        .collect();
    let noc: Vec<f32> = gt
        .iter()
        .enumerate()
        .map(|(i, g)| if i % 7 == 0 { N } else { *g })
        .collect();
    let calib = stereo_io::Calibration::new(700.0, 0.5, 0.0, "test");
    let mut s = EvalSample::new("full", map(w, &pred), map(w, &gt));
    s.noc_mask = Some(noc.iter().map(|v| v.is_finite()).collect());
    s.all_mask = Some(vec![true; w * h]);
    s.gt_noc = Some(map(w, &noc));
    s.foreground = Some((0..w * h).map(|i| i % 3 == 0).collect());
    s.depth_gt = Some(gt.iter().map(|d| 350.0 / d).collect());
    s.calib = Some(calib);
    s
}

#[test]
fn every_protocol_reports_exactly_what_it_declares() {
    let sample = full_sample();
    let mut seen: Vec<metrics::MetricInfo> = Vec::new();
    for name in Protocol::NAMES {
        let p = Protocol::parse(name, None).unwrap();
        let r = evaluate(&p, &["full".into()], &|_| Ok(Some(sample.clone())), &|| {}).unwrap();
        let declared: Vec<String> = p.metrics().into_iter().map(|m| m.key).collect();
        let reported: Vec<String> = r.summary.iter().map(|(k, _)| k.clone()).collect();
        assert_eq!(
            reported, declared,
            "{name}: summary keys and declarations differ"
        );
        for (k, _) in &r.per_sample[0].metrics {
            assert!(
                declared.contains(k),
                "{name}: per-sample {k} is not declared"
            );
        }
        // Two protocols that report the same key mean the same thing by it.
        for m in p.metrics() {
            match seen.iter().find(|s| s.key == m.key) {
                Some(s) => assert_eq!(
                    (&s.name, s.unit, s.better),
                    (&m.name, m.unit, m.better),
                    "{name}: {} means something else elsewhere",
                    m.key
                ),
                None => seen.push(m),
            }
        }
    }
    // KITTI 2015 without disp_noc reports the occ metrics only; all are still declared.
    let mut occ_only = sample;
    occ_only.gt_noc = None;
    let p = Protocol::Kitti2015 { interpolate: true };
    let r = evaluate(
        &p,
        &["full".into()],
        &|_| Ok(Some(occ_only.clone())),
        &|| {},
    )
    .unwrap();
    assert!(r.get("d1").is_some() && r.get("d1_noc").is_none());
    assert_eq!(r.info("d1_fg_noc").label(), "D1 fg noc (%)");
}

#[test]
fn declared_metrics_carry_label_unit_scale_and_direction() {
    use metrics::{MetricInfo, Unit};
    let info = |k: &str| MetricInfo::lookup(k).unwrap_or_else(|| panic!("{k} undeclared"));
    assert_eq!(info("epe").label(), "EPE");
    assert_eq!(info("p1").label(), "P1 (%)");
    assert_eq!(info("p1_value").label(), "P1 value (%)");
    assert_eq!(info("bad3_noc").label(), "bad3 noc (%)");
    assert_eq!(info("epe_noc").label(), "EPE noc");
    assert_eq!(info("delta3").label(), "δ3 (%)");
    assert_eq!(info("d1_bg_noc").label(), "D1 bg noc (%)");
    assert_eq!(info("avgerr_nonocc").unit, Unit::Pixels);
    assert_eq!(info("rms").unit, Unit::Pixels);
    assert_eq!(info("rmse").unit, Unit::Metres);
    assert_eq!(info("trmse").unit, Unit::Metres);
    assert_eq!(info("rmselog").unit, Unit::Ratio);
    assert_eq!(info("srd").unit, Unit::Ratio);
    assert_eq!(info("d1_fg").unit, Unit::Rate);
    assert!(info("delta1").higher_is_better() && info("density_noc").higher_is_better());
    assert!(!info("rmse").higher_is_better() && !info("bad2").higher_is_better());
    assert_eq!((info("d1").scale(), info("d1").decimals()), (100.0, 2));
    assert_eq!((info("epe").scale(), info("epe").decimals()), (1.0, 3));
    assert!(MetricInfo::lookup("psnr").is_none());
    // δ is stored ×100 by PixelAccurateDepth and shown as it is; the lookup leaves the scale to
    // a report.
    let d = Protocol::parse("pixelaccurate", None).unwrap().metrics();
    let d1 = d.iter().find(|m| m.key == "delta1").unwrap();
    assert!(d1.stored_percent && d1.scale() == 1.0 && d1.label() == "δ1 (%)");
    assert!(!info("delta1").stored_percent);
}
