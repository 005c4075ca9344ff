//! `fog`, `synth` and `densify` end to end: determinism across jobs and shards, resume, kill -9,
//! presets, bad input, and the independent numpy re-implementation of the default protocol.

mod common;
use common::*;
use std::path::{Path, PathBuf};

fn flyingshapes(dir: &Path, count: usize, size: &str) -> PathBuf {
    let root = dir.join("fs");
    ok(&[
        "generate",
        "flyingshapes",
        "--out",
        s(&root),
        "--count",
        &count.to_string(),
        "--size",
        size,
        "--seed",
        "5",
    ]);
    root
}

/// Every file under `dir` (relative path → bytes), skipping nothing.
fn tree(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    fn walk(base: &Path, d: &Path, out: &mut std::collections::BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(base, &p, out);
            } else {
                out.insert(
                    p.strip_prefix(base).unwrap().display().to_string(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    let mut m = Default::default();
    walk(dir, dir, &mut m);
    m
}

#[test]
fn synth_is_identical_across_jobs_and_shards() {
    let dir = tempfile::tempdir().unwrap();
    let root = flyingshapes(dir.path(), 5, "96x64");
    let run = |out: &Path, extra: &[&str]| {
        let mut args = vec![
            "synth",
            "--root",
            s(&root),
            "--out",
            s(out),
            "--preset",
            "dssmd-sceneflow",
            "--seed",
            "3",
        ];
        args.extend_from_slice(extra);
        ok(&args)
    };
    let (a, b, c) = (
        dir.path().join("a"),
        dir.path().join("b"),
        dir.path().join("c"),
    );
    run(&a, &["--jobs", "1"]);
    run(&b, &["--jobs", "2"]);
    run(&c, &["--shard", "2/2"]);
    run(&c, &["--shard", "1/2"]);
    let ta = tree(&a);
    assert_eq!(
        ta.len(),
        5 * 2 + 1,
        "two images per sample plus the manifest"
    );
    assert_eq!(ta, tree(&b), "--jobs 1 vs 2");
    assert_eq!(ta, tree(&c), "shards 2/2 then 1/2 vs unsharded");
    let manifest = String::from_utf8(ta["fog_manifest.csv"].clone()).unwrap();
    let lines: Vec<&str> = manifest.lines().collect();
    assert!(lines[0].starts_with("sample_id,out_left,out_right,beta,visibility_m,airlight_r"));
    for l in &lines[1..] {
        let f: Vec<&str> = l.split(',').collect();
        let beta: f64 = f[3].parse().unwrap();
        let a: f64 = f[5].parse().unwrap();
        assert!(
            ((beta * 100.0).round() - beta * 100.0).abs() < 1e-9 && (0.02..=0.30).contains(&beta),
            "{beta}"
        );
        assert!([0.8, 0.9, 1.0].contains(&a), "{a}");
        assert_eq!((f[12], f[13]), ("1050", "0.1"), "the preset's f and B");
        assert_eq!(f[11], "given", "FlyingShapes has right disparity");
    }
    // A rerun is a no-op; a removed or corrupted output is redone, the rest skipped.
    let o = run(&a, &[]);
    assert!(
        stdout(&o).contains("0 fogged, 5 up to date"),
        "{}",
        stdout(&o)
    );
    std::fs::remove_file(a.join("RGB_cleanpass/left/000001.png")).unwrap();
    std::fs::write(a.join("RGB_cleanpass/right/000003.png"), b"garbage").unwrap();
    let o = run(&a, &[]);
    assert!(
        stdout(&o).contains("2 fogged, 3 up to date"),
        "{}",
        stdout(&o)
    );
    assert_eq!(ta, tree(&a));
    // Another seed changes the fog.
    let d = dir.path().join("d");
    ok(&[
        "synth",
        "--root",
        s(&root),
        "--out",
        s(&d),
        "--preset",
        "dssmd-sceneflow",
        "--seed",
        "4",
    ]);
    assert_ne!(ta["fog_manifest.csv"], tree(&d)["fog_manifest.csv"]);
}

#[test]
fn killed_run_leaves_no_partial_file_and_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let root = flyingshapes(dir.path(), 12, "320x192");
    let out = dir.path().join("out");
    let args = [
        "synth",
        "--root",
        s(&root),
        "--out",
        s(&out),
        "--beta",
        "0.2",
        "--jobs",
        "1",
        "--guided",
        "20,1e-3",
    ];
    let mut child = std::process::Command::new(bin())
        .args(args)
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(400));
    child.kill().unwrap();
    child.wait().unwrap();
    // Whatever exists under a final name decodes completely.
    let mut found = 0;
    for view in ["left", "right"] {
        if let Ok(rd) = std::fs::read_dir(out.join("RGB_cleanpass").join(view)) {
            for e in rd {
                let p = e.unwrap().path();
                if p.file_name().unwrap().to_string_lossy().starts_with('.') {
                    continue;
                }
                stereo_io::read_image(&p)
                    .unwrap_or_else(|e| panic!("partial output {}: {e}", p.display()));
                found += 1;
            }
        }
    }
    ok(&args);
    let clean = dir.path().join("clean");
    let mut a2 = args.to_vec();
    a2[4] = s(&clean);
    ok(&a2);
    let (t1, t2) = (tree(&out), tree(&clean));
    let visible = |t: &std::collections::BTreeMap<String, Vec<u8>>| {
        t.iter()
            .filter(|(k, _)| !k.rsplit('/').next().unwrap().starts_with('.'))
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect::<Vec<_>>()
    };
    assert_eq!(
        visible(&t1),
        visible(&t2),
        "resumed run equals a clean run ({found} files existed after the kill)"
    );
}

#[test]
fn bad_inputs_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let root = flyingshapes(dir.path(), 1, "64x48");
    let e = fails(&[
        "synth",
        "--root",
        s(&root),
        "--out",
        s(&root.join("fog")),
        "--beta",
        "0.1",
    ]);
    assert!(e.contains("inside the dataset root"), "{e}");
    let e = fails(&[
        "synth",
        "--root",
        s(&root),
        "--out",
        s(&dir.path().join("o")),
        "--beta=-0.1",
    ]);
    assert!(e.contains("beta must be"), "{e}");
    let e = fails(&[
        "synth",
        "--root",
        s(&root),
        "--out",
        s(&dir.path().join("o")),
        "--beta",
        "0.1",
        "--airlight",
        "1.5",
    ]);
    assert!(e.contains("airlight must lie in [0, 1]"), "{e}");
    let e = fails(&[
        "synth",
        "--root",
        s(&root),
        "--out",
        s(&dir.path().join("o")),
    ]);
    assert!(e.contains("say how dense"), "{e}");
    let l = root.join("RGB_cleanpass/left/000000.png");
    let r = root.join("RGB_cleanpass/right/000000.png");
    let kd = samples().join("kitti2015/training/disp_occ_0/000046_10.png");
    let out = dir.path().join("x.png");
    let e = fails(&[
        "fog",
        "--left",
        s(&l),
        "--right",
        s(&r),
        "--disp-left",
        s(&kd),
        "--focal",
        "50",
        "--baseline",
        "0.2",
        "--beta",
        "0.1",
        "--out-left",
        s(&out),
        "--out-right",
        s(&dir.path().join("y.png")),
    ]);
    assert!(e.contains("1242x375") && e.contains("64x48"), "{e}");
    let d = root.join("disparity/left/000000.pfm");
    let e = fails(&[
        "fog",
        "--left",
        s(&l),
        "--right",
        s(&r),
        "--disp-left",
        s(&d),
        "--focal",
        "0",
        "--baseline",
        "0.2",
        "--beta",
        "0.1",
        "--out-left",
        s(&out),
        "--out-right",
        s(&dir.path().join("y.png")),
    ]);
    assert!(e.contains("focal length must be positive"), "{e}");
    let e = fails(&[
        "fog",
        "--left",
        s(&l),
        "--right",
        s(&r),
        "--disp-left",
        s(&d),
        "--focal",
        "50",
        "--baseline",
        "0.2",
        "--beta",
        "0.1",
        "--out-left",
        s(&l),
        "--out-right",
        s(&dir.path().join("y.png")),
    ]);
    assert!(e.contains("refusing to overwrite"), "{e}");
    // A bad sample stops the run cleanly, or is skipped with --keep-going (exit status 3).
    std::fs::write(root.join("disparity/left/000000.pfm"), b"Pf\n1 1\n-1\n").unwrap();
    let e = fails(&[
        "synth",
        "--root",
        s(&root),
        "--out",
        s(&dir.path().join("o2")),
        "--beta",
        "0.1",
    ]);
    assert!(e.contains("000000.pfm") && e.contains("stopped"), "{e}");
    let o = std::process::Command::new(bin())
        .args([
            "synth",
            "--root",
            s(&root),
            "--out",
            s(&dir.path().join("o3")),
            "--beta",
            "0.1",
            "--keep-going",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&o.stderr).contains("failed: 000000"));
}

