//! `fogbench synth`: fog a whole dataset.

use super::dataset::DatasetArgs;
use super::fogargs::{FogOptArgs, airlight};
use anyhow::Context;
use clap::Parser;
use fogsynth::SkyPolicy;
use fogsynth::params::beta_from_visibility;
use fogsynth::params_list::ParamsList;
use fogsynth::plan::{AirlightSource, BetaSource, FogPlan, named_preset, parse_range};
use fogsynth::synth::{DisparitySource, SynthJob, run_synth};
use std::path::PathBuf;
use stereo_io::LayoutKind;

#[derive(Parser, Debug)]
pub struct Args {
    #[command(flatten)]
    pub data: DatasetArgs,
    /// Output folder: the dataset's layout (images only) plus fog_manifest.csv.
    #[arg(long)]
    pub out: PathBuf,
    /// The first author's protocol: dssmd-sceneflow (β 0.02…0.30, A 0.8/0.9/1.0, f 1050, B 0.1)
    /// or dssmd-kitti (β 0.008…0.060, A 0.85…1.00, f 721.277, B 0.54); or fitted:FILE, the
    /// (β, airlight) pairs `fogbench fit-fog` fitted from real fog (its fitted.csv).
    #[arg(long, group = "density")]
    pub preset: Option<String>,
    /// Fixed β (1/m).
    #[arg(long, group = "density")]
    pub beta: Option<f64>,
    /// Fixed visibility (m).
    #[arg(long, group = "density")]
    pub visibility: Option<f64>,
    /// β uniform in LO:HI.
    #[arg(long, group = "density", value_parser = parse_range)]
    pub beta_range: Option<(f64, f64)>,
    /// Visibility uniform in LO:HI metres.
    #[arg(long, group = "density", value_parser = parse_range)]
    pub visibility_range: Option<(f64, f64)>,
    /// Per-image β, A, f and B from one of the first author's lists (DSSMD filenames/*.list,
    /// *_para.txt); samples the list does not name are left out.
    #[arg(long, group = "density")]
    pub params_list: Option<PathBuf>,
    /// Fixed airlight A or R,G,B (default 1.0, or the preset's).
    #[arg(long, value_parser = airlight, conflicts_with = "airlight_range")]
    pub airlight: Option<[f32; 3]>,
    /// Grey airlight uniform in LO:HI.
    #[arg(long, value_parser = parse_range)]
    pub airlight_range: Option<(f64, f64)>,
    /// Replace every sample's focal length (px) …
    #[arg(long, requires = "baseline")]
    pub focal: Option<f64>,
    /// … and baseline.
    #[arg(long, requires = "focal")]
    pub baseline: Option<f64>,
    /// Seed: each sample's fog depends on (seed, sample id) only.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Process shard I of N (I in 1..=N), e.g. 2/4.
    #[arg(long, value_parser = parse_shard)]
    pub shard: Option<(usize, usize)>,
    /// Samples fogged in parallel (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Depth source: gt (the dataset's disparity) or dense:DIR (from `fogbench densify`).
    #[arg(long, default_value = "gt", value_parser = parse_disparity)]
    pub disparity: DisparitySource,
    /// Report a bad sample and go on (exit status 3 if any failed) instead of stopping.
    #[arg(long)]
    pub keep_going: bool,
    /// Also write each view's transmission: OUT/transmission/{left,right}/<id>.pfm (float32),
    /// the truth `eval --protocol fog` scores a network's estimates against.
    #[arg(long)]
    pub write_transmission: bool,
    #[command(flatten)]
    pub opts: FogOptArgs,
}

/// `I/N` with 1 ≤ I ≤ N.
pub fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let (i, n) = s
        .split_once('/')
        .ok_or_else(|| format!("shard {s:?} must be I/N"))?;
    let i: usize = i.parse().map_err(|_| format!("bad shard index in {s:?}"))?;
    let n: usize = n.parse().map_err(|_| format!("bad shard count in {s:?}"))?;
    if n == 0 || i == 0 || i > n {
        return Err(format!("shard {s:?} needs 1 ≤ I ≤ N"));
    }
    Ok((i, n))
}

fn parse_disparity(s: &str) -> Result<DisparitySource, String> {
    match s {
        "gt" => Ok(DisparitySource::GroundTruth),
        _ => match s.strip_prefix("dense:") {
            Some(d) if !d.is_empty() => Ok(DisparitySource::Dense(PathBuf::from(d))),
            _ => Err(format!("--disparity takes gt or dense:DIR, got {s:?}")),
        },
    }
}

