//! Helpers shared by the end-to-end tests: running the built binary and the numpy references.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_fogbench"))
}

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn samples() -> PathBuf {
    repo().join("datasets/samples")
}

/// A path as the `&str` the binary's arguments take.
pub fn s(p: &Path) -> &str {
    p.to_str().expect("a UTF-8 path")
}

/// Runs fogbench with `args` and `--json -`; its report.
pub fn json_of(args: &[&str]) -> serde_json::Value {
    let mut a = args.to_vec();
    a.extend(["--json", "-"]);
    serde_json::from_slice(&ok(&a).stdout).expect("a JSON report")
}

/// `eval --protocol sceneflow` of the predictions in `pred` against the FlyingShapes ground truth
/// under `fs`: the EPE, after checking that all `count` samples were scored.
pub fn sceneflow_epe(pred: &Path, fs: &Path, count: usize) -> f64 {
    let v = json_of(&[
        "eval",
        "--pred",
        s(pred),
        "--gt",
        s(&fs.join("disparity/left")),
        "--protocol",
        "sceneflow",
    ]);
    assert_eq!(v["samples"], count as u64, "{v}");
    v["epe"].as_f64().expect("an EPE")
}

/// Runs fogbench with `args`; panics with its output if it fails.
pub fn ok(args: &[&str]) -> Output {
    let out = Command::new(bin())
        .args(args)
        .output()
        .expect("fogbench runs");
    succeeded(out, "fogbench", args)
}

/// `out` of `what` run with `args`, after asserting that it succeeded (its output in the panic
/// message when not).
pub fn succeeded(out: Output, what: &str, args: &[&str]) -> Output {
    assert!(
        out.status.success(),
        "{what} {args:?} failed:\nstdout: {}\nstderr: {}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Runs fogbench expecting failure; returns its stderr.
pub fn fails(args: &[&str]) -> String {
    let out = Command::new(bin())
        .args(args)
        .output()
        .expect("fogbench runs");
    assert!(
        !out.status.success(),
        "fogbench {args:?} should have failed:\nstdout: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    String::from_utf8_lossy(&out.stderr).into_owned()
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// `python3` if it can import numpy. Without numpy the caller skips, unless
/// `FOGBENCH_REQUIRE_NUMPY` is set (CI), where a missing numpy fails the test.
pub fn python_with_numpy() -> Option<Command> {
    let ok = Command::new("python3")
        .args(["-c", "import numpy"])
        .output()
        .is_ok_and(|o| o.status.success());
    if ok {
        return Some(Command::new("python3"));
    }
    if std::env::var_os("FOGBENCH_REQUIRE_NUMPY").is_some() {
        panic!("numpy is required (FOGBENCH_REQUIRE_NUMPY is set) but python3 cannot import it");
    }
    eprintln!("SKIPPED: python3 with numpy not found; install numpy to run this reference check");
    None
}

/// Runs a reference script from `tests/reference/` with arguments; panics on failure.
pub fn run_reference(script: &str, args: &[&Path]) -> Option<String> {
    let mut py = python_with_numpy()?;
    let out = py
        .arg(repo().join("tests/reference").join(script))
        .args(args)
        .output()
        .expect("python3 runs");
    assert!(
        out.status.success(),
        "{script} failed:\nstdout: {}\nstderr: {}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    Some(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// `fogbench generate flyingshapes` into `out`: `count` scenes of `size` (`WxH`) from `seed`.
pub fn generate_flyingshapes(out: &Path, count: usize, size: &str, seed: u64) {
    ok(&[
        "generate",
        "flyingshapes",
        "--out",
        out.to_str().expect("a UTF-8 path"),
        "--count",
        &count.to_string(),
        "--size",
        size,
        "--seed",
        &seed.to_string(),
    ]);
}
