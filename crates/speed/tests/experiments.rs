//! The experiments at their smallest settings on the repository's samples: the tables' shape,
//! and the kinds of error a caller can match on.

use speed::BenchError;
use std::path::{Path, PathBuf};

/// The repository root: it holds `datasets/samples` and `benches`, as `assets::base()` does.
fn base() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn eval_table_has_a_row_per_protocol_and_the_folder_size_in_its_header() {
    let o = speed::bench_eval::Options {
        reps: 1,
        frames: 2,
        python: false,
    };
    let t = speed::bench_eval::run(&base(), &o).unwrap();
    assert_eq!(t.header.len(), 5);
    assert_eq!(t.header[3], "folder s, 1 thread (2 frames)");
    let names: Vec<&str> = t.rows.iter().map(|r| r[0].as_str()).collect();
    assert_eq!(names, speed::bench_eval::PROTOCOLS);
    assert!(t.rows.iter().all(|r| r.len() == t.header.len()));
    assert!(t.markdown().starts_with("| protocol | 1 frame ms"));
}

#[test]
fn synth_report_has_the_pair_and_throughput_tables() {
    let o = speed::bench_synth::Options {
        reps: 1,
        folder_size: 1,
        python: false,
        exe: None,
    };
    let r = speed::bench_synth::run(&base(), &o).unwrap();
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
    assert_eq!(r.tables.len(), 2);
    for t in &r.tables {
        assert_eq!(t.rows.len(), speed::bench_synth::CASES.len());
        assert!(t.rows.iter().all(|row| row.len() == t.header.len()));
    }
    assert!(r.tables[1].caption.contains("1 pairs"));
}

#[test]
fn a_missing_reference_script_is_a_warning_with_its_path() {
    // A base without `benches/`: the numpy comparison is skipped, the table still made.
    let tmp = tempfile::tempdir().unwrap();
    std::os::unix::fs::symlink(
        base().join("datasets").canonicalize().unwrap(),
        tmp.path().join("datasets"),
    )
    .unwrap();
    let o = speed::bench_synth::Options {
        reps: 1,
        folder_size: 1,
        python: true,
        exe: None,
    };
    let r = speed::bench_synth::run(tmp.path(), &o).unwrap();
    assert_eq!(r.warnings.len(), 2, "{:?}", r.warnings);
    let w = &r.warnings[0];
    assert!(w.contains("synth_numpy.py") || w.contains("python3"), "{w}");
    assert_eq!(r.tables[0].rows[0].last().map(String::as_str), Some("-"));
}

#[test]
fn errors_have_kinds() {
    assert!(matches!(
        speed::bench_sgm::child("bm", "left.png,right.png"),
        Err(BenchError::ChildSpec { .. })
    ));
    assert!(matches!(
        speed::bench_sgm::child("bm", "/nonexistent/l.png,/nonexistent/r.png,64"),
        Err(BenchError::Io(_))
    ));
    assert!(matches!(
        speed::bench_sgm::child("no-such-model", "l,r,64"),
        Err(BenchError::Io(_) | BenchError::Models(_))
    ));
    let dehaze = speed::bench_dehaze::Options {
        preset: "nope".into(),
        blocks: None,
        size: (32, 32),
        batch: 1,
        reps: 1,
        pytorch: None,
    };
    match speed::bench_dehaze::run(&dehaze) {
        Err(BenchError::UnknownPreset { kind, preset, .. }) => {
            assert_eq!((kind, preset.as_str()), ("dehaze", "nope"));
        }
        Err(e) => panic!("{e:?}"),
        Ok(_) => panic!("an unknown preset ran"),
    }
    let joint = speed::bench_joint::Options {
        presets: vec!["nope".into()],
        cfdnet: vec![],
        size: (64, 128),
        crop: (64, 128),
        batch: 1,
        reps: 1,
    };
    let mut rows = speed::bench_joint::run(&joint).rows;
    assert!(matches!(
        rows.next(),
        Some(Err(BenchError::UnknownPreset { kind: "joint", .. }))
    ));
    use speed::cfdnet_speed::measure;
    use speed::harness::Phase;
    assert!(matches!(
        measure("tiny", Phase::Inference, (33, 64), 1, 1, 1),
        Err(BenchError::Size { h: 33, .. })
    ));
}

#[test]
fn dehaze_rows_stream_under_a_right_aligned_header() {
    let o = speed::bench_dehaze::Options {
        preset: "aod-net".into(),
        blocks: None,
        size: (16, 16),
        batch: 1,
        reps: 1,
        pytorch: None,
    };
    let t = speed::bench_dehaze::run(&o).unwrap();
    assert!(t.caption.starts_with("aod-net 16x16, "), "{}", t.caption);
    assert_eq!(
        t.markdown_header(),
        "| mode | fogbench s | PyTorch s | ratio | fogbench peak MB |\n|---|---:|---:|---:|---:|"
    );
    let rows: Vec<Vec<String>> = t.rows.collect::<Result<_, _>>().unwrap();
    let modes: Vec<&str> = rows.iter().map(|r| r[0].as_str()).collect();
    assert_eq!(modes, ["inference", "train-step"]);
    assert_eq!(rows[0][2], "—");
}
