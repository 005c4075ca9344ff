//! `fogbench bench` on a tiny config (2 FlyingShapes scenes, 2 fog levels, SGM and BM, a
//! failing external command): table shape, numbers equal to `fogbench eval` run by hand, a rerun
//! served from the cache with identical output, the failure reported; and `fogbench demo`.

mod common;
use common::*;
use std::path::{Path, PathBuf};

const CONFIG: &str = r#"
title = "tiny"
seed = 3

[[dataset]]
name = "fs"
flyingshapes = { count = 2, width = 96, height = 64, seed = 5 }
protocol = "sceneflow"
metrics = ["epe", "bad3"]
max_disp = 24

[[condition]]
name = "clean"

[[condition]]
name = "light"
fog = { visibility = 120, airlight = 0.9 }

[[condition]]
name = "dense"
fog = { visibility = 25, airlight = 0.9 }

[[model]]
name = "SGM"
spec = "sgm:disp=24"

[[model]]
name = "BM"
spec = "bm:disp=24"

[[model]]
name = "broken"
spec = "cmd:sh -c 'echo no disparity here >&2; exit 3' {left} {right} {out}"

[figures]
qualitative = ["fs/000001"]
"#;

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The value of (condition, method, metric) in table.csv's main table.
fn csv_value(csv: &str, method: &str, condition: &str, metric: &str) -> Option<f64> {
    use suite::table_csv::{TABLE_HEADER, TableLine};
    stereo_io::csv::read_rows::<TableLine>(csv.as_bytes(), &TABLE_HEADER).find_map(|r| {
        let (_, l) = r.expect("table.csv reads back");
        (l.table == "main" && l.method == method && l.condition == condition && l.metric == metric)
            .then(|| l.value.parse().ok())
            .flatten()
    })
}

/// The files that must not change between runs of the same config and inputs.
fn tables_of(out: &Path) -> Vec<(&'static str, String)> {
    [
        "table.md",
        "table.csv",
        "table.tex",
        "per_sample.csv",
        "metrics.csv",
    ]
    .into_iter()
    .map(|f| (f, read(&out.join(f))))
    .collect()
}

