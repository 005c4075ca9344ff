//! Caches never serve what they should not: a cached prediction with a flipped byte is detected
//! by its checksum and recomputed (the table equals a fresh run's), and a fog manifest row of
//! another output version is refogged by `synth`, not skipped.

mod common;
use common::*;
use std::path::{Path, PathBuf};

const CONFIG: &str = r#"
title = "integrity"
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
name = "dense"
fog = { visibility = 25, airlight = 0.9 }

[[model]]
name = "SGM"
spec = "sgm:disp=24"
"#;

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Every cached disparity (`pred/XX/KEY.pfm`), sorted.
fn cached_predictions(cache: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for d in std::fs::read_dir(cache.join("pred")).unwrap() {
        for f in std::fs::read_dir(d.unwrap().path()).unwrap() {
            let p = f.unwrap().path();
            if p.extension().is_some_and(|e| e == "pfm") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

fn bench(config: &Path, out: &Path, cache: &Path) -> std::process::Output {
    ok(&["bench", s(config), "--out", s(out), "--cache", s(cache)])
}

#[test]
fn a_flipped_byte_in_a_cached_prediction_is_recomputed_not_served() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("c.toml");
    std::fs::write(&config, CONFIG).unwrap();
    let cache = dir.path().join("cache");
    bench(&config, &dir.path().join("first"), &cache);
    let preds = cached_predictions(&cache);
    assert_eq!(preds.len(), 4, "2 samples × 2 conditions: {preds:?}");
    for p in &preds {
        assert!(
            p.with_extension("sha256").is_file(),
            "{} has checksums",
            p.display()
        );
    }
    // Flip one bit of a float's exponent in the map's data (past the PFM header, little-endian
    // floats): a valid disparity becomes another, an invalid one valid, so serving it would
    // change the scores.
    let victim = &preds[1];
    let mut bytes = std::fs::read(victim).unwrap();
    let at = bytes.len() - 4 * 50 + 3;
    bytes[at] ^= 0x40;
    std::fs::write(victim, &bytes).unwrap();
    let o = bench(&config, &dir.path().join("rerun"), &cache);
    // The truth: a fresh cache.
    bench(
        &config,
        &dir.path().join("fresh"),
        &dir.path().join("cache2"),
    );
    for f in ["table.md", "table.csv", "per_sample.csv"] {
        assert_eq!(
            read(&dir.path().join("rerun").join(f)),
            read(&dir.path().join("fresh").join(f)),
            "{f}"
        );
    }
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("warning: cache entry of SGM") && err.contains("recomputed"),
        "{err}"
    );
    assert_ne!(
        std::fs::read(victim).unwrap(),
        bytes,
        "the damaged entry is replaced"
    );
    // A checksum file that is missing (an entry cut off before it was written) is no entry.
    std::fs::remove_file(preds[2].with_extension("sha256")).unwrap();
    let o = bench(&config, &dir.path().join("third"), &cache);
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("no checksum file"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(
        read(&dir.path().join("third/table.csv")),
        read(&dir.path().join("fresh/table.csv"))
    );
    // An intact cache is served without a word.
    let o = bench(&config, &dir.path().join("fourth"), &cache);
    assert!(
        !String::from_utf8_lossy(&o.stderr).contains("warning"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn a_fog_row_of_another_output_version_is_refogged() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("fs");
    generate_flyingshapes(&root, 3, "64x48", 5);
    let out = dir.path().join("fog");
    let synth = || {
        stdout(&ok(&[
            "synth",
            "--root",
            s(&root),
            "--out",
            s(&out),
            "--preset",
            "dssmd-sceneflow",
            "--seed",
            "3",
        ]))
    };
    synth();
    let manifest = out.join("fog_manifest.csv");
    let before = read(&manifest);
    let tag = format!(",{}\n", fogsynth::FOG_OUTPUT.tag());
    assert_eq!(
        before.matches(tag.as_str()).count(),
        3,
        "each row records the fog's output version: {before}"
    );
    assert!(synth().contains("0 fogged, 3 up to date"));
    // One row as an older fogbench wrote it: same settings and hashes, older fog code.
    let old = before.replacen(tag.as_str(), ",fog@0\n", 1);
    std::fs::write(&manifest, old).unwrap();
    let o = synth();
    assert!(o.contains("1 fogged, 2 up to date"), "{o}");
    assert_eq!(
        read(&manifest),
        before,
        "the row is rewritten at this version"
    );
}

/// Every `pred/XX/ALIAS.latest` with the key and versions it names.
fn aliases(cache: &Path) -> Vec<(PathBuf, String, String)> {
    let mut out = Vec::new();
    for d in std::fs::read_dir(cache.join("pred")).unwrap() {
        for f in std::fs::read_dir(d.unwrap().path()).unwrap() {
            let p = f.unwrap().path();
            if p.extension().is_some_and(|e| e == "latest") {
                let text = read(&p);
                let (k, tag) = text.trim_end().split_once(' ').expect("KEY TAG");
                out.push((p.clone(), k.to_string(), tag.to_string()));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn an_older_versions_entry_is_recomputed_unless_offline_asks_for_it_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("c.toml");
    std::fs::write(&config, CONFIG).unwrap();
    let cache = dir.path().join("cache");
    bench(&config, &dir.path().join("fresh"), &cache);
    let found = aliases(&cache);
    assert_eq!(found.len(), 4, "one alias per entry: {found:?}");
    // A simulated upgrade: every entry as an older fogbench left it, under the key of another
    // output version (`sgm@0`), the alias naming it; this version's entries are not there.
    let pred = cache.join("pred");
    let mut old_keys = Vec::new();
    for (alias, key, tag) in &found {
        assert!(tag.starts_with("sgm@"), "{tag}");
        let old = stereo_io::hash::sha256_hex(format!("{key} old"));
        let (from, to) = (pred.join(&key[..2]), pred.join(&old[..2]));
        std::fs::create_dir_all(&to).unwrap();
        std::fs::rename(
            from.join(format!("{key}.pfm")),
            to.join(format!("{old}.pfm")),
        )
        .unwrap();
        let sums = read(&from.join(format!("{key}.sha256"))).replace(key.as_str(), &old);
        std::fs::write(to.join(format!("{old}.sha256")), sums).unwrap();
        std::fs::remove_file(from.join(format!("{key}.sha256"))).unwrap();
        std::fs::write(alias, format!("{old} sgm@0\n")).unwrap();
        old_keys.push((key.clone(), old, tag.clone()));
    }
    // --offline: the old entries are served as they are, each with a warning naming the
    // entry and both versions; nothing is recomputed.
    let o = ok(&[
        "bench",
        s(&config),
        "--out",
        s(&dir.path().join("offline")),
        "--cache",
        s(&cache),
        "--offline",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        err.matches("warning: --offline: cache entry").count(),
        4,
        "{err}"
    );
    for (key, old, tag) in &old_keys {
        assert!(err.contains(&format!("{old}.pfm")), "{err}");
        assert!(!pred.join(&key[..2]).join(format!("{key}.pfm")).exists());
        assert!(
            err.contains(&format!("made by sgm@0, not this fogbench's {tag}")),
            "{err}"
        );
    }
    assert_eq!(
        read(&dir.path().join("offline/table.csv")),
        read(&dir.path().join("fresh/table.csv"))
    );
    // By default they are recomputed, silently, under this version's keys.
    let o = bench(&config, &dir.path().join("rerun"), &cache);
    assert!(
        !String::from_utf8_lossy(&o.stderr).contains("warning"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for (key, _, _) in &old_keys {
        assert!(pred.join(&key[..2]).join(format!("{key}.pfm")).is_file());
    }
    assert_eq!(
        read(&dir.path().join("rerun/table.csv")),
        read(&dir.path().join("fresh/table.csv"))
    );
}
