//! `fogbench synth`: fog a whole dataset.

use super::dataset::DatasetArgs;
use super::fogargs::{FogOptArgs, airlight};
use anyhow::Context;
use clap::Parser;
use fogsynth::params_list::ParamsList;
use fogsynth::spec::{Airlight, Amount, FogSpec, camera_height};
use fogsynth::synth::{DisparitySource, SynthJob, run_synth};
use std::path::PathBuf;
use stereo_io::Shard;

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
    #[arg(long, group = "density", value_name = "LO:HI")]
    pub beta_range: Option<String>,
    /// Visibility uniform in LO:HI metres.
    #[arg(long, group = "density", value_name = "LO:HI")]
    pub visibility_range: Option<String>,
    /// Per-image β, A, f and B from one of the first author's lists (DSSMD filenames/*.list,
    /// *_para.txt); samples the list does not name are left out.
    #[arg(long, group = "density")]
    pub params_list: Option<PathBuf>,
    /// ImageNet-C's depth-agnostic fog at severity 1–5 (the imagecorruptions package's, byte
    /// for byte); each sample's numpy seed follows from (--seed, sample id) and is recorded in
    /// the manifest's options column.
    #[arg(long, group = "density", value_name = "SEVERITY")]
    pub imagenet_c: Option<u32>,
    /// Scene-normalised fog: β per sample so that the median transmission over its valid
    /// ground-truth pixels is T (0 < T < 1).
    #[arg(long, group = "density", value_name = "T")]
    pub median_transmission: Option<f64>,
    /// Fixed airlight A or R,G,B (default 1.0, or the preset's).
    #[arg(long, value_parser = airlight, conflicts_with = "airlight_range")]
    pub airlight: Option<[f32; 3]>,
    /// Grey airlight uniform in LO:HI.
    #[arg(long, value_name = "LO:HI")]
    pub airlight_range: Option<String>,
    /// Replace every sample's focal length (px) …
    #[arg(long)]
    pub focal: Option<f64>,
    /// … and baseline.
    #[arg(long)]
    pub baseline: Option<f64>,
    /// Seed: each sample's fog depends on (seed, sample id) only.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Process shard I of N (I in 1..=N), e.g. 2/4.
    #[arg(long)]
    pub shard: Option<Shard>,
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
    /// Replace files under --out that its manifest does not record (another dataset's
    /// images, files put there by hand).
    #[arg(long)]
    pub overwrite: bool,
    #[command(flatten)]
    pub opts: FogOptArgs,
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

pub fn run(a: Args) -> anyhow::Result<()> {
    let ds = a.data.open()?;
    let list = a
        .params_list
        .as_ref()
        .map(|p| ParamsList::read(p))
        .transpose()?;
    let density_given = a.preset.is_some()
        || a.beta.is_some()
        || a.visibility.is_some()
        || a.beta_range.is_some()
        || a.visibility_range.is_some()
        || a.imagenet_c.is_some()
        || a.median_transmission.is_some();
    let spec = a.opts.apply(FogSpec {
        preset: a.preset.clone(),
        beta: match (a.beta, &a.beta_range) {
            (Some(b), _) => Some(Amount::Value(b)),
            (None, Some(r)) => Some(Amount::Range(r.clone())),
            // The list gives every sample's β; the plan's is never drawn.
            (None, None) if list.is_some() && !density_given => Some(Amount::Value(0.0)),
            (None, None) => None,
        },
        visibility: match (a.visibility, &a.visibility_range) {
            (Some(v), _) => Some(Amount::Value(v)),
            (None, r) => r.clone().map(Amount::Range),
        },
        airlight: match (a.airlight, &a.airlight_range) {
            (Some(c), _) => Some(Airlight::Colour(c.map(f64::from))),
            (None, r) => r.clone().map(Airlight::Range),
        },
        focal: a.focal,
        baseline: a.baseline,
        imagenet_c: a.imagenet_c,
        median_transmission: a.median_transmission,
        ..Default::default()
    });
    let plan = spec.plan_for(a.seed, camera_height(&ds)).map_err(|e| {
        let flags = "flags: --preset, --beta, --visibility, --beta-range, --visibility-range or --params-list";
        match density_given || list.is_some() {
            true => anyhow::Error::new(e),
            false => anyhow::anyhow!("{e} ({flags})"),
        }
    })?;
    let job = SynthJob {
        dataset: &ds,
        out: &a.out,
        plan: &plan,
        shard: a.shard,
        disparity: a.disparity.clone(),
        keep_going: a.keep_going,
        params_list: list.as_ref(),
        write_transmission: a.write_transmission,
        overwrite: a.overwrite,
    };
    let n = match a.shard {
        Some(s) => (0..ds.samples.len()).filter(|&j| s.contains(j)).count(),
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
