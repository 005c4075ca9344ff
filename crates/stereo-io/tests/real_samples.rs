//! Reads the real dataset samples shipped in `datasets/samples/` and checks them against the
//! facts stated in each sample's SOURCE.md (sizes, valid fractions, ranges, calibration), and
//! the stereo convention `left(x) ≈ right(x − d)` photometrically.

use std::path::PathBuf;
use stereo_io::layout::{LayoutKind, LayoutOptions, discover};
use stereo_io::{DisparityMap, Image, read_disparity};

fn samples() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../datasets/samples")
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

/// Mean |gray_L(x) − gray_R(x − d)| over pixels with valid d landing inside the right image.
fn photometric_error(l: &Image, r: &Image, d: Option<&DisparityMap>) -> f64 {
    let (gl, gr) = (l.to_gray(), r.to_gray());
    let (mut sum, mut n) = (0.0, 0usize);
    for y in 0..l.height {
        for x in 0..l.width {
            let disp = match d {
                Some(m) => m.at(x, y),
                None => 0.0,
            };
            if !disp.is_finite() {
                continue;
            }
            let xr = (x as f32 - disp).round();
            if xr < 0.0 {
                continue;
            }
            let i = y * l.width + x;
            sum += f64::from((gl[i] - gr[y * l.width + xr as usize]).abs()) * 255.0;
            n += 1;
        }
    }
    sum / n as f64
}

#[test]
fn kitti2015_sample_matches_source_md() {
    let ds = discover(
        &samples().join("kitti2015"),
        None,
        &LayoutOptions::default(),
    )
    .unwrap();
    assert_eq!(ds.layout, LayoutKind::Kitti2015);
    assert_eq!(ds.samples.len(), 1);
    let s = &ds.samples[0];
    assert_eq!(s.id, "000046_10");
    let (l, r) = s.read_pair().unwrap();
    assert_eq!((l.width, l.height, l.channels), (1242, 375, 3));
    let d = s
        .read_disp_left(Some((l.width, l.height)))
        .unwrap()
        .unwrap();
    assert!(
        close(d.valid_fraction(), 0.1182, 5e-5),
        "{}",
        d.valid_fraction()
    );
    let (lo, hi) = d.range().unwrap();
    assert!(
        close(f64::from(lo), 4.871, 1e-3) && close(f64::from(hi), 65.738, 1e-3),
        "{lo} {hi}"
    );
    let c = s.calibration().unwrap();
    assert!(
        close(c.focal, 721.5377, 1e-9) && close(c.baseline, 0.5327, 1e-4),
        "{c:?}"
    );
    let with_gt = photometric_error(&l, &r, Some(&d));
    let without = photometric_error(&l, &r, None);
    assert!(
        with_gt < 12.0 && without > 2.5 * with_gt,
        "{with_gt} vs {without}"
    );
}

#[test]
fn kitti2015_devkit_maps_match_source_md() {
    let dir = samples().join("kitti2015/devkit/matlab/data");
    let gt = read_disparity(&dir.join("disp_gt.png"), None).unwrap();
    assert_eq!((gt.width, gt.height), (1242, 375));
    assert!(close(gt.valid_fraction(), 0.2390, 5e-5));
    let (lo, hi) = gt.range().unwrap();
    assert!(
        close(f64::from(lo), 4.738, 1e-3) && close(f64::from(hi), 115.934, 1e-3),
        "{lo} {hi}"
    );
    let est = read_disparity(&dir.join("disp_est.png"), None).unwrap();
    assert!(
        close(est.valid_fraction(), 0.9949, 5e-5),
        "{}",
        est.valid_fraction()
    );
}

#[test]
fn kitti2012_sample_matches_source_md() {
    let ds = discover(
        &samples().join("kitti2012"),
        None,
        &LayoutOptions::default(),
    )
    .unwrap();
    assert_eq!(ds.layout, LayoutKind::Kitti2012);
    let s = &ds.samples[0];
    assert_eq!(s.id, "000151_10");
    let (l, r) = s.read_pair().unwrap();
    assert_eq!(
        (l.width, l.height, l.channels),
        (1242, 375, 1),
        "KITTI 2012 sample is grey"
    );
    let occ = s.read_disp_left(None).unwrap().unwrap();
    let noc = s.read_disp_left_noc(None).unwrap().unwrap();
    assert!(close(occ.valid_fraction(), 0.3023, 5e-5) && close(noc.valid_fraction(), 0.2965, 5e-5));
    assert!(close(f64::from(occ.range().unwrap().1), 117.05, 5e-3));
    assert!(close(f64::from(noc.range().unwrap().1), 99.61, 5e-3));
    // Every non-occluded GT pixel is also in the all-pixels map.
    assert!(
        noc.data
            .iter()
            .zip(&occ.data)
            .all(|(n, o)| n.is_nan() || o.is_finite())
    );
    let c = s.calibration().unwrap();
    assert!(
        close(c.focal, 721.5377, 1e-4) && close(c.baseline, 0.53715, 5e-5),
        "{c:?}"
    );
    assert!(photometric_error(&l, &r, Some(&occ)) < 0.5 * photometric_error(&l, &r, None));
}