fn generated_root(cache: &Path) -> PathBuf {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(cache.join("data"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(dirs.len(), 1, "{dirs:?}");
    dirs.remove(0)
}

#[test]
fn bench_tables_match_eval_rerun_hits_the_cache_and_failures_are_reported() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("tiny.toml");
    std::fs::write(&cfg, CONFIG).unwrap();
    let (out, cache) = (dir.path().join("res"), dir.path().join("cache"));
    let run = || ok(&["bench", s(&cfg), "--out", s(&out), "--cache", s(&cache)]);
    let o = run();
    assert!(stdout(&o).contains("3 cells failed"), "{}", stdout(&o));

    // Shape: one row per model, clean and both fog levels × EPE and bad-3.
    let md = read(&out.join("table.md"));
    assert!(md.contains(
        "| Method | clean EPE ↓ | clean bad3 (%) ↓ | light EPE ↓ | light bad3 (%) ↓ | dense EPE ↓ | dense bad3 (%) ↓ |"
    ), "{md}");
    for m in ["| SGM |", "| BM |", "| broken |"] {
        assert_eq!(md.matches(m).count(), 1, "{m} in\n{md}");
    }
    // The failing command is a row of "failed" cells with the reason listed.
    let broken = md.lines().find(|l| l.starts_with("| broken |")).unwrap();
    assert_eq!(broken.matches("failed").count(), 6, "{broken}");
    assert!(
        md.contains("## Failed") && md.contains("broken on fs / dense: 2 of 2 samples failed"),
        "{md}"
    );
    assert!(
        md.contains("exit") || md.contains("status"),
        "reason missing:\n{md}"
    );

    // Every number equals `fogbench eval` on the written predictions.
    let csv = read(&out.join("table.csv"));
    let root = generated_root(&cache);
    for cond in ["clean", "light", "dense"] {
        for (label, slug) in [("SGM", "SGM"), ("BM", "BM")] {
            let preds = out.join("predictions/fs").join(cond).join(slug);
            let j: serde_json::Value = serde_json::from_slice(
                &ok(&[
                    "eval",
                    "--root",
                    s(&root),
                    "--pred",
                    s(&preds),
                    "--protocol",
                    "sceneflow",
                    "--json",
                    "-",
                ])
                .stdout,
            )
            .unwrap();
            for key in ["epe", "bad3"] {
                let by_hand = j[key].as_f64().unwrap();
                let table = csv_value(&csv, label, cond, key).unwrap();
                assert!(
                    (by_hand - table).abs() <= 1e-12 * by_hand.abs().max(1.0),
                    "{label} {cond} {key}: table {table} vs eval {by_hand}"
                );
            }
        }
    }
    // Fog hurts: SGM's EPE grows from clean to dense fog.
    let epe = |c| csv_value(&csv, "SGM", c, "epe").unwrap();
    assert!(
        epe("dense") > epe("clean"),
        "{} vs {}",
        epe("dense"),
        epe("clean")
    );

    // Per-sample rows: 3 models × 3 conditions × 2 samples, the broken ones failed.
    let ps = read(&out.join("per_sample.csv"));
    assert_eq!(ps.lines().count(), 1 + 18, "{ps}");
    assert_eq!(
        ps.lines()
            .filter(|l| l.contains(",broken,") && l.contains("failed"))
            .count(),
        6
    );
    // metrics.csv says what each key means, from the metrics crate.
    let legend = read(&out.join("metrics.csv"));
    let lines: Vec<suite::table_csv::MetricLine> =
        stereo_io::csv::read_rows(legend.as_bytes(), &suite::table_csv::METRICS_HEADER)
            .map(|r| r.expect("metrics.csv reads back").1)
            .collect();
    let find = |k: &str| lines.iter().find(|l| l.dataset == "fs" && l.metric == k);
    let epe = find("epe").expect("epe described");
    assert_eq!(
        (
            epe.label.as_str(),
            epe.unit.as_str(),
            epe.better.as_str(),
            epe.stored_as.as_str()
        ),
        ("EPE", "pixels", "lower", "")
    );
    let bad = lines
        .iter()
        .find(|l| l.metric.starts_with("bad"))
        .expect("a bad-τ rate");
    assert_eq!(
        (bad.unit.as_str(), bad.stored_as.as_str()),
        ("rate", "fraction")
    );
    assert!(bad.label.ends_with(" (%)"), "{}", bad.label);
    let grid = out.join("qualitative-fs-000001.png");
    let img = image::open(&grid).unwrap();
    assert_eq!(img.width() as usize, 3 * (96 + 4) + 4);
    let report = read(&out.join("report.md"));
    for want in [
        "sha256",
        "fog seed: 3",
        "table.csv",
        "qualitative-fs-000001.png",
        "| SGM | `sgm:disp=24` | 6 | 0 |",
    ] {
        assert!(report.contains(want), "{want} not in report:\n{report}");
    }

    // A rerun computes nothing it has and writes identical tables.
    let before = tables_of(&out);
    run();
    let report = read(&out.join("report.md"));
    assert!(
        report.contains("| SGM | `sgm:disp=24` | 0 | 6 |"),
        "{report}"
    );
    assert!(report.contains("| BM | `bm:disp=24` | 0 | 6 |"), "{report}");
    assert_eq!(tables_of(&out), before, "tables changed on rerun");

    // Recomputed from nothing on one thread: the same bytes.
    let (out1, cache1) = (dir.path().join("res1"), dir.path().join("cache1"));
    ok(&[
        "--threads",
        "1",
        "bench",
        s(&cfg),
        "--out",
        s(&out1),
        "--cache",
        s(&cache1),
    ]);
    assert!(read(&out1.join("report.md")).contains("| SGM | `sgm:disp=24` | 6 | 0 |"));
    assert_eq!(tables_of(&out1), before, "tables differ on one thread");
}

#[test]
fn bench_config_errors_name_the_file_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("bad.toml");
    std::fs::write(&cfg, CONFIG.replace("metrics = ", "metrix = ")).unwrap();
    let e = fails(&["bench", s(&cfg), "--out", s(&dir.path().join("o"))]);
    assert!(e.contains("bad.toml") && e.contains("metrix"), "{e}");
    std::fs::write(&cfg, CONFIG.replace("count = 2", "count = 0")).unwrap();
    let e = fails(&["bench", s(&cfg), "--out", s(&dir.path().join("o"))]);
    assert!(e.contains("count ≥ 1"), "{e}");
}

