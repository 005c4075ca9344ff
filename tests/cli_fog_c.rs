//! The fog robustness standard end to end: `synth --imagenet-c` fogs each pair as `fog
//! --imagenet-c` fogs one image with the numpy seed its manifest records (the same fractal on
//! both views); `bench` with `[[severity]]` scales writes scores whose reference CE is exactly
//! 1 and whose other CEs are the ratio of the error sums, byte-identical across thread counts;
//! a reference model missing from the config is an error naming the key.

mod common;
use common::*;
use std::path::Path;

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn synth_imagenet_c_is_the_one_image_fog_with_the_recorded_seed() {
    let dir = tempfile::tempdir().unwrap();
    let fs = dir.path().join("fs");
    generate_flyingshapes(&fs, 2, "64x48", 4);
    let out = dir.path().join("out");
    let args = [
        "synth",
        "--root",
        s(&fs),
        "--out",
        s(&out),
        "--imagenet-c",
        "3",
        "--seed",
        "7",
    ];
    ok(&args);
    let manifest = read(&out.join("fog_manifest.csv"));
    let mut seeds = Vec::new();
    for line in manifest.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        // beta and visibility say there is no β; options carry the severity and numpy seed.
        assert_eq!((f[3], f[4]), ("-", "-"), "{line}");
        let seed = f[10]
            .strip_prefix("imagenet-c severity=3 numpy_seed=")
            .unwrap_or_else(|| panic!("{line}"));
        seeds.push(seed.to_string());
        for (col, view) in [(1, "l"), (2, "r")] {
            let one = dir.path().join(format!("{}-{view}.png", f[0]));
            ok(&[
                "fog",
                "--imagenet-c",
                "3",
                "--seed",
                seed,
                "--left",
                s(&fs.join(f[col])),
                "--out-left",
                s(&one),
            ]);
            assert!(
                std::fs::read(&one).unwrap() == std::fs::read(out.join(f[col])).unwrap(),
                "{} differs from fog --imagenet-c 3 --seed {seed}",
                f[col]
            );
        }
    }
    assert_eq!(seeds.len(), 2);
    assert_ne!(seeds[0], seeds[1], "each sample draws its own seed");
    // A rerun finds everything up to date.
    let again = stdout(&ok(&args));
    assert!(again.contains("0 fogged, 2 up to date"), "{again}");
}

#[test]
fn synth_median_transmission_puts_the_median_valid_pixel_at_t() {
    let dir = tempfile::tempdir().unwrap();
    let fs = dir.path().join("fs");
    generate_flyingshapes(&fs, 1, "64x48", 6);
    let out = dir.path().join("out");
    ok(&[
        "synth",
        "--root",
        s(&fs),
        "--out",
        s(&out),
        "--median-transmission",
        "0.3",
        "--write-transmission",
    ]);
    let ds = stereo_io::layout::discover(&fs, None, &Default::default()).unwrap();
    let sample = &ds.samples[0];
    let gt = sample.read_disp_left(None).unwrap().unwrap();
    let t = stereo_io::read_disparity(
        &fogsynth::synth::transmission_path(&out, &sample.id, true),
        None,
    )
    .unwrap();
    // T falls with depth, so the median T over the valid GT pixels is T at the median depth.
    let mut at_valid: Vec<f32> = gt
        .data
        .iter()
        .zip(&t.data)
        .filter(|(d, _)| d.is_finite() && **d > 0.0)
        .map(|(_, t)| *t)
        .collect();
    at_valid.sort_by(f32::total_cmp);
    let median = at_valid[at_valid.len() / 2];
    assert!((median - 0.3).abs() < 2e-3, "median transmission {median}");
}

const CONFIG: &str = r#"
title = "fog-c tiny"
seed = 2

[[dataset]]
name = "fs"
flyingshapes = { count = 2, width = 96, height = 64, seed = 5 }
protocol = "sceneflow"
metrics = ["epe"]
max_disp = 24

[[condition]]
name = "clean"

[[severity]]
name = "T"
scheme = "transmission"
levels = [0.6, 0.2]
fog = { airlight = 0.9 }

[[severity]]
name = "ic"
scheme = "imagenet-c"
levels = [1, 4]

[[model]]
name = "SGM"
spec = "sgm:disp=24"

[[model]]
name = "BM"
spec = "bm:disp=24"

[figures]
qualitative = ["fs/000001"]
condition = "T-s2"
"#;

/// Debian's `chromium`, if installed; without it the browser check skips, unless
/// `FOGBENCH_REQUIRE_CHROMIUM` is set (CI), where a missing one fails.
fn chromium() -> Option<std::process::Command> {
    let found = std::process::Command::new("chromium")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if found {
        let mut c = std::process::Command::new("chromium");
        c.args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
        ]);
        return Some(c);
    }
    if std::env::var_os("FOGBENCH_REQUIRE_CHROMIUM").is_some() {
        panic!("FOGBENCH_REQUIRE_CHROMIUM is set but chromium is not installed");
    }
    eprintln!(
        "SKIPPED: chromium not found; install Debian's chromium to check the leaderboard page"
    );
    None
}

