//! `fogbench eval` and `viz` end to end: the KITTI devkit demo numbers, agreement with the
//! independent numpy implementations on real samples, bad input, and the pictures.

mod common;
use common::*;
use std::path::{Path, PathBuf};

#[test]
fn kitti2015_devkit_demo_numbers() {
    let d = samples().join("kitti2015/devkit/matlab/data");
    let (est, gt) = (d.join("disp_est.png"), d.join("disp_gt.png"));
    // The MATLAB demo scores the estimate as it is (zeros included): D1 15166 / 111326.
    let j = json_of(&[
        "eval",
        "--pred",
        s(&est),
        "--gt",
        s(&gt),
        "--protocol",
        "kitti2015-matlab",
    ]);
    assert_eq!(j["valid_pixels"], 111326);
    assert!(
        (j["d1"].as_f64().unwrap() - 15166.0 / 111326.0).abs() < 1e-12,
        "{j}"
    );
    assert!((j["epe"].as_f64().unwrap() - 2.3697).abs() < 5e-5, "{j}");
    // The C++ devkit first interpolates the 0.5 % of invalid estimates.
    let c = json_of(&[
        "eval",
        "--pred",
        s(&est),
        "--gt",
        s(&gt),
        "--protocol",
        "kitti2015",
    ]);
    let d1 = c["d1"].as_f64().unwrap();
    assert!(d1 < 15166.0 / 111326.0 && d1 > 0.136, "{c}");
    assert!((c["density"].as_f64().unwrap() - (111326.0 - 199.0) / 111326.0).abs() < 1e-12);
}

/// Writes a perturbed prediction for `gt` with the reference script and compares every key of
/// `fogbench eval` with the script's own score.
fn cross_check(root: &Path, id: &str, gt: &Path, protocols: &[&str], extra: &[String]) {
    let dir = tempfile::tempdir().unwrap();
    let pred_dir = dir.path().join("pred");
    let pred = pred_dir.join(format!("{id}.pfm"));
    std::fs::create_dir_all(pred.parent().unwrap()).unwrap();
    let Some(_) = run_reference("metrics.py", &[Path::new("make-pred"), gt, &pred]) else {
        return;
    };
    for p in protocols {
        let ours = json_of(&[
            "eval",
            "--pred",
            s(&pred_dir),
            "--root",
            s(root),
            "--protocol",
            p,
        ]);
        let mut args: Vec<PathBuf> = vec!["score".into(), p.into(), pred.clone(), gt.to_path_buf()];
        args.extend(extra.iter().map(PathBuf::from));
        let refs: Vec<&Path> = args.iter().map(std::path::PathBuf::as_path).collect();
        let theirs: serde_json::Value =
            serde_json::from_str(&run_reference("metrics.py", &refs).unwrap()).unwrap();
        for (k, v) in theirs.as_object().unwrap() {
            let a = ours[k]
                .as_f64()
                .unwrap_or_else(|| panic!("{p}: fogbench has no {k}: {ours}"));
            let b = v.as_f64().unwrap();
            assert!(
                (a - b).abs() <= 1e-6 * b.abs().max(1e-9),
                "{p} {k}: fogbench {a} vs numpy {b}"
            );
        }
    }
}

