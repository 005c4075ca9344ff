//! `fogbench bench CONFIG.toml`: the benchmark tables, figures and report of a config, and
//! `fogbench demo`, the same on the embedded demo config with nothing downloaded.

use anyhow::Context;
use clap::Parser;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use stereo_io::Shard;
use suite::{BenchConfig, Hooks, Provenance};

#[derive(Parser, Debug)]
pub struct Args {
    /// The benchmark config (see docs/benchmark.md). Relative paths in it are relative to the
    /// current folder.
    pub config: PathBuf,
    /// Results folder (default: results/<config name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Cache of generated data, fog and predictions (default: results/cache next to --out).
    #[arg(long)]
    pub cache: Option<PathBuf>,
    /// Run (and train) every network model on this burn device (cpu, wgpu, cuda); the other
    /// models are unaffected.
    #[arg(long)]
    pub device: Option<String>,
    /// Only fog and predict shard I of N (1 ≤ I ≤ N: the samples at positions I − 1 modulo N)
    /// into the cache, and write no results; a plain run afterwards scores them all (a cluster
    /// job array: docs/benchmark.md). Models must be trained first.
    #[arg(long)]
    pub shard: Option<Shard>,
    /// Serve predictions an older fogbench made (another output version of the model's code)
    /// from the cache, each with a warning naming the entry and both versions, instead of
    /// recomputing them (by default they are recomputed).
    #[arg(long)]
    pub offline: bool,
}

/// Puts every network of `cfg` (and its training) on `device`.
fn on_device(cfg: &mut BenchConfig, device: &str) {
    for m in &mut cfg.models {
        if let Some(spec) = ::models::on_device(&m.spec, device) {
            m.spec = spec;
            if let Some(t) = &mut m.train {
                t.set.push(format!("device={device:?}"));
            }
        }
    }
}

#[derive(Parser, Debug)]
pub struct DemoArgs {
    /// Results folder.
    #[arg(long, default_value = "results/demo")]
    pub out: PathBuf,
    /// Cache folder (default: results/cache next to --out).
    #[arg(long)]
    pub cache: Option<PathBuf>,
    /// FlyingShapes scenes generated for the demo.
    #[arg(long, default_value_t = 8)]
    pub count: usize,
}

const DEMO: &str = include_str!("../../benchmarks/demo.toml");

fn git_commit(dir: &Path) -> Option<String> {
    let out = std::process::Command::new("git")
        .arg("-C")
        .arg(dir)
        .args(["rev-parse", "HEAD"])
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    let mut c = String::from_utf8_lossy(&out.stdout).trim().to_string();
    let dirty = std::process::Command::new("git")
        .arg("-C")
        .arg(dir)
        .args(["status", "--porcelain", "--untracked-files=no"])
        .output()
        .ok()
        .is_some_and(|o| !o.stdout.is_empty());
    if dirty {
        c.push_str(" (with uncommitted changes)");
    }
    Some(c)
}

fn default_cache(out: &Path) -> PathBuf {
    out.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .map_or_else(|| PathBuf::from("cache"), |p| p.join("cache"))
}