#[test]
fn demo_writes_the_report_with_every_model_and_dataset() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let o = ok(&["demo", "--out", s(&out), "--count", "1"]);
    assert!(stdout(&o).contains("0 cells failed"), "{}", stdout(&o));
    let md = read(&out.join("table.md"));
    for ds in [
        "flyingshapes",
        "sceneflow",
        "kitti2015",
        "kitti2012",
        "middlebury2014",
    ] {
        assert!(md.contains(&format!("## {ds} (")), "{ds} missing:\n{md}");
    }
    for m in [
        "SGM",
        "DCP+SGM",
        "CFDNet small (student)",
        "CFDNet small (teacher*)",
    ] {
        // One row in each of the five dataset tables and in the sweep's two (EPE, P1).
        assert_eq!(md.matches(&format!("| {m} |")).count(), 7, "{m}:\n{md}");
    }
    for f in [
        "robustness.png",
        "report.md",
        "qualitative-kitti2015-000046_10.png",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
}

#[test]
fn ablation_rows_are_the_mean_and_deviation_of_the_training_seeds() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("t.toml"),
        "stage = \"student-c\"\nsteps = 2\nbatch = 1\niters = 2\n[data]\ncount = 2\nwidth = 96\nheight = 64\n[augment]\ncrop = [64, 96]\n",
    )
    .unwrap();
    let config = r#"
title = "seeds"
seed = 3

[[dataset]]
name = "fs"
flyingshapes = { count = 2, width = 96, height = 64, seed = 5 }
protocol = "sceneflow"
metrics = ["epe", "bad3"]
max_disp = 24

[[condition]]
name = "clean"

[[model]]
name = "Net"
spec = "cfdnet:{weights}"
train = { config = "t.toml", out = "runs/net", seeds = [1, 2] }

