//! `fogbench fit-fog`: β and airlight of every image of a real foggy dataset, from its depth
//! (and the clean image of the same scene where there is one), into a manifest that
//! `--preset fitted:FILE` draws new fog from.

use super::dataset::DatasetArgs;
use clap::Parser;
use fogfit::{CleanSource, FitOptions, fit_dataset, manifest_csv, summary_json};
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
    let pb = super::progress::bar(ds.samples.len() as u64, "fit-fog");
    let rows = fit_dataset(&ds, &clean, &opts, &|| pb.inc(1));
    pb.finish_and_clear();
    std::fs::create_dir_all(&a.out)?;
    stereo_io::atomic::write_bytes_atomic(&csv_path, manifest_csv(&rows).as_bytes())?;
    let summary = summary_json(&rows);
    stereo_io::atomic::write_bytes_atomic(
        &a.out.join("fitted.json"),
        serde_json::to_string_pretty(&summary)?.as_bytes(),
    )?;
    let failed = rows.iter().filter(|r| r.fit.is_err()).count();
    println!(
        "fitted {} of {} images into {} (β median {}, visibility median {} m)",
        rows.len() - failed,
        rows.len(),
        csv_path.display(),
        summary["beta"]["median"],
        summary["visibility_m"]["median"],
    );
    for r in rows.iter().filter(|r| r.fit.is_err()).take(5) {
        if let Err(why) = &r.fit {
            eprintln!("  {}: {why}", r.id);
        }
    }
    anyhow::ensure!(
        failed < rows.len(),
        "no image could be fitted (see fitted.csv for each reason)"
    );
    Ok(())
}
