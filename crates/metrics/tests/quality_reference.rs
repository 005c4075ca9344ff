//! PSNR and SSIM against scikit-image 0.26 on a fixture made by
//! `tests/reference/quality_fixture.py` (two 8-bit RGB images and its numbers).

use metrics::quality::{Covariance, psnr, ssim};
use std::path::Path;

fn number(json: &str, key: &str) -> f64 {
    let at = json.find(&format!("\"{key}\":")).expect("key in fixture") + key.len() + 3;
    json[at..]
        .split([',', '}'])
        .next()
        .unwrap()
        .trim()
        .parse()
        .unwrap()
}

#[test]
fn psnr_and_ssim_match_scikit_image() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/quality");
    let clean = stereo_io::read_image(&dir.join("clean.png")).unwrap();
    let img = stereo_io::read_image(&dir.join("dehazed.png")).unwrap();
    let json = std::fs::read_to_string(dir.join("quality.json")).unwrap();
    let p = psnr(&img, &clean).unwrap();
    assert!((p - number(&json, "psnr")).abs() < 1e-4, "PSNR {p}");
    let s = ssim(&img, &clean, Covariance::Sample).unwrap();
    assert!((s - number(&json, "ssim_sample")).abs() < 1e-6, "SSIM {s}");
    let s = ssim(&img, &clean, Covariance::Population).unwrap();
    assert!(
        (s - number(&json, "ssim_population")).abs() < 1e-6,
        "SSIM {s}"
    );
}
