//! ImageNet-C's fog (`fogbench fog --imagenet-c`) against the `imagecorruptions` package
//! itself: byte-identical output for the same numpy seed, on real and odd-sized images.
//!
//! The package (1.1.2, which needs numpy < 2) lives in its own environment: the test runs the
//! Python named by `FOGBENCH_IMAGENET_C_PYTHON` (`.ci/run` makes one) and skips without it,
//! unless `FOGBENCH_REQUIRE_NUMPY` is set (CI), where a missing one fails.

mod common;
use common::*;
use std::path::Path;
use std::process::Command;

fn reference_python() -> Option<Command> {
    match std::env::var_os("FOGBENCH_IMAGENET_C_PYTHON") {
        Some(p) => Some(Command::new(p)),
        None if std::env::var_os("FOGBENCH_REQUIRE_NUMPY").is_some() => {
            panic!("FOGBENCH_IMAGENET_C_PYTHON must name a Python with imagecorruptions 1.1.2")
        }
        None => {
            eprintln!("SKIPPED: set FOGBENCH_IMAGENET_C_PYTHON to a Python with imagecorruptions");
            None
        }
    }
}

fn differing(py: &mut Command, src: &Path, ours: &Path, severity: u32, seed: u64) -> String {
    let out = py
        .arg(repo().join("tests/reference/imagenet_c.py"))
        .args([s(src), s(ours), &severity.to_string(), &seed.to_string()])
        .output()
        .expect("the reference Python runs");
    assert!(
        out.status.success(),
        "reference failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).trim().to_string()
}

#[test]
fn imagenet_c_fog_is_byte_identical_to_imagecorruptions() {
    let dir = tempfile::tempdir().unwrap();
    // An odd size (map 64, cropped to 45×33) and a grey image (stacked to three channels).
    let odd = dir.path().join("odd.png");
    let data: Vec<f32> = (0..45 * 33 * 3)
        .map(|i| ((i * 37) % 251) as f32 / 255.0)
        .collect();
    stereo_io::write_image(&odd, &stereo_io::Image::from_vec(45, 33, 3, data)).unwrap();
    let grey = dir.path().join("grey.png");
    let g: Vec<f32> = (0..64 * 40)
        .map(|i| ((i * 13) % 200) as f32 / 255.0)
        .collect();
    stereo_io::write_image(&grey, &stereo_io::Image::from_vec(64, 40, 1, g)).unwrap();
    let kitti = samples().join("kitti2015/training/image_2/000046_10.png");
    let cases: Vec<(&Path, u32, u64)> = vec![
        (&odd, 1, 0),
        (&odd, 5, 123),
        (&grey, 3, 7),
        (&kitti, 2, 42),
        (&kitti, 5, 4_294_967_295),
    ];
    let mut checked = 0;
    for (k, (src, severity, seed)) in cases.into_iter().enumerate() {
        let ours = dir.path().join(format!("ours{k}.png"));
        ok(&[
            "fog",
            "--imagenet-c",
            &severity.to_string(),
            "--seed",
            &seed.to_string(),
            "--left",
            s(src),
            "--out-left",
            s(&ours),
        ]);
        let Some(mut py) = reference_python() else {
            return;
        };
        let d = differing(&mut py, src, &ours, severity, seed);
        assert!(
            d.starts_with("differing 0 "),
            "{} severity {severity} seed {seed}: {d}",
            src.display()
        );
        checked += 1;
    }
    assert_eq!(checked, 5);
}

#[test]
fn imagenet_c_fog_refuses_what_the_package_refuses() {
    let dir = tempfile::tempdir().unwrap();
    let small = dir.path().join("small.png");
    stereo_io::write_image(
        &small,
        &stereo_io::Image::from_vec(31, 40, 3, vec![0.5; 31 * 40 * 3]),
    )
    .unwrap();
    let out = dir.path().join("out.png");
    let e = fails(&[
        "fog",
        "--imagenet-c",
        "2",
        "--left",
        s(&small),
        "--out-left",
        s(&out),
    ]);
    assert!(e.contains("32") && e.contains("small.png"), "{e}");
    let kitti = samples().join("kitti2015/training/image_2/000046_10.png");
    let e = fails(&[
        "fog",
        "--imagenet-c",
        "6",
        "--left",
        s(&kitti),
        "--out-left",
        s(&out),
    ]);
    assert!(e.contains("severity 6"), "{e}");
    let e = fails(&[
        "fog",
        "--imagenet-c",
        "1",
        "--seed",
        "4294967296",
        "--left",
        s(&kitti),
        "--out-left",
        s(&out),
    ]);
    assert!(e.contains("2^32"), "{e}");
    assert!(!out.exists(), "nothing written on refusal");
    // Both views of a pair get the same fractal: a flat pair stays identical.
    let (l, r) = (dir.path().join("l.png"), dir.path().join("r.png"));
    let flat = stereo_io::Image::from_vec(40, 40, 3, vec![0.4; 40 * 40 * 3]);
    stereo_io::write_image(&l, &flat).unwrap();
    stereo_io::write_image(&r, &flat).unwrap();
    let (ol, or) = (dir.path().join("ol.png"), dir.path().join("or.png"));
    ok(&[
        "fog",
        "--imagenet-c",
        "4",
        "--left",
        s(&l),
        "--right",
        s(&r),
        "--out-left",
        s(&ol),
        "--out-right",
        s(&or),
    ]);
    assert_eq!(std::fs::read(&ol).unwrap(), std::fs::read(&or).unwrap());
}