#[test]
fn middlebury_sample_matches_source_md() {
    let ds = discover(
        &samples().join("middlebury2014"),
        None,
        &LayoutOptions::default(),
    )
    .unwrap();
    assert_eq!(ds.layout, LayoutKind::Middlebury2014);
    let s = &ds.samples[0];
    assert_eq!(s.id, "MiddEval3/trainingQ/Motorcycle");
    let (l, r) = s.read_pair().unwrap();
    assert_eq!((l.width, l.height), (741, 497));
    let d = s.read_disp_left(Some((741, 497))).unwrap().unwrap();
    assert_eq!(
        d.data.iter().filter(|v| v.is_nan()).count(),
        7684,
        "the +inf pixels"
    );
    let (lo, hi) = d.range().unwrap();
    assert!(close(f64::from(lo), 9.178, 1e-3) && close(f64::from(hi), 62.877, 1e-3));
    let noc = s.read_noc_mask_left().unwrap().unwrap();
    let frac = noc.iter().filter(|&&b| b).count() as f64 / noc.len() as f64;
    assert!(close(frac, 0.8664, 5e-5), "{frac}");
    let c = s.calibration().unwrap();
    assert_eq!((c.focal, c.doffs), (999.421, 32.778));
    assert!(close(c.baseline, 0.193001, 1e-12));
    assert!(photometric_error(&l, &r, Some(&d)) < 0.5 * photometric_error(&l, &r, None));
}

#[test]
fn sceneflow_sample_matches_source_md() {
    let ds = discover(
        &samples().join("sceneflow"),
        None,
        &LayoutOptions::default(),
    )
    .unwrap();
    assert_eq!(ds.layout, LayoutKind::SceneFlowFlat);
    let s = &ds.samples[0];
    assert_eq!(s.id, "A-0032-0006");
    let (l, r) = s.read_pair().unwrap();
    assert_eq!(
        (l.width, l.height, l.channels),
        (960, 540, 3),
        "alpha dropped"
    );
    let dl = s.read_disp_left(Some((960, 540))).unwrap().unwrap();
    let dr = s.read_disp_right(Some((960, 540))).unwrap().unwrap();
    assert_eq!(dl.valid_fraction(), 1.0);
    let (lo, hi) = dl.range().unwrap();
    assert!(close(f64::from(lo), 1.206, 1e-3) && close(f64::from(hi), 130.365, 1e-3));
    assert!(close(f64::from(dr.range().unwrap().0), 1.233, 1e-3));
    let occ = s.read_noc_mask_left().unwrap().unwrap();
    let occluded = occ.iter().filter(|&&v| !v).count() as f64 / occ.len() as f64;
    assert!(close(occluded, 0.1503, 5e-5), "{occluded}");
    let c = s.calibration().unwrap();
    assert_eq!(
        (c.focal, c.baseline),
        (1050.0, 0.1),
        "the first author's convention by default"
    );
    let e = photometric_error(&l, &r, Some(&dl));
    let e0 = photometric_error(&l, &r, None);
    assert!(close(e, 7.19, 0.5) && e0 > 20.0, "{e} {e0}");
}

#[test]
fn empty_and_unrecognised_roots_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let e = discover(dir.path(), None, &LayoutOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("empty or unrecognised"), "{e}");
    let e = discover(
        &samples().join("kitti2012"),
        Some(LayoutKind::Kitti2015),
        &LayoutOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("no kitti2015 samples"), "{e}");
    let e = discover(&dir.path().join("missing"), None, &LayoutOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a directory"), "{e}");
}

#[test]
fn size_mismatch_between_image_and_gt_names_both() {
    let dir = tempfile::tempdir().unwrap();
    let src = samples().join("kitti2015/training");
    let t = dir.path().join("training");
    for sub in ["image_2", "image_3", "disp_occ_0"] {
        std::fs::create_dir_all(t.join(sub)).unwrap();
    }
    std::fs::copy(
        src.join("image_2/000046_10.png"),
        t.join("image_2/000046_10.png"),
    )
    .unwrap();
    std::fs::copy(
        src.join("image_3/000046_10.png"),
        t.join("image_3/000046_10.png"),
    )
    .unwrap();
    let small = DisparityMap::from_vec(10, 5, vec![1.0; 50]);
    stereo_io::write_disparity(&t.join("disp_occ_0/000046_10.png"), &small, None).unwrap();
    let ds = discover(dir.path(), None, &LayoutOptions::default()).unwrap();
    let e = ds.samples[0]
        .read_disp_left(Some((1242, 375)))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("000046_10") && e.contains("1242x375") && e.contains("10x5"),
        "{e}"
    );
}
