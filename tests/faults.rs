//! Faults mid-run, each through the CLI: nothing already done is lost, no file under a final
//! name is partial, the cache holds only whole entries, and the rerun is byte-identical to an
//! undisturbed run. Disk full (a file-size limit, RLIMIT_FSIZE, with SIGXFSZ ignored so writes
//! fail with EFBIG) during `synth`, `bench` and `train`; SIGTERM and SIGINT during `bench` and
//! `synth`; an output folder made read-only halfway; two shards claiming the same entries or the same
//! fog folder.

mod common;
use common::*;
use std::collections::BTreeMap;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Every file under `dir` by its path relative to `dir`, with its bytes.
fn tree(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(base: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        let Ok(rd) = std::fs::read_dir(dir) else {
            return;
        };
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(base, &p, out);
            } else {
                let rel = p.strip_prefix(base).unwrap().to_path_buf();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// Temporary files (`.NAME.tmp…`) anywhere under `dir`.
fn temporaries(dir: &Path) -> Vec<PathBuf> {
    tree(dir)
        .into_keys()
        .filter(|p| {
            p.file_name().is_some_and(|n| {
                n.to_string_lossy().starts_with('.') && n.to_string_lossy().contains(".tmp")
            })
        })
        .collect()
}

/// Asserts that the trees hold the same files with the same bytes.
fn assert_same_tree(got: &Path, want: &Path) {
    let (g, w) = (tree(got), tree(want));
    let names = |t: &BTreeMap<PathBuf, Vec<u8>>| t.keys().cloned().collect::<Vec<_>>();
    assert_eq!(
        names(&g),
        names(&w),
        "{} vs {}",
        got.display(),
        want.display()
    );
    for (k, v) in &w {
        assert!(
            g[k] == *v,
            "{} differs from {}",
            got.join(k).display(),
            want.join(k).display()
        );
    }
}

/// fogbench with `args` under a file-size limit of `bytes`.
fn with_file_limit(args: &[&str], bytes: u64) -> Output {
    let mut c = Command::new(bin());
    c.args(args);
    // SAFETY: setrlimit is async-signal-safe; nothing else runs between fork and exec.
    unsafe {
        c.pre_exec(move || {
            let lim = libc::rlimit {
                rlim_cur: bytes as libc::rlim_t,
                rlim_max: bytes as libc::rlim_t,
            };
            if libc::setrlimit(libc::RLIMIT_FSIZE, &lim) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    c.output().expect("fogbench runs")
}

fn err(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Every cached prediction (`pred/XX/KEY.pfm`) is a whole entry: its `KEY.sha256` lists each
/// of its files with the SHA-256 they have.
fn assert_whole_entries(cache: &Path) -> usize {
    let mut n = 0;
    for (rel, _) in tree(&cache.join("pred")) {
        let p = cache.join("pred").join(&rel);
        if p.extension().is_none_or(|e| e != "pfm") || p.to_string_lossy().ends_with(".fog.pfm") {
            continue;
        }
        let sums = std::fs::read_to_string(p.with_extension("sha256"))
            .unwrap_or_else(|e| panic!("{} without its checksums: {e}", p.display()));
        for line in sums.lines() {
            let (h, name) = line.split_once("  ").expect("a checksum line");
            let f = p.with_file_name(name);
            let got = stereo_io::hash::sha256_hex(std::fs::read(&f).unwrap());
            assert_eq!(got, h, "{} does not match its checksum", f.display());
        }
        n += 1;
    }
    n
}

fn synth_args<'a>(root: &'a Path, out: &'a Path) -> Vec<&'a str> {
    vec![
        "synth",
        "--root",
        s(root),
        "--out",
        s(out),
        "--preset",
        "dssmd-sceneflow",
        "--seed",
        "7",
    ]
}

#[test]
fn disk_full_during_synth_loses_nothing_and_the_rerun_is_identical() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("fs");
    generate_flyingshapes(&root, 8, "64x48", 11);
    let want = dir.path().join("want");
    ok(&synth_args(&root, &want));
    // A limit that the first sample's views fit and larger images do not (nor, after a few
    // rows, the journal and the manifest): one sample after another, going on past failures,
    // some samples are written and others fail.
    let all = tree(&want);
    let size = |p: &str| all[Path::new(p)].len() as u64;
    let limit = size("RGB_cleanpass/left/000000.png").max(size("RGB_cleanpass/right/000000.png"));
    assert!(
        all.values().any(|b| b.len() as u64 > limit),
        "some image is larger than the first sample's"
    );
    let out = dir.path().join("out");
    let mut args = synth_args(&root, &out);
    args.extend(["--keep-going", "--jobs", "1"]);
    let o = with_file_limit(&args, limit);
    assert!(
        !o.status.success(),
        "synth under a {limit}-byte limit fails"
    );
    assert!(err(&o).contains("File too large"), "{}", err(&o));
    assert_eq!(temporaries(&out), Vec::<PathBuf>::new());
    // What was written is whole: every image there is the undisturbed run's, byte for byte.
    let got = tree(&out);
    let images: Vec<_> = got
        .keys()
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
        .collect();
    assert!(
        !images.is_empty(),
        "some samples were written before the disk filled"
    );
    for p in images {
        assert!(got[p] == all[p], "{} is partial or wrong", p.display());
    }
    // The rerun finishes the job: the same files as one undisturbed run.
    ok(&synth_args(&root, &out));
    assert_same_tree(&out, &want);
}

const BENCH: &str = r#"
title = "faults"
seed = 3

[[dataset]]
name = "fs"
root = "ROOT"
protocol = "sceneflow"
metrics = ["epe", "bad3"]
max_disp = 16

[[condition]]
name = "clean"

[[condition]]
name = "dense"
fog = { visibility = 25, airlight = 0.9 }

[[model]]
name = "SGM"
spec = "sgm:disp=16"
"#;

/// A bench config over the FlyingShapes scenes at `root`.
fn bench_config(dir: &Path, root: &Path) -> PathBuf {
    let cfg = dir.join("bench.toml");
    std::fs::write(&cfg, BENCH.replace("ROOT", s(root))).unwrap();
    cfg
}

fn bench_args<'a>(cfg: &'a Path, out: &'a Path, cache: &'a Path) -> Vec<&'a str> {
    vec!["bench", s(cfg), "--out", s(out), "--cache", s(cache)]
}

/// The tables of a results folder (the report holds timings).
fn assert_same_tables(got: &Path, want: &Path) {
    for f in ["table.md", "table.csv", "per_sample.csv"] {
        assert_eq!(
            std::fs::read(got.join(f)).unwrap(),
            std::fs::read(want.join(f)).unwrap(),
            "{f}"
        );
    }
}

#[test]
fn disk_full_during_bench_loses_nothing_and_the_rerun_is_identical() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("fs");
    generate_flyingshapes(&root, 4, "64x48", 11);
    let cfg = bench_config(dir.path(), &root);
    let want = dir.path().join("want");
    ok(&bench_args(&cfg, &want, &dir.path().join("cache-want")));
    // Fogged images (a few KB) fit, a prediction (a 64×48 PFM, 12 KB) does not.
    let (out, cache) = (dir.path().join("out"), dir.path().join("cache"));
    let o = with_file_limit(&bench_args(&cfg, &out, &cache), 8 * 1024);
    assert!(
        !o.status.success(),
        "bench with a full disk fails: {}",
        stdout(&o)
    );
    assert!(err(&o).contains("File too large"), "{}", err(&o));
    assert!(
        !out.join("table.md").exists(),
        "no results from a run that could not write"
    );
    assert_eq!(temporaries(&cache), Vec::<PathBuf>::new());
    assert_eq!(temporaries(&out), Vec::<PathBuf>::new());
    assert_eq!(assert_whole_entries(&cache), 0);
    ok(&bench_args(&cfg, &out, &cache));
    assert_same_tables(&out, &want);
    assert_eq!(assert_whole_entries(&cache), 8);
}

#[test]
fn disk_full_during_train_loses_nothing_and_the_rerun_is_identical() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("t.toml");
    std::fs::write(
        &cfg,
        "stage = \"student-c\"\nsteps = 2\nbatch = 1\niters = 2\n[data]\ncount = 2\nwidth = 96\nheight = 64\n[augment]\ncrop = [64, 96]\n",
    )
    .unwrap();
    let want = dir.path().join("want");
    ok(&["train", "--config", s(&cfg), "--out", s(&want)]);
    let weights = std::fs::metadata(want.join("model.cfd")).unwrap().len();
    let out = dir.path().join("out");
    let args = ["train", "--config", s(&cfg), "--out", s(&out)];
    let o = with_file_limit(&args, weights / 2);
    assert!(!o.status.success(), "train with a full disk fails");
    assert!(err(&o).contains("File too large"), "{}", err(&o));
    assert_eq!(temporaries(&out), Vec::<PathBuf>::new());
    assert!(!out.join("model.cfd").exists(), "no partial weights");
    // The rerun (resuming whatever was kept) ends with the undisturbed run's weights.
    let resume = out.join("checkpoint").exists() || out.exists();
    let mut again = args.to_vec();
    if resume {
        again.push("--resume");
    }
    let o = Command::new(bin()).args(&again).output().unwrap();
    let o = if o.status.success() {
        o
    } else {
        // Nothing to resume from: a fresh start over what the failed run left.
        ok(&[&args[..], &["--overwrite"]].concat())
    };
    assert!(o.status.success());
    assert_eq!(
        std::fs::read(out.join("model.cfd")).unwrap(),
        std::fs::read(want.join("model.cfd")).unwrap(),
        "model.cfd"
    );
}

/// Starts fogbench with `args`, waits until `ready` holds (polling), then sends `sig`; its
/// exit status, after asserting that the signal ended it (not a finished run).
fn interrupt(args: &[&str], sig: i32, ready: &dyn Fn() -> bool) -> std::process::ExitStatus {
    let mut child = Command::new(bin())
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let t = std::time::Instant::now();
    while !ready() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "{args:?} ended before it could be interrupted"
        );
        assert!(t.elapsed().as_secs() < 60, "{args:?} never got ready");
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    // SAFETY: kill(2) on our own child's pid.
    unsafe {
        libc::kill(child.id() as i32, sig);
    }
    let st = child.wait().unwrap();
    assert!(
        st.signal() == Some(sig) || st.code() == Some(128 + sig),
        "{args:?} was interrupted by signal {sig}: {st:?}"
    );
    st
}

