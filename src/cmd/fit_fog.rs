//! `fogbench fit-fog`: β and airlight of every image of a real foggy dataset, from its depth
//! (and the clean image of the same scene where there is one), into a manifest that
//! `--preset fitted:FILE` draws new fog from.

use super::dataset::DatasetArgs;
use anyhow::Context;
use clap::Parser;
use fogfit::{CleanSource, FitOptions, fit_dataset, manifest_csv, summary_json};
use std::path::Path;
use std::path::PathBuf;

#[derive(Parser, Debug)]
pub struct Args {
    #[command(flatten)]
    pub data: DatasetArgs,
    /// Output folder: fitted.csv (one row per image: beta, beta_se, visibility_m, airlight_r/g/b,
    /// pixels, rms, method, status) and fitted.json (the distribution).
    #[arg(long)]
    pub out: PathBuf,
    /// The clean images: another dataset root with the same sample ids (the originals of a
    /// fogged copy).
    #[arg(long, conflicts_with = "clean_weather")]
    pub clean_root: Option<PathBuf>,
    /// PixelAccurateDepth: the frame of the same scene, daytime and index in this weather
    /// (`clear`) is the clean image.
    #[arg(long)]
    pub clean_weather: Option<String>,
    /// Fit in linear light (for fog rendered with `--linear`).
    #[arg(long)]
    pub linear: bool,
    /// Pixels per image the fit uses at most (a fixed stride over the valid ones).
    #[arg(long, default_value_t = 1 << 16)]
    pub max_pixels: usize,
    /// Replace a fitted.csv in --out that fit-fog did not write.
    #[arg(long)]
    pub overwrite: bool,
}

/// The first line of every fitted.csv this command writes.
const HEADER: &str = "id,beta,beta_se,visibility_m,";

/// Checks `--out` before any image is fitted: a folder (or a path to become one) whose
/// fitted.csv, if any, is fit-fog's own.
fn check_out(out: &Path, overwrite: bool) -> anyhow::Result<()> {
    stereo_io::atomic::ensure_output_folder(out, "--out", &["fitted.csv"], true)?;
    let csv = out.join("fitted.csv");
    if csv.exists() && !overwrite {
        let head = stereo_io::bounded::read_bounded(&csv, 1 << 30)
            .with_context(|| format!("--out {}: reading {}", out.display(), csv.display()))?;
        anyhow::ensure!(
            head.starts_with(HEADER.as_bytes()),
            "--out {}: {} is not a fit-fog manifest; pass --overwrite to replace it or choose \
             another --out",
            out.display(),
            csv.display()
        );
    }
    Ok(())
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let ds = a.data.open()?;
    let clean = match (&a.clean_root, &a.clean_weather) {
        (Some(root), _) => {
            let mut args = a.data.clone();
            args.root = root.clone();
            args.split = None;
            CleanSource::Dataset(args.open()?)
        }
        (None, Some(w)) => {
            let mut args = a.data.clone();
            args.split = None;
            CleanSource::Weather(w.clone(), args.open()?)
        }
        (None, None) => CleanSource::None,
    };
    anyhow::ensure!(
        a.max_pixels >= 16,
        "--max-pixels {}: at least 16",
        a.max_pixels
    );
    let opts = FitOptions {
        linear: a.linear,
        max_pixels: a.max_pixels,
    };
    let csv_path = a.out.join("fitted.csv");
    // The manifest goes beside the data, never into a dataset it reads.
    for root in std::iter::once(&a.data.root).chain(a.clean_root.as_ref()) {
        anyhow::ensure!(
            !stereo_io::atomic::is_within(&a.out, root),
            "--out {} is inside the dataset {}: write the fit elsewhere",
            a.out.display(),
            root.display()
        );
    }
    check_out(&a.out, a.overwrite)?;
    let pb = super::progress::bar(ds.samples.len() as u64, "fit-fog");
    let rows = fit_dataset(&ds, &clean, &opts, &|| pb.inc(1));
    pb.finish_and_clear();
    let summary = summary_json(&rows);
    let ok = summary["fitted"].as_u64().unwrap_or(0);
    let bad = rows.len() - usize::try_from(ok).unwrap_or(0);
    let reasons = || {
        for r in rows.iter().take(5) {
            match &r.fit {
                Err(why) => eprintln!("  {}: {why}", r.id),
                Ok(f) => {
                    if let Some(w) = f.weak() {
                        eprintln!("  {}: weak: {w}", r.id);
                    }
                }
            }
        }
    };
    // A run with nothing usable writes nothing: an earlier good fit in --out stays.
    if ok == 0 {
        reasons();
        anyhow::bail!(
            "no image of {} could be fitted ({} samples); {} left as it was",
            a.data.root.display(),
            rows.len(),
            a.out.display()
        );
    }
    // fitted.csv and fitted.json describe one run: both are replaced together or not at all.
    let json_path = a.out.join("fitted.json");
    let json = serde_json::to_string_pretty(&summary)?;
    stereo_io::atomic::write_set_atomic(&[
        (&csv_path, manifest_csv(&rows).as_bytes()),
        (&json_path, json.as_bytes()),
    ])
    .with_context(|| format!("--out {}: writing the fit", a.out.display()))?;
    println!(
        "fitted {ok} of {} images into {} (β median {}, visibility median {} m)",
        rows.len(),
        csv_path.display(),
        summary["beta"]["median"],
        summary["visibility_m"]["median"],
    );
    if bad > 0 {
        reasons();
        let failed = rows.iter().filter(|r| r.fit.is_err()).count();
        eprintln!(
            "{failed} image(s) failed, {} weak (see fitted.csv for each reason)",
            bad - failed
        );
        // As `synth` does when samples failed: the output is usable, the run incomplete.
        if failed > 0 {
            std::process::exit(3);
        }
    }
    Ok(())
}