#[test]
fn numpy_reference_agrees_on_real_samples() {
    let k15 = samples().join("kitti2015");
    cross_check(
        &k15,
        "000046_10",
        &k15.join("training/disp_occ_0/000046_10.png"),
        &[
            "kitti2015",
            "kitti2015-matlab",
            "raft-stereo:kitti",
            "dssmd-kitti",
            "all",
        ],
        &[],
    );
    let k12 = samples().join("kitti2012");
    cross_check(
        &k12,
        "000151_10",
        &k12.join("training/disp_occ/000151_10.png"),
        &["kitti2012"],
        &[format!(
            "noc={}",
            s(&k12.join("training/disp_noc/000151_10.png"))
        )],
    );
    let sf = samples().join("sceneflow");
    cross_check(
        &sf,
        "A-0032-0006",
        &sf.join("disparity/left/A-0032-0006.pfm"),
        &["sceneflow", "dssmd", "raft-stereo:things"],
        &[],
    );
    let mb = samples().join("middlebury2014");
    let scene = mb.join("MiddEval3/trainingQ/Motorcycle");
    cross_check(
        &mb,
        "MiddEval3/trainingQ/Motorcycle",
        &scene.join("disp0GT.pfm"),
        &[
            "middlebury",
            "eth3d",
            "raft-stereo:middlebury",
            "raft-stereo:eth3d",
        ],
        &[format!("mask={}", s(&scene.join("mask0nocc.png")))],
    );
    cross_check(
        &mb,
        "MiddEval3/trainingQ/Motorcycle",
        &scene.join("disp0GT.pfm"),
        &["depth"],
        &[format!("fb={}", 999.421 * 0.193001), "doffs=32.778".into()],
    );
}

#[test]
fn numpy_reference_agrees_on_pixelaccurate_depth() {
    let dir = tempfile::tempdir().unwrap();
    let (root, pred) = (dir.path().join("root"), dir.path().join("pred"));
    let Some(out) = run_reference(
        "metrics.py",
        &[Path::new("make-pixelaccurate"), &root, &pred],
    ) else {
        return;
    };
    let theirs: serde_json::Value = serde_json::from_str(&out).unwrap();
    let ours = json_of(&["eval", "--pred", s(&pred), "--root", s(&root)]);
    assert_eq!(
        ours["protocol"], "pixelaccurate",
        "the layout's default protocol"
    );
    assert_eq!(ours["samples"], 4);
    for (k, v) in theirs.as_object().unwrap() {
        let (a, b) = (ours[k].as_f64().unwrap(), v.as_f64().unwrap());
        assert!((a - b).abs() <= 1e-6 * b.abs(), "{k}: {a} vs {b}");
    }
    let fog = json_of(&[
        "eval",
        "--pred",
        s(&pred),
        "--root",
        s(&root),
        "--split",
        "weather:fog45",
    ]);
    assert_eq!(fog["samples"], 2);
}

#[test]
fn bad_inputs_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let k15 = samples().join("kitti2015");
    let empty = dir.path().join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let e = fails(&["eval", "--pred", s(&empty), "--root", s(&k15)]);
    assert!(
        e.contains("000046_10") && e.contains("no prediction found"),
        "{e}"
    );
    let e = fails(&[
        "eval",
        "--pred",
        s(&empty),
        "--root",
        s(&k15),
        "--allow-missing",
    ]);
    assert!(e.contains("all 1 predictions are missing"), "{e}");
    let small = dir.path().join("p");
    std::fs::create_dir_all(&small).unwrap();
    stereo_io::write_disparity(
        &small.join("000046_10.pfm"),
        &stereo_io::DisparityMap::from_vec(2, 2, vec![1.0; 4]),
        None,
    )
    .unwrap();
    let e = fails(&["eval", "--pred", s(&small), "--root", s(&k15)]);
    assert!(
        e.contains("000046_10.pfm") && e.contains("2x2") && e.contains("1242x375"),
        "{e}"
    );
    let gt = k15.join("training/disp_occ_0/000046_10.png");
    let e = fails(&[
        "eval",
        "--pred",
        s(&gt),
        "--gt",
        s(&gt),
        "--protocol",
        "kitti",
    ]);
    assert!(e.contains("unknown protocol"), "{e}");
    let e = fails(&["eval", "--pred", s(&empty), "--gt", s(&empty)]);
    assert!(e.contains("no ground-truth files"), "{e}");
    // NaN, inf and negative predictions are scored, not fatal.
    let weird = dir.path().join("w.pfm");
    let mut data = vec![5.0f32; 1242 * 375];
    data[0] = f32::INFINITY;
    data[1] = -3.0;
    stereo_io::write_disparity(
        &weird,
        &stereo_io::DisparityMap::from_vec(1242, 375, data),
        None,
    )
    .unwrap();
    let j = json_of(&[
        "eval",
        "--pred",
        s(&weird),
        "--gt",
        s(&gt),
        "--protocol",
        "kitti2015",
    ]);
    assert!(j["d1"].as_f64().unwrap() > 0.5);
}