#[test]
fn sigterm_and_sigint_during_bench_leave_only_whole_entries() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("fs");
    generate_flyingshapes(&root, 24, "160x120", 11);
    let cfg = bench_config(dir.path(), &root);
    let want = dir.path().join("want");
    ok(&bench_args(&cfg, &want, &dir.path().join("cache-want")));
    for sig in [libc::SIGTERM, libc::SIGINT] {
        let (out, cache) = (
            dir.path().join(format!("out{sig}")),
            dir.path().join(format!("cache{sig}")),
        );
        let pred = cache.join("pred");
        interrupt(&bench_args(&cfg, &out, &cache), sig, &|| {
            tree(&pred).len() >= 4
        });
        assert_eq!(temporaries(&cache), Vec::<PathBuf>::new(), "signal {sig}");
        let kept = assert_whole_entries(&cache);
        assert!(
            (1..48).contains(&kept),
            "signal {sig}: {kept} whole entries kept"
        );
        assert!(!out.join("table.md").exists());
        let o = ok(&bench_args(&cfg, &out, &cache));
        assert!(
            !err(&o).contains("warning"),
            "no damaged entry: {}",
            err(&o)
        );
        assert_same_tables(&out, &want);
    }
}

#[test]
fn sigterm_and_sigint_during_synth_lose_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("fs");
    generate_flyingshapes(&root, 24, "160x120", 11);
    let want = dir.path().join("want");
    ok(&synth_args(&root, &want));
    for sig in [libc::SIGTERM, libc::SIGINT] {
        let out = dir.path().join(format!("out{sig}"));
        let left = out.join("RGB_cleanpass/left");
        interrupt(&synth_args(&root, &out), sig, &|| tree(&left).len() >= 2);
        assert_eq!(temporaries(&out), Vec::<PathBuf>::new(), "signal {sig}");
        let (got, all) = (tree(&out), tree(&want));
        for (p, b) in &got {
            if p.extension().is_some_and(|e| e == "png") {
                assert!(*b == all[p], "signal {sig}: {} is partial", p.display());
            }
        }
        // The rerun resumes (no "not recorded" refusal) and equals an undisturbed run.
        ok(&synth_args(&root, &out));
        assert_same_tree(&out, &want);
    }
}