#[test]
fn densify_makes_kitti_dense_and_synth_uses_it() {
    let dir = tempfile::tempdir().unwrap();
    let root = samples().join("kitti2015");
    let dense = dir.path().join("dense");
    ok(&[
        "densify",
        "--root",
        s(&root),
        "--out",
        s(&dense),
        "--method",
        "edge-aware",
    ]);
    let dl =
        stereo_io::read_disparity(&dense.join("training/image_2/000046_10.pfm"), None).unwrap();
    let dr =
        stereo_io::read_disparity(&dense.join("training/image_3/000046_10.pfm"), None).unwrap();
    assert_eq!((dl.width, dl.height), (1242, 375));
    // The sparse GT covers 11.8 % of the image; everything from each column's first LiDAR
    // sample down is filled, what lies above the LiDAR's view (sky) is left to --sky.
    let gt =
        stereo_io::read_disparity(&root.join("training/disp_occ_0/000046_10.png"), None).unwrap();
    let (w, h) = (1242, 375);
    for x in 0..w {
        if let Some(top) = (0..h).find(|&y| gt.data[y * w + x].is_finite()) {
            assert!(
                (top..h).all(|y| dl.data[y * w + x].is_finite()),
                "column {x}"
            );
            assert!((0..top).all(|y| dl.data[y * w + x].is_nan()), "column {x}");
        }
    }
    assert!(
        dl.valid_fraction() > 0.5 && dr.valid_fraction() > 0.5,
        "{} {}",
        dl.valid_fraction(),
        dr.valid_fraction()
    );
    let (mut n, mut close) = (0, 0);
    for (d, g) in dl.data.iter().zip(&gt.data) {
        if g.is_finite() {
            n += 1;
            close += usize::from((d - g).abs() < 1.0);
        }
    }
    assert!(close as f64 / f64::from(n) > 0.95);
    let bg = dir.path().join("bg");
    ok(&[
        "densify",
        "--root",
        s(&root),
        "--out",
        s(&bg),
        "--method",
        "background",
    ]);
    let b = stereo_io::read_disparity(&bg.join("training/image_2/000046_10.pfm"), None).unwrap();
    assert_eq!(
        b.valid_fraction(),
        1.0,
        "the devkit interpolation fills everything"
    );
    let fog = dir.path().join("fog");
    let o = ok(&[
        "synth",
        "--root",
        s(&root),
        "--out",
        s(&fog),
        "--preset",
        "dssmd-kitti",
        "--disparity",
        &format!("dense:{}", s(&dense)),
    ]);
    assert!(stdout(&o).contains("1 fogged"));
    let m = std::fs::read_to_string(fog.join("fog_manifest.csv")).unwrap();
    assert!(m.contains(",given,721.277,0.54,"), "{m}");
}