#[test]
fn viz_draws_the_devkit_colour_maps() {
    let dir = tempfile::tempdir().unwrap();
    let d = samples().join("kitti2015/devkit/matlab/data");
    let out = dir.path().join("d.png");
    ok(&["viz", "disparity", s(&d.join("disp_gt.png")), s(&out)]);
    let img = stereo_io::read_image(&out).unwrap();
    assert_eq!((img.width, img.height, img.channels), (1242, 375, 3));
    let gt = stereo_io::read_disparity(&d.join("disp_gt.png"), None).unwrap();
    let max = gt.range().unwrap().1;
    let i = gt.data.iter().position(|v| v.is_finite()).unwrap();
    let want = metrics::viz::kitti_color(gt.data[i] / max);
    let got: Vec<u8> = (0..3)
        .map(|c| (img.data[i * 3 + c] * 255.0).round() as u8)
        .collect();
    assert_eq!(got, want.to_vec());
    let err = dir.path().join("e.png");
    ok(&[
        "viz",
        "error",
        s(&d.join("disp_est.png")),
        s(&d.join("disp_gt.png")),
        s(&err),
    ]);
    let e = stereo_io::read_image(&err).unwrap();
    assert!(e.data.iter().any(|&v| v > 0.0));
    let e = fails(&["viz", "disparity", s(&out), s(&out)]);
    assert!(e.contains("refusing to overwrite"), "{e}");
}

#[test]
fn dehaze_protocol_honours_format_and_json_to_standard_output() {
    // Dehazed left views (the dark-channel prior) of a small dataset, scored against it.
    let dir = tempfile::tempdir().unwrap();
    let (fs, dd) = (dir.path().join("fs"), dir.path().join("dcp"));
    generate_flyingshapes(&fs, 2, "64x48", 3);
    ok(&["dehaze", "--root", s(&fs), "--out", s(&dd)]);
    let eval = |extra: &[&str]| {
        let out = std::process::Command::new(bin())
            .current_dir(dir.path())
            .args([
                "eval",
                "--protocol",
                "dehaze",
                "--pred",
                s(&dd),
                "--root",
                s(&fs),
            ])
            .args(extra)
            .output()
            .unwrap();
        stdout(&succeeded(out, "eval --protocol dehaze", extra))
    };
    // `--json -` is the report on standard output, alone, and no file named `-`.
    let text = eval(&["--json", "-"]);
    let v: serde_json::Value = serde_json::from_str(&text).expect(&text);
    assert_eq!(v["protocol"], "dehaze", "{v}");
    assert_eq!(v["samples"], 2, "{v}");
    assert!(v["psnr"].as_f64().unwrap() > 0.0, "{v}");
    assert!(
        !dir.path().join("-").exists(),
        "--json - wrote a file named -"
    );
    // --format picks the summary table's form, with the same numbers.
    let md = eval(&[]);
    assert!(md.starts_with("| samples | PSNR (dB) ↑ | SSIM ↑ |"), "{md}");
    let csv = eval(&["--format", "csv"]);
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "samples,psnr,ssim", "{csv}");
    let row: Vec<&str> = lines[1].split(',').collect();
    assert_eq!(row[0], "2");
    assert!(
        md.contains(&format!("| 2 | {} | {} |", row[1], row[2])),
        "{md} vs {csv}"
    );
    let latex = eval(&["--format", "latex"]);
    assert!(latex.starts_with("\\begin{tabular}{ccc}"), "{latex}");
    // A format no table has is refused by name.
    let e = fails(&[
        "eval",
        "--protocol",
        "dehaze",
        "--pred",
        s(&dd),
        "--root",
        s(&fs),
        "--format",
        "html",
    ]);
    assert!(e.contains("html") && e.contains("md"), "{e}");
}
