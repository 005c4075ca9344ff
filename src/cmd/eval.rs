//! `fogbench eval`: score predictions under a devkit's protocol.

use super::TableFormat;
use super::dataset::DatasetArgs;
use anyhow::Context;
use clap::Parser;
use metrics::load::{GroundTruth, LoadOptions};
use metrics::{Protocol, evaluate};
use std::path::{Path, PathBuf};
use stereo_io::{Calibration, DispFormat};

#[derive(Parser, Debug)]
pub struct Args {
    /// Prediction file, or folder of predictions named by sample id (pfm, png, npy, exr;
    /// PixelAccurateDepth depth .npz).
    #[arg(long)]
    pub pred: PathBuf,
    /// Ground-truth file or folder (instead of --root).
    #[arg(long, conflicts_with = "root")]
    pub gt: Option<PathBuf>,
    /// The dataset (--root): GT, masks, obj_map and calibration come from its layout.
    #[command(flatten)]
    pub data: Option<DatasetArgs>,
    /// sceneflow, dssmd, dssmd-kitti, kitti2015, kitti2015-matlab, kitti2012, middlebury, eth3d,
    /// raft-stereo[:kitti|things|middlebury|eth3d], pixelaccurate[-binned[-anchor]], depth, all
    /// (default: the dataset's, else all); `dehaze`: PSNR and SSIM of dehazed left views
    /// `PRED/<id>.png` against ROOT's clean ones; `fog`: the fog estimates `predict --aux PRED`
    /// wrote (transmission MAE/RMSE, airlight error) against the fog `synth
    /// --write-transmission` rendered into ROOT.
    #[arg(long)]
    pub protocol: Option<String>,
    /// Focal length (px) for depth metrics, with --baseline.
    #[arg(long, requires = "baseline")]
    pub focal: Option<f64>,
    #[arg(long, requires = "focal")]
    pub baseline: Option<f64>,
    /// Prediction format when the extension is not enough.
    #[arg(long, value_parser = DispFormat::parse)]
    pub pred_format: Option<DispFormat>,
    /// GT format when the extension is not enough (with --gt).
    #[arg(long, value_parser = DispFormat::parse)]
    pub gt_format: Option<DispFormat>,
    /// Write the summary as JSON to FILE (`-` for standard output).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write one row per sample to FILE.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Summary table format.
    #[arg(long, value_enum, default_value_t = TableFormat::Md)]
    pub format: TableFormat,
    /// Skip samples without a prediction instead of failing.
    #[arg(long)]
    pub allow_missing: bool,
}

/// The report files may not land on anything eval reads: a prediction, a GT file, anything in
/// the dataset root or among the predictions, nor on each other.
fn check_outputs(a: &Args) -> anyhow::Result<()> {
    let outs: Vec<(&str, &Path)> = [("--json", &a.json), ("--csv", &a.csv)]
        .into_iter()
        .filter_map(|(n, p)| p.as_deref().map(|p| (n, p)))
        .filter(|(_, p)| p.as_os_str() != "-")
        .collect();
    if let [(_, j), (_, c)] = outs.as_slice() {
        anyhow::ensure!(
            stereo_io::atomic::canonical_or_self(j) != stereo_io::atomic::canonical_or_self(c),
            "--json and --csv name the same file {}; one report would be lost",
            j.display()
        );
    }
    for (flag, out) in outs {
        for (what, input) in [
            ("--pred", Some(&a.pred)),
            ("--gt", a.gt.as_ref()),
            ("--root", a.data.as_ref().map(|d| &d.root)),
        ] {
            let Some(input) = input else { continue };
            let inside = if input.is_dir() {
                stereo_io::atomic::is_within(out, input)
            } else {
                stereo_io::atomic::ensure_not_input(out, &[input]).is_err()
            };
            anyhow::ensure!(
                !inside,
                "{flag} {}: refusing to write into the data eval reads ({what} {}); choose a path outside it",
                out.display(),
                input.display()
            );
        }
    }
    Ok(())
}

pub fn run(a: Args) -> anyhow::Result<()> {
    check_outputs(&a)?;
    if a.protocol.as_deref() == Some("dehaze") {
        return super::eval_quality::run(&a);
    }
    if a.protocol.as_deref() == Some("fog") {
        return super::eval_fog::run(&a);
    }
    let calib = match (a.focal, a.baseline) {
        (Some(f), Some(b)) => {
            let c = Calibration::new(f, b, 0.0, "command line");
            c.validate()?;
            Some(c)
        }
        _ => None,
    };
    let opts = LoadOptions {
        pred_format: a.pred_format,
        gt_format: a.gt_format,
        calib,
        allow_missing: a.allow_missing,
    };
    let ds;
    let (gt, protocol) = if let Some(data) = &a.data {
        ds = data.open()?;
        let protocol_name = a
            .protocol
            .clone()
            .or_else(|| stereo_io::descriptor::for_layout(ds.layout).protocol)
            .unwrap_or_else(|| "all".into());
        let protocol = Protocol::parse(&protocol_name, Some(ds.layout))?;
        anyhow::ensure!(
            a.pred.is_dir(),
            "--pred {} must be a folder when --root is given",
            a.pred.display()
        );
        (GroundTruth::dataset(&ds), protocol)
    } else {
        let gt =
            a.gt.as_ref()
                .context("give --gt FILE|DIR or --root DATASET")?;
        let protocol = Protocol::parse(a.protocol.as_deref().unwrap_or("all"), None)?;
        let gt = GroundTruth::path(gt)?;
        anyhow::ensure!(
            !gt.is_file() || a.pred.is_file(),
            "--gt is a file, so --pred must be a file too"
        );
        (gt, protocol)
    };
    let pb = super::progress::bar(gt.ids().len() as u64, "eval");
    let load = |id: &str| gt.load(&a.pred, id, &opts);
    let report = evaluate(&protocol, gt.ids(), &load, &|| pb.inc(1))?;
    pb.finish_and_clear();
    if let Some(j) = &a.json {
        let text = serde_json::to_string_pretty(&report.to_json())?;
        if j.as_os_str() == "-" {
            println!("{text}");
        } else {
            stereo_io::atomic::write_bytes_atomic(j, text.as_bytes())?;
        }
    }
    if let Some(c) = &a.csv {
        stereo_io::atomic::write_bytes_atomic(c, report.per_sample_csv().as_bytes())?;
    }
    if a.json.as_deref() != Some(Path::new("-")) {
        println!(
            "protocol {} — {} samples, {} valid pixels{}\n",
            report.protocol,
            report.per_sample.len(),
            report.valid_pixels,
            if report.missing.is_empty() {
                String::new()
            } else {
                format!(", {} missing", report.missing.len())
            }
        );
        print!("{}", report.summary_table(a.format.name()));
    }
    Ok(())
}