/// The page in a real headless Chromium: no console error, `#sort=1desc` puts the largest mCE
/// (BM's) first where the written order has SGM first, and a screenshot is not blank.
fn leaderboard_in_a_browser(page: &Path, tmp: &Path) {
    let Some(mut c) = chromium() else {
        return;
    };
    let url = |hash: &str| format!("file://{}{hash}", s(page));
    let out = c
        .args([
            "--enable-logging=stderr",
            "--v=0",
            "--dump-dom",
            &url("#sort=1desc"),
        ])
        .output()
        .expect("chromium runs");
    let dom = String::from_utf8_lossy(&out.stdout);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !err.contains("Uncaught") && !err.contains(":CONSOLE"),
        "console messages: {err}"
    );
    let body = dom.split("<tbody>").nth(1).expect("the table in the DOM");
    let (bm, sgm) = (body.find(">BM<"), body.find(">SGM<"));
    assert!(
        bm.is_some() && sgm.is_some() && bm < sgm,
        "not sorted: {body}"
    );
    assert!(
        dom.contains("class=\"desc\""),
        "the heading shows the order"
    );
    let written = read(page);
    let w = written.split("<tbody>").nth(1).unwrap();
    assert!(
        w.find(">SGM<") < w.find(">BM<"),
        "the written order differs"
    );
    let shot = tmp.join("shot.png");
    let mut c = chromium().unwrap();
    let o = c
        .args([
            &format!("--screenshot={}", s(&shot)),
            "--window-size=900,700",
            &url(""),
        ])
        .output()
        .expect("chromium runs");
    assert!(
        shot.is_file(),
        "no screenshot: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let img = stereo_io::read_image(&shot).unwrap();
    let mut grey: Vec<u32> = img.data.iter().map(|v| (v * 255.0) as u32).collect();
    grey.sort_unstable();
    grey.dedup();
    assert!(
        grey.len() > 16,
        "a near-blank screenshot ({} levels)",
        grey.len()
    );
}

/// `scores.csv` values by `scale|dataset|method|score|level`.
fn scores(csv: &str) -> std::collections::BTreeMap<String, f64> {
    csv.lines()
        .skip(1)
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let v = f[7].parse().ok()?;
            Some(([f[0], f[2], f[4], f[5], f[6]].join("|"), v))
        })
        .collect()
}

#[test]
fn severity_scores_against_the_reference_are_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("fog-c.toml");
    std::fs::write(&cfg, CONFIG).unwrap();
    let run = |threads: &str, name: &str| {
        let out = dir.path().join(name);
        ok(&[
            "--threads",
            threads,
            "bench",
            s(&cfg),
            "--out",
            s(&out),
            "--cache",
            s(&dir.path().join(format!("cache-{name}"))),
        ]);
        out
    };
    let a = run("1", "a");
    let b = run("2", "b");
    for f in [
        "scores.csv",
        "scores.md",
        "scores.tex",
        "table.csv",
        "leaderboard.html",
    ] {
        assert_eq!(
            read(&a.join(f)),
            read(&b.join(f)),
            "{f} differs across threads"
        );
    }
    // Two shards into a third cache, then a plain run: the same bytes again.
    let cache = dir.path().join("cache-sharded");
    for shard in ["1/2", "2/2"] {
        ok(&[
            "bench",
            s(&cfg),
            "--out",
            s(&dir.path().join("unused")),
            "--cache",
            s(&cache),
            "--shard",
            shard,
        ]);
    }
    let c = dir.path().join("c");
    ok(&["bench", s(&cfg), "--out", s(&c), "--cache", s(&cache)]);
    for f in ["scores.csv", "leaderboard.html"] {
        assert_eq!(
            read(&a.join(f)),
            read(&c.join(f)),
            "{f} differs after shards"
        );
    }
    leaderboard_in_a_browser(&a.join("leaderboard.html"), dir.path());
    let sc = scores(&read(&a.join("scores.csv")));
    let get = |scale: &str, method: &str, score: &str, level: &str| {
        let ds = if score.starts_with('m') { "" } else { "fs" };
        sc.get(&[scale, ds, method, score, level].join("|"))
            .copied()
            .unwrap_or_else(|| panic!("no {scale} {method} {score} {level}"))
    };
    for scale in ["T", "ic"] {
        assert_eq!(get(scale, "SGM", "ce", ""), 1.0);
        assert_eq!(get(scale, "SGM", "mce", ""), 1.0);
        let sum = |m: &str| get(scale, m, "error", "1") + get(scale, m, "error", "2");
        let ce = get(scale, "BM", "ce", "");
        assert!((ce - sum("BM") / sum("SGM")).abs() < 1e-12, "{scale}: {ce}");
        let rr = get(scale, "BM", "rr", "");
        let clean = get(scale, "BM", "error", "clean");
        assert!(
            (rr - clean / (sum("BM") / 2.0)).abs() < 1e-12,
            "{scale}: {rr}"
        );
    }
    // The levels are real fog: the densest is worse for SGM than clean.
    assert!(get("T", "SGM", "error", "2") > get("T", "SGM", "error", "clean"));
    let report = read(&a.join("report.md"));
    assert!(report.contains("## Fog robustness scores"), "{report}");
    // A reference the config does not have is an error naming the key.
    std::fs::write(
        &cfg,
        CONFIG.replacen("[[model]]", "[scores]\nreference = \"DCP\"\n\n[[model]]", 1),
    )
    .unwrap();
    let e = fails(&["bench", s(&cfg), "--out", s(&dir.path().join("d"))]);
    assert!(e.contains("scores.reference") && e.contains("DCP"), "{e}");
}