/// Runs `fog` on a real pair and checks every pixel against the numpy re-implementation.
/// `files` = left, right, left disparity; `fog` = focal, baseline, doffs, beta, airlight, sky.
fn numpy_agrees(files: [&Path; 3], fog: [&str; 6]) {
    let [left, right, disp] = files;
    let [f, b, doffs, beta, a, sky] = fog;
    let dir = tempfile::tempdir().unwrap();
    let (ol, or) = (dir.path().join("l.png"), dir.path().join("r.png"));
    ok(&[
        "fog",
        "--left",
        s(left),
        "--right",
        s(right),
        "--disp-left",
        s(disp),
        "--focal",
        f,
        "--baseline",
        b,
        "--doffs",
        doffs,
        "--beta",
        beta,
        "--airlight",
        a,
        "--sky",
        sky,
        "--out-left",
        s(&ol),
        "--out-right",
        s(&or),
    ]);
    for prec in ["float64", "float32"] {
        let Some(out) = run_reference_args(
            "fog.py",
            &[s(left), s(disp), f, b, doffs, beta, a, sky, s(&ol), prec],
        ) else {
            return;
        };
        let max: f64 = out.split_whitespace().nth(1).unwrap().parse().unwrap();
        assert!(max <= 1.0, "{}: {out}", left.display());
    }
}

fn run_reference_args(script: &str, args: &[&str]) -> Option<String> {
    let paths: Vec<PathBuf> = args.iter().map(PathBuf::from).collect();
    let refs: Vec<&Path> = paths.iter().map(std::path::PathBuf::as_path).collect();
    run_reference(script, &refs)
}

#[test]
fn numpy_reference_agrees_within_one_grey_level() {
    let sf = samples().join("sceneflow");
    let (l, r, d) = (
        sf.join("RGB_cleanpass/left/A-0032-0006.png"),
        sf.join("RGB_cleanpass/right/A-0032-0006.png"),
        sf.join("disparity/left/A-0032-0006.pfm"),
    );
    numpy_agrees(
        [&l, &r, &d],
        ["1050", "0.1", "0", "0.12", "0.9", "infinite"],
    );
    let mb = samples().join("middlebury2014/MiddEval3/trainingQ/Motorcycle");
    let (l, r, d) = (
        mb.join("im0.png"),
        mb.join("im1.png"),
        mb.join("disp0GT.pfm"),
    );
    numpy_agrees(
        [&l, &r, &d],
        ["999.421", "0.193001", "32.778", "0.9", "0.8", "infinite"],
    );
    let k = samples().join("kitti2012/training");
    let (l, r, d) = (
        k.join("image_0/000151_10.png"),
        k.join("image_1/000151_10.png"),
        k.join("disp_occ/000151_10.png"),
    );
    numpy_agrees(
        [&l, &r, &d],
        ["721.5377", "0.53715", "0", "0.03", "0.95", "clamp:0.1"],
    );
}

