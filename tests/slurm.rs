//! Slurm for real: a one-node cluster from Debian's packages (`slurm-wlm`, `munge`) brought up
//! on this host (`benchmarks/slurm/local-cluster.sh`), the docs' job arrays submitted by
//! `benchmarks/slurm/run-arrays.sh` (`synth --shard` and `bench --shard` into one shared cache,
//! the merge a dependent job), and the merged outputs compared byte for byte with one
//! process's; then again with a shard killed mid-run and requeued (`scontrol requeue`).
//!
//! Skipped, saying why, where Slurm cannot start (not root, packages missing); with
//! `FOGBENCH_REQUIRE_SLURM=1` (CI, `.ci/run`) the skip is a failure.

mod common;
use common::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// The cluster, stopped (its daemons, by their pid files) when dropped.
struct Cluster {
    dir: PathBuf,
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new(repo().join("benchmarks/slurm/local-cluster.sh"))
            .args(["stop", s(&self.dir)])
            .status();
    }
}

impl Cluster {
    fn conf(&self) -> PathBuf {
        self.dir.join("slurm.conf")
    }

    /// A Slurm client command with this cluster's config.
    fn cmd(&self, prog: &str) -> Command {
        let mut c = Command::new(prog);
        c.env("SLURM_CONF", self.conf());
        c
    }

    /// `scontrol show job ID`'s `KEY=VALUE` fields (of an array's task with `ID_TASK`).
    fn job(&self, id: &str) -> BTreeMap<String, String> {
        let o = self
            .cmd("scontrol")
            .args(["show", "job", "-o", id])
            .output()
            .unwrap();
        String::from_utf8_lossy(&o.stdout)
            .split_whitespace()
            .filter_map(|kv| {
                kv.split_once('=')
                    .map(|(k, v)| (k.to_string(), v.to_string()))
            })
            .collect()
    }

    /// Waits for job `id` to complete; panics with its logs if it fails.
    fn wait(&self, id: &str, logs: &Path) {
        let t = Instant::now();
        loop {
            let state = self.job(id).get("JobState").cloned().unwrap_or_default();
            match state.as_str() {
                "COMPLETED" => return,
                "PENDING" | "RUNNING" | "CONFIGURING" | "COMPLETING" | "REQUEUED" => {}
                _ => panic!("job {id} ended {state}; logs:\n{}", logs_of(logs)),
            }
            assert!(
                t.elapsed() < Duration::from_secs(300),
                "job {id} still {state} after 5 minutes; logs:\n{}",
                logs_of(logs)
            );
            std::thread::sleep(Duration::from_millis(200));
        }
    }
}

fn logs_of(dir: &Path) -> String {
    let mut out = String::new();
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        out += &format!(
            "== {}\n{}\n",
            e.path().display(),
            std::fs::read_to_string(e.path()).unwrap_or_default()
        );
    }
    out
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// The cluster, or `None` (after saying why) where it cannot start and it is not required.
fn start(dir: &Path) -> Option<Cluster> {
    let required = std::env::var("FOGBENCH_REQUIRE_SLURM").is_ok_and(|v| v == "1");
    let o = Command::new(repo().join("benchmarks/slurm/local-cluster.sh"))
        .args([
            "start",
            s(dir),
            &free_port().to_string(),
            &free_port().to_string(),
        ])
        .output()
        .unwrap();
    let cluster = Cluster {
        dir: dir.to_path_buf(),
    };
    if o.status.success() {
        return Some(cluster);
    }
    let why = format!(
        "a one-node Slurm cannot start here: {}{}",
        String::from_utf8_lossy(&o.stderr).trim(),
        ["slurmctld.log", "slurmd.log"]
            .iter()
            .map(|f| std::fs::read_to_string(dir.join(f)).unwrap_or_default())
            .collect::<String>()
    );
    if required {
        panic!("{why} (FOGBENCH_REQUIRE_SLURM=1)");
    }
    eprintln!("SKIPPED: {why}; install slurm-wlm and munge and run as root (.ci/run does)");
    None
}

/// `run-arrays.sh` with `args`: (the array's job id, the merge's).
fn submit(c: &Cluster, logs: &Path, args: &[&str]) -> (String, String) {
    let o = c
        .cmd(s(&repo().join("benchmarks/slurm/run-arrays.sh")))
        .args(args)
        .env("FOGBENCH", bin())
        .env("SHARDS", "3")
        .env("CPUS", "1")
        .env("TIME", "00:10:00")
        .env("LOGS", logs)
        .output()
        .unwrap();
    let o = succeeded(o, "run-arrays.sh", args);
    let line = stdout(&o);
    let (a, m) = line.trim().split_once(' ').expect("two job ids");
    (a.to_string(), m.to_string())
}