/// Camera height and pitch for height fog: the dataset descriptor's, FlyingShapes' own.
fn camera_height(layout: LayoutKind, root: &std::path::Path) -> Option<(f64, f64)> {
    if layout == LayoutKind::FlyingShapes {
        let text =
            std::fs::read_to_string(root.join(stereo_io::layout::FLYINGSHAPES_MARKER)).ok()?;
        let m: flyingshapes::Manifest = serde_json::from_str(&text).ok()?;
        return Some((m.config.camera_height(), 0.0));
    }
    let d = stereo_io::descriptor::for_layout(layout);
    d.camera_height.map(|h| (h, d.pitch.unwrap_or(0.0)))
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let ds = a.data.open()?;
    let list = a
        .params_list
        .as_ref()
        .map(|p| ParamsList::read(p))
        .transpose()?;
    let preset = match &a.preset {
        Some(name) => Some(named_preset(name).map_err(anyhow::Error::msg)?),
        None => None,
    };
    let beta = match (
        &preset,
        a.beta,
        a.visibility,
        a.beta_range,
        a.visibility_range,
    ) {
        (Some(p), ..) => p.beta.clone(),
        (_, Some(b), ..) => BetaSource::Fixed(b),
        (_, _, Some(v), ..) => {
            anyhow::ensure!(v > 0.0, "--visibility must be positive");
            BetaSource::Fixed(beta_from_visibility(v))
        }
        (_, _, _, Some((lo, hi)), _) => BetaSource::Range(lo, hi),
        (_, _, _, _, Some((lo, hi))) => {
            anyhow::ensure!(lo > 0.0, "--visibility-range must be positive");
            BetaSource::VisibilityRange(lo, hi)
        }
        _ if list.is_some() => BetaSource::Fixed(0.0),
        _ => anyhow::bail!(
            "say how dense the fog is: --preset, --beta, --visibility, --beta-range, --visibility-range or --params-list"
        ),
    };
    let airlight = match (a.airlight, a.airlight_range, &preset) {
        (Some(v), ..) => AirlightSource::Fixed(v),
        (_, Some((lo, hi)), _) => AirlightSource::Range(lo as f32, hi as f32),
        (_, _, Some(p)) => p.airlight.clone(),
        _ => AirlightSource::Fixed([1.0; 3]),
    };
    let default_sky = preset
        .as_ref()
        .map(|p| p.sky)
        .unwrap_or(SkyPolicy::Infinite);
    let opts = a
        .opts
        .options(default_sky, camera_height(ds.layout, &ds.root))?;
    let plan = FogPlan {
        beta,
        airlight,
        opts,
        calib: match (a.focal, a.baseline) {
            (Some(f), Some(b)) => Some((f, b)),
            _ => preset.as_ref().and_then(|p| p.calib),
        },
        seed: a.seed,
    };
    let job = SynthJob {
        dataset: &ds,
        out: &a.out,
        plan: &plan,
        shard: a.shard,
        disparity: a.disparity.clone(),
        keep_going: a.keep_going,
        params_list: list.as_ref(),
        write_transmission: a.write_transmission,
    };
    let n = match a.shard {
        Some((i, k)) => (0..ds.samples.len()).filter(|j| j % k == i - 1).count(),
        None => ds.samples.len(),
    };
    let pb = super::progress::bar(n as u64, "synth");
    let run = || run_synth(&job, &|_| pb.inc(1));
    let report = match a.jobs {
        Some(j) => rayon::ThreadPoolBuilder::new()
            .num_threads({
                super::check_threads("--jobs", j)?;
                j
            })
            .build()
            .context("cannot start the worker pool")?
            .install(run),
        None => run(),
    }?;
    pb.finish_and_clear();
    println!(
        "{} layout, {} samples: {} fogged, {} up to date{}; manifest {}",
        ds.layout,
        n,
        report.fogged,
        report.skipped,
        if report.unlisted > 0 {
            format!(", {} not in the parameter list", report.unlisted)
        } else {
            String::new()
        },
        report.manifest.display()
    );
    if !report.failed.is_empty() {
        for (id, e) in &report.failed {
            eprintln!("failed: {id}: {e}");
        }
        eprintln!("{} sample(s) failed", report.failed.len());
        std::process::exit(3);
    }
    Ok(())
}