[tables]
ablation = ["Net"]
"#;
    // Relative paths in a config are relative to the current folder.
    let config = config
        .replace("\"t.toml\"", &format!("{:?}", dir.path().join("t.toml")))
        .replace(
            "\"runs/net\"",
            &format!("{:?}", dir.path().join("runs/net")),
        );
    let cfg = dir.path().join("b.toml");
    std::fs::write(&cfg, &config).unwrap();
    let out = dir.path().join("res");
    let cache = dir.path().join("cache");
    ok(&["bench", s(&cfg), "--out", s(&out), "--cache", s(&cache)]);

    // One run per seed, each with its own weights.
    let w =
        |s: u64| std::fs::read(dir.path().join(format!("runs/net/seed-{s}/model.cfd"))).unwrap();
    assert_ne!(w(1), w(2), "the seeds trained the same weights");

    let md = read(&out.join("table.md"));
    for row in ["| Net · seed 1 |", "| Net · seed 2 |"] {
        assert_eq!(md.matches(row).count(), 1, "{row} in\n{md}");
    }
    let abl = md
        .split("## Ablation on fs")
        .nth(1)
        .expect("ablation table");
    let line = abl
        .lines()
        .find(|l| l.starts_with("| Net |"))
        .expect("Net row");
    assert_eq!(line.matches(" ± ").count(), 2, "{line}");

    // The mean of the two rows and their sample standard deviation, from table.csv.
    let csv = read(&out.join("table.csv"));
    assert!(csv.starts_with("table,dataset,method,condition,metric,value,status,std,n\n"));
    for metric in ["epe", "bad3"] {
        let a = csv_value(&csv, "Net · seed 1", "clean", metric).unwrap();
        let b = csv_value(&csv, "Net · seed 2", "clean", metric).unwrap();
        let f: Vec<&str> = csv
            .lines()
            .find(|l| l.starts_with(&format!("ablation,fs,Net,clean,{metric},")))
            .expect("ablation line")
            .split(',')
            .collect();
        let (mean, sd): (f64, f64) = (f[5].parse().unwrap(), f[7].parse().unwrap());
        assert!(
            (mean - (a + b) / 2.0).abs() < 1e-9,
            "{metric}: {mean} vs {a}, {b}"
        );
        assert!(
            (sd - (a - b).abs() / 2f64.sqrt()).abs() < 1e-9,
            "{metric}: sd {sd}"
        );
        assert_eq!(f[8], "2");
    }

    // A repeated seed is a config error naming the model.
    std::fs::write(&cfg, config.replace("seeds = [1, 2]", "seeds = [1, 1]")).unwrap();
    let e = fails(&["bench", s(&cfg), "--out", s(&out), "--cache", s(&cache)]);
    assert!(
        e.contains("b.toml") && e.contains("Net") && e.contains("repeats"),
        "{e}"
    );
}

#[test]
fn two_shards_then_a_plain_run_give_the_tables_of_one_run() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("sharded.toml");
    // Three scenes: shard 1/2 takes 000000 and 000002, shard 2/2 takes 000001.
    let text = CONFIG
        .replace("count = 2,", "count = 3,")
        .replace(
            "[[model]]\nname = \"broken\"\nspec = \"cmd:sh -c 'echo no disparity here >&2; exit 3' {left} {right} {out}\"\n",
            "",
        );
    std::fs::write(&cfg, &text).unwrap();
    let (one, one_cache) = (dir.path().join("one"), dir.path().join("c1"));
    ok(&["bench", s(&cfg), "--out", s(&one), "--cache", s(&one_cache)]);

    let (split, cache) = (dir.path().join("split"), dir.path().join("c2"));
    for shard in ["1/2", "2/2"] {
        let out = dir.path().join("shard-out");
        let text = stdout(&ok(&[
            "bench",
            s(&cfg),
            "--out",
            s(&out),
            "--cache",
            s(&cache),
            "--shard",
            shard,
        ]));
        // 2 models × 3 conditions × its samples.
        let want = if shard == "1/2" { 12 } else { 6 };
        assert!(
            text.contains(&format!("{want} predictions computed, 0 found")),
            "{text}"
        );
        assert!(!out.exists(), "a shard writes no results");
    }
    ok(&["bench", s(&cfg), "--out", s(&split), "--cache", s(&cache)]);
    let report = read(&split.join("report.md"));
    for f in ["table.md", "table.csv", "per_sample.csv"] {
        assert_eq!(read(&one.join(f)), read(&split.join(f)), "{f}\n{report}");
    }
    // A shard does not train: missing weights are an error naming the model.
    let trained = format!(
        "{text}\n[[model]]\nname = \"Net\"\nspec = \"cfdnet:{{weights}}\"\ntrain = {{ config = \"none.toml\", out = \"{}\" }}\n",
        s(&dir.path().join("net"))
    );
    let cfg2 = dir.path().join("trained.toml");
    std::fs::write(&cfg2, trained).unwrap();
    let e = fails(&["bench", s(&cfg2), "--cache", s(&cache), "--shard", "1/2"]);
    assert!(e.contains("Net") && e.contains("does not train"), "{e}");
    let e = fails(&["bench", s(&cfg), "--shard", "3/2"]);
    assert!(e.contains("1 ≤ I ≤ N"), "{e}");
}