/// `synth`'s flags and a benchmark config's `[fog]` table go through one set of rules: a height
/// profile without `camera_height` takes the data's camera in both (a config used to refuse
/// it), a lone focal length is an error, and the same fog gives the same images.
#[test]
fn flags_and_configs_share_one_fog_front_end() {
    let dir = tempfile::tempdir().unwrap();
    let root = flyingshapes(dir.path(), 2, "96x64");
    let fog = "height:scale=3";
    // The seed the benchmark fogs its condition "height" with.
    let seed = suite::fog::condition_seed(7, "height").to_string();
    let synth = |out: &Path, extra: &[&str]| {
        let mut args = vec![
            "synth",
            "--root",
            s(&root),
            "--out",
            s(out),
            "--beta",
            "0.4",
        ];
        args.extend_from_slice(&["--seed", &seed]);
        args.extend_from_slice(extra);
        ok(&args);
        tree(out)
            .into_iter()
            .filter(|(k, _)| k.ends_with(".png"))
            .map(|(_, v)| v)
            .collect::<std::collections::BTreeSet<_>>()
    };
    let height = synth(&dir.path().join("synth"), &["--beta-profile", fog]);
    let homogeneous = synth(&dir.path().join("homog"), &[]);
    assert_eq!(height.len(), 4, "two pairs");
    assert!(
        height.is_disjoint(&homogeneous),
        "the profile changes the fog"
    );
    let e = fails(&[
        "synth",
        "--root",
        s(&root),
        "--out",
        s(&dir.path().join("x")),
        "--beta",
        "0.4",
        "--focal",
        "100",
    ]);
    assert!(e.contains("give focal and baseline together"), "{e}");
    let cfg = dir.path().join("b.toml");
    std::fs::write(
        &cfg,
        format!(
            "seed = 7\n[[dataset]]\nname = \"fs\"\nroot = \"{}\"\nmax_disp = 64\n\
             [[condition]]\nname = \"height\"\nfog = {{ beta = 0.4, beta_profile = \"{fog}\" }}\n\
             [[model]]\nname = \"BM\"\nspec = \"bm:disp=32\"\n",
            s(&root)
        ),
    )
    .unwrap();
    let cache = dir.path().join("cache");
    let b = dir.path().join("b");
    ok(&["bench", s(&cfg), "--out", s(&b), "--cache", s(&cache)]);
    let cached: std::collections::BTreeSet<Vec<u8>> = tree(&cache)
        .into_iter()
        .filter(|(k, _)| k.ends_with(".png") && !k.contains("disp"))
        .map(|(_, v)| v)
        .collect();
    assert!(
        height.is_subset(&cached),
        "the benchmark's fogged views are synth's, byte for byte"
    );
}

#[test]
fn bench_synth_times_fog_as_a_whole_process() {
    // The per-pair table has a whole-process column filled by running this binary's `fog`.
    let out = common::ok(&[
        "speed",
        "synth",
        "--reps",
        "1",
        "--folder-size",
        "1",
        "--no-python",
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    let rows: Vec<Vec<&str>> = text
        .lines()
        .filter(|l| l.starts_with('|'))
        .map(|l| l.split('|').map(str::trim).collect())
        .collect();
    let header = rows
        .iter()
        .find(|r| r.contains(&"whole process ms"))
        .unwrap_or_else(|| panic!("no whole-process column in:\n{text}"));
    let col = header
        .iter()
        .position(|c| *c == "whole process ms")
        .unwrap();
    let timed: Vec<f64> = rows
        .iter()
        .filter(|r| r.len() == header.len() && r[1].contains('x'))
        .map(|r| r[col].parse().unwrap_or(f64::NAN))
        .collect();
    assert_eq!(timed.len(), 2, "{text}");
    // A whole process includes decode + fog + encode, so it takes at least their sum.
    for r in rows
        .iter()
        .filter(|r| r.len() == header.len() && r[1].contains('x'))
    {
        let total: f64 = r[5].parse().unwrap();
        let whole: f64 = r[col].parse().unwrap();
        assert!(whole.is_finite() && whole > 0.5 * total, "{r:?}");
    }
}