/// Runs `c` as the unprivileged user `nobody` when the tests run as root (whom file modes do
/// not stop), so that a read-only folder really is one; `None` when that cannot be arranged.
fn unprivileged(c: &mut Command) {
    // SAFETY: getuid, setgid and setuid are async-signal-safe.
    unsafe {
        if libc::getuid() == 0 {
            c.pre_exec(|| {
                if libc::setgid(65534) != 0 || libc::setuid(65534) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            });
        }
    }
}

fn chmod(p: &Path, mode: u32) {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(p, std::fs::Permissions::from_mode(mode)).unwrap();
}

#[test]
fn an_output_folder_made_read_only_halfway_loses_nothing() {
    let dir = tempfile::tempdir().unwrap();
    chmod(dir.path(), 0o777);
    let root = dir.path().join("fs");
    generate_flyingshapes(&root, 6, "64x48", 11);
    let want = dir.path().join("want");
    ok(&synth_args(&root, &want));
    let out = dir.path().join("out");
    let run = |extra: &[&str]| {
        let mut c = Command::new(bin());
        c.args(synth_args(&root, &out)).args(extra);
        unprivileged(&mut c);
        c.output().unwrap()
    };
    // As root, the children run as nobody: everything they touch must be theirs.
    let chown = |p: &Path| {
        if unsafe { libc::getuid() } == 0 {
            let st = Command::new("chown")
                .args(["-R", "65534:65534", s(p)])
                .status()
                .unwrap();
            assert!(st.success());
        }
    };
    chown(&root);
    let first = run(&["--shard", "1/2"]);
    if !first.status.success() && err(&first).contains("Permission denied") {
        eprintln!(
            "SKIPPED: cannot run fogbench as an unprivileged user here ({}); a read-only folder does not stop root",
            err(&first).trim()
        );
        return;
    }
    assert!(first.status.success(), "{}", err(&first));
    let before = tree(&out);
    // Halfway: the image folders become read-only.
    for v in ["left", "right"] {
        chmod(&out.join("RGB_cleanpass").join(v), 0o555);
    }
    let probe = out.join("RGB_cleanpass/left/probe");
    let mut c = Command::new("sh");
    c.args(["-c", &format!("echo x > '{}'", s(&probe))]);
    c.stderr(std::process::Stdio::null());
    unprivileged(&mut c);
    if c.status().unwrap().success() {
        let _ = std::fs::remove_file(&probe);
        eprintln!(
            "SKIPPED: a read-only folder does not stop writes here (running as root without a way to drop privileges)"
        );
        return;
    }
    let o = run(&[]);
    assert!(!o.status.success(), "synth into a read-only folder fails");
    assert!(err(&o).contains("Permission denied"), "{}", err(&o));
    assert_eq!(temporaries(&out), Vec::<PathBuf>::new());
    // Nothing the first half wrote is lost or changed, and the manifest still records it.
    let after = tree(&out);
    for (p, b) in &before {
        if p.extension().is_some_and(|e| e == "png") {
            assert!(after.get(p) == Some(b), "{} kept", p.display());
        }
    }
    let manifest = String::from_utf8_lossy(&after[Path::new("fog_manifest.csv")]).into_owned();
    assert_eq!(
        manifest.lines().count(),
        1 + 3,
        "header and the first half's rows: {manifest}"
    );
    for v in ["left", "right"] {
        chmod(&out.join("RGB_cleanpass").join(v), 0o755);
    }
    let o = run(&[]);
    assert!(o.status.success(), "{}", err(&o));
    assert_same_tree(&out, &want);
}

