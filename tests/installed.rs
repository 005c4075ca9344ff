//! The binary as `cargo install` leaves it: copied out of the build tree and run from an empty
//! folder with the checkout hidden (a private mount namespace lays an empty tmpfs over it where
//! the system allows one), it still runs the demo, lists and runs its shipped models.

mod common;
use common::*;
use std::path::Path;
use std::process::{Command, Output};

/// Whether `unshare -rm` can make a private mount namespace here.
fn can_hide() -> bool {
    Command::new("unshare")
        .args(["-rm", "true"])
        .output()
        .is_ok_and(|o| o.status.success())
}

/// Runs the copied binary `exe` in `work` with `args`, the checkout hidden when possible.
fn installed(exe: &Path, work: &Path, cache: &Path, args: &[&str]) -> Output {
    let checkout = repo();
    let mut cmd = if can_hide() {
        let mut c = Command::new("unshare");
        c.args([
            "-rm",
            "sh",
            "-c",
            r#"mount -t tmpfs none "$1" && test -z "$(ls -A "$1")" && shift && exec "$@""#,
            "sh",
        ])
        .arg(&checkout)
        .arg(exe);
        c
    } else {
        eprintln!("no private mount namespace here: the checkout stays visible");
        Command::new(exe)
    };
    let out = cmd
        .args(args)
        .current_dir(work)
        .env("XDG_CACHE_HOME", cache)
        .env_remove("FOGBENCH_ASSETS")
        .output()
        .expect("the copied binary runs");
    succeeded(out, "installed fogbench", args)
}

#[test]
fn an_installed_binary_runs_without_its_checkout() {
    let dir = tempfile::tempdir().unwrap();
    let exe = dir.path().join("bin/fogbench");
    std::fs::create_dir_all(exe.parent().unwrap()).unwrap();
    std::fs::copy(bin(), &exe).unwrap();
    let (work, cache) = (dir.path().join("work"), dir.path().join("cache"));
    std::fs::create_dir_all(&work).unwrap();

    let listed = stdout(&installed(&exe, &work, &cache, &["models"]));
    assert!(
        listed.contains("Shipped weights")
            && listed.contains("cfdnet\n")
            && listed.contains("weights/cfdnet-small-flyingshapes/student.cfd"),
        "{listed}"
    );

    // `--model cfdnet` alone is the shipped student, read from the unpacked copy.
    installed(
        &exe,
        &work,
        &cache,
        &[
            "generate",
            "flyingshapes",
            "--out",
            "fs",
            "--count",
            "1",
            "--size",
            "96x64",
        ],
    );
    installed(
        &exe,
        &work,
        &cache,
        &[
            "predict", "--model", "cfdnet", "--root", "fs", "--out", "pred",
        ],
    );
    let d = stereo_io::read_disparity(&work.join("pred/000000.pfm"), None).unwrap();
    let valid = d.data.iter().filter(|v| v.is_finite() && **v > 0.0).count();
    assert!((d.width, d.height) == (96, 64) && valid > 96 * 64 / 2);
    let unpacked: Vec<_> = std::fs::read_dir(cache.join("fogbench"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(unpacked.len(), 1, "{unpacked:?}");
    assert!(unpacked[0].join(".complete").is_file());

    // The main job: the embedded samples and both shipped CFDNets score.
    let out = installed(
        &exe,
        &work,
        &cache,
        &["demo", "--count", "1", "--out", "demo"],
    );
    let said = stdout(&out);
    assert!(said.contains("0 cells failed"), "{said}");
    let table = std::fs::read_to_string(work.join("demo/table.md")).unwrap();
    for row in [
        "| SGM |",
        "| CFDNet small (student) |",
        "| CFDNet small (teacher*) |",
    ] {
        assert!(
            table.matches(row).count() >= 5,
            "{row} on every dataset:\n{table}"
        );
    }
}