fn tree(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.insert(
                    p.strip_prefix(dir).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    out
}

fn tables(out: &Path) -> Vec<Vec<u8>> {
    ["table.md", "table.csv", "per_sample.csv"]
        .iter()
        .map(|f| {
            std::fs::read(out.join(f)).unwrap_or_else(|e| panic!("{}: {e}", out.join(f).display()))
        })
        .collect()
}

#[test]
fn slurm_job_arrays_merge_to_one_processs_outputs_even_after_a_requeue() {
    let t0 = Instant::now();
    let dir = tempfile::tempdir().unwrap();
    let Some(cluster) = start(&dir.path().join("slurm")) else {
        return;
    };
    let root = dir.path().join("fs");
    generate_flyingshapes(&root, 6, "64x48", 11);
    // SGM, and a slow model (half a second a pair) so that a shard is still running when
    // it is requeued: it copies one ground-truth map as its "prediction".
    let gt = root.join("disparity/left/000000.pfm");
    assert!(gt.is_file(), "{}", gt.display());
    let cfg = dir.path().join("bench.toml");
    std::fs::write(
        &cfg,
        format!(
            r#"title = "slurm"
seed = 3

[[dataset]]
name = "fs"
root = "{root}"
protocol = "sceneflow"
metrics = ["epe", "bad3"]
max_disp = 16

[[condition]]
name = "clean"

[[condition]]
name = "dense"
fog = {{ visibility = 25, airlight = 0.9 }}

[[model]]
name = "SGM"
spec = "sgm:disp=16"

[[model]]
name = "slow"
spec = "cmd:sleep 0.5 && cp {gt} {{out}}"
"#,
            root = s(&root),
            gt = s(&gt),
        ),
    )
    .unwrap();
    let synth = ["--preset", "dssmd-sceneflow", "--seed", "7"];
    // One process's outputs.
    let want_fog = dir.path().join("want-fog");
    ok(&[
        &["synth", "--root", s(&root), "--out", s(&want_fog)],
        &synth[..],
    ]
    .concat());
    let want = dir.path().join("want");
    ok(&[
        "bench",
        s(&cfg),
        "--cache",
        s(&dir.path().join("want-cache")),
        "--out",
        s(&want),
    ]);
    let t_cluster = Instant::now();

    // The arrays, each with its merge as a dependent job.
    let logs = dir.path().join("logs");
    let fog = dir.path().join("fog");
    let (_, synth_merge) = submit(
        &cluster,
        &logs,
        &[&["synth", s(&root), s(&fog)], &synth[..]].concat(),
    );
    let (cache, out) = (dir.path().join("cache"), dir.path().join("out"));
    let (_, bench_merge) = submit(&cluster, &logs, &["bench", s(&cfg), s(&cache), s(&out)]);
    cluster.wait(&synth_merge, &logs);
    cluster.wait(&bench_merge, &logs);
    assert_eq!(
        tree(&fog),
        tree(&want_fog),
        "synth's shards merged = one process"
    );
    assert_eq!(
        tables(&out),
        tables(&want),
        "bench's shards merged = one process"
    );

    // A shard killed mid-run (`scontrol requeue` sends SIGTERM, then SIGKILL) and run again.
    let (cache2, out2) = (dir.path().join("cache2"), dir.path().join("out2"));
    let (array, merge) = submit(&cluster, &logs, &["bench", s(&cfg), s(&cache2), s(&out2)]);
    let task = format!("{array}_1");
    let t = Instant::now();
    // Running, and past its first prediction of the slow model.
    while !(cluster
        .job(&task)
        .get("JobState")
        .is_some_and(|s| s == "RUNNING")
        && tree_len(&cache2.join("pred")) >= 4)
    {
        assert!(
            t.elapsed() < Duration::from_secs(120),
            "shard 1 never ran; logs:\n{}",
            logs_of(&logs)
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let st = cluster
        .cmd("scontrol")
        .args(["requeue", &task])
        .status()
        .unwrap();
    assert!(st.success(), "scontrol requeue {task}");
    // A requeued job waits two minutes before it may start again; now, here.
    let t = Instant::now();
    while cluster
        .job(&task)
        .get("JobState")
        .is_none_or(|s| s != "PENDING")
    {
        assert!(t.elapsed() < Duration::from_secs(60), "{task} not requeued");
        std::thread::sleep(Duration::from_millis(100));
    }
    let st = cluster
        .cmd("scontrol")
        .args(["update", &format!("JobId={task}"), "StartTime=now"])
        .status()
        .unwrap();
    assert!(st.success());
    cluster.wait(&merge, &logs);
    assert_eq!(
        cluster.job(&task).get("Restarts").map(String::as_str),
        Some("1"),
        "{task} ran twice"
    );
    assert_eq!(
        tables(&out2),
        tables(&want),
        "merged after a requeue = one process"
    );
    eprintln!(
        "slurm test: {:.1} s in all, {:.1} s on the cluster",
        t0.elapsed().as_secs_f64(),
        t_cluster.elapsed().as_secs_f64()
    );
}

fn tree_len(dir: &Path) -> usize {
    if dir.is_dir() { tree(dir).len() } else { 0 }
}