#[test]
fn two_shards_claiming_the_same_entries_at_once_give_one_runs_tables() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("fs");
    generate_flyingshapes(&root, 12, "96x64", 11);
    let cfg = bench_config(dir.path(), &root);
    let want = dir.path().join("want");
    ok(&bench_args(&cfg, &want, &dir.path().join("cache-want")));
    let cache = dir.path().join("cache");
    // Shard 1/2 twice at the same moment (a requeued task beside its first attempt), and 2/2.
    let spawn = |shard: &str| {
        Command::new(bin())
            .args(["bench", s(&cfg), "--cache", s(&cache), "--shard", shard])
            .output()
    };
    let outs: Vec<Output> = std::thread::scope(|sc| {
        let hs: Vec<_> = ["1/2", "1/2", "2/2"]
            .into_iter()
            .map(|sh| sc.spawn(move || spawn(sh).unwrap()))
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for o in &outs {
        assert!(o.status.success(), "{}", err(o));
    }
    assert_eq!(temporaries(&cache), Vec::<PathBuf>::new());
    assert_eq!(assert_whole_entries(&cache), 24);
    let out = dir.path().join("out");
    let o = ok(&bench_args(&cfg, &out, &cache));
    assert!(!err(&o).contains("warning"), "{}", err(&o));
    assert_same_tables(&out, &want);
}

#[test]
fn synth_runs_writing_one_folder_at_once_leave_one_runs_tree() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("fs");
    generate_flyingshapes(&root, 16, "96x64", 11);
    let want = dir.path().join("want");
    ok(&synth_args(&root, &want));
    // Shard 1/2 twice (a requeued task beside its first attempt), 2/2 and an unsharded run, all
    // at once; a few rounds, since the interleavings that lost rows were a matter of timing.
    for round in 0..4 {
        let out = dir.path().join(format!("out{round}"));
        let outs: Vec<Output> = std::thread::scope(|sc| {
            let hs: Vec<_> = [Some("1/2"), Some("1/2"), Some("2/2"), None]
                .into_iter()
                .map(|shard| {
                    let out = &out;
                    let root = &root;
                    sc.spawn(move || {
                        let mut args = synth_args(root, out);
                        if let Some(sh) = shard {
                            args.extend(["--shard", sh]);
                        }
                        Command::new(bin()).args(&args).output().unwrap()
                    })
                })
                .collect();
            hs.into_iter().map(|h| h.join().unwrap()).collect()
        });
        for o in &outs {
            assert!(o.status.success(), "round {round}: {}", err(o));
        }
        assert_same_tree(&out, &want);
    }
}