fn execute(
    cfg: &BenchConfig,
    base: &Path,
    out: &Path,
    cache: &Path,
    config_name: String,
    offline: bool,
) -> anyhow::Result<()> {
    let pb = super::progress::bar(0, "bench");
    let train_bar: Mutex<Option<indicatif::ProgressBar>> = Mutex::new(None);
    let mut training = |model: &str, step: usize, steps: usize| {
        let mut b = train_bar.lock().expect("bar lock");
        let bar = b.get_or_insert_with(|| super::progress::bar(steps as u64, "train"));
        bar.set_message(model.to_string());
        bar.set_position(step as u64);
    };
    let mut hooks = Hooks {
        total: &|n| pb.set_length(n),
        tick: &|what| {
            pb.set_message(what.to_string());
            pb.inc(1);
        },
        training: &mut training,
        // Above the bar, so it stays readable after the run.
        warn: &|w| pb.suspend(|| eprintln!("warning: {w}")),
        offline,
    };
    // A results folder that cannot take the results fails now, not after the whole run.
    stereo_io::atomic::ensure_writable_folder(out, "--out")?;
    let t = std::time::Instant::now();
    let results = suite::run(cfg, base, cache, &mut hooks)?;
    pb.finish_and_clear();
    let prov = Provenance {
        tool: format!("{} {}", env!("CARGO_PKG_NAME"), env!("CARGO_PKG_VERSION")),
        git_commit: git_commit(base).or_else(|| git_commit(Path::new("."))),
        config: config_name,
        command: std::env::args().collect::<Vec<_>>().join(" "),
    };
    let w = suite::write(cfg, &results, out, &prov)
        .with_context(|| format!("writing results into {}", out.display()))?;
    let table = std::fs::read_to_string(out.join("table.md")).unwrap_or_default();
    println!("{table}");
    println!(
        "{} cells failed; report {} ({} files, {:.0} s)",
        w.failed_cells,
        w.report.display(),
        w.files.len(),
        t.elapsed().as_secs_f64()
    );
    Ok(())
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let mut cfg = BenchConfig::read(&a.config)?;
    if let Some(d) = &a.device {
        cfdnet::device::device(d)?;
        on_device(&mut cfg, d);
    }
    let stem = a
        .config
        .file_stem()
        .map_or_else(|| "bench".into(), |s| s.to_string_lossy().into_owned());
    let out = a.out.unwrap_or_else(|| Path::new("results").join(&stem));
    stereo_io::ensure_not_input(&out, &[&a.config])?;
    let cache = a.cache.unwrap_or_else(|| default_cache(&out));
    if let Some(shard) = a.shard {
        return run_shard(&cfg, &cache, shard, a.offline);
    }
    execute(
        &cfg,
        Path::new("."),
        &out,
        &cache,
        a.config.display().to_string(),
        a.offline,
    )
}

/// `bench --shard I/N`: this shard's fog and predictions into the cache.
fn run_shard(cfg: &BenchConfig, cache: &Path, shard: Shard, offline: bool) -> anyhow::Result<()> {
    let pb = super::progress::bar(0, "bench shard");
    let mut no_training = |_: &str, _: usize, _: usize| {};
    let mut hooks = Hooks {
        total: &|n| pb.set_length(n),
        tick: &|what| {
            pb.set_message(what.to_string());
            pb.inc(1);
        },
        training: &mut no_training,
        // Above the bar, so it stays readable after the run.
        warn: &|w| pb.suspend(|| eprintln!("warning: {w}")),
        offline,
    };
    let t = std::time::Instant::now();
    let r = suite::predict_shard(cfg, Path::new("."), cache, &mut hooks, shard)?;
    pb.finish_and_clear();
    println!(
        "shard {shard}: {} predictions computed, {} found in {}, {} failed ({:.0} s); run the config without --shard to score them",
        r.computed,
        r.cached,
        cache.display(),
        r.failed,
        t.elapsed().as_secs_f64()
    );
    Ok(())
}

pub fn demo(a: DemoArgs) -> anyhow::Result<()> {
    anyhow::ensure!(a.count >= 1, "--count must be at least 1");
    let mut cfg = BenchConfig::parse(DEMO, Path::new("benchmarks/demo.toml"))?;
    for d in &mut cfg.datasets {
        if let Some(f) = &mut d.flyingshapes {
            f.count = a.count;
        }
    }
    // The samples and weights this binary carries, unpacked once: no checkout is needed.
    let base = assets::base()?;
    let cache = a.cache.clone().unwrap_or_else(|| default_cache(&a.out));
    execute(
        &cfg,
        &base,
        &a.out,
        &cache,
        format!(
            "benchmarks/demo.toml (embedded), FlyingShapes count {}",
            a.count
        ),
        false,
    )
}
