//! `fogbench predict`: run a model on one pair or a whole dataset.

use super::dataset::DatasetArgs;
use anyhow::Context;
use clap::Parser;
use matcher::StereoInput;
use std::path::PathBuf;
use stereo_io::provenance::{self, Ledger, Status};
use stereo_io::{DispFormat, read_image, write_disparity, write_disparity_bytes};

#[derive(Parser, Debug)]
pub struct Args {
    /// Model name with parameters: sgm, sgm:paths=4, bm, dcp+sgm, preds:DIR, cmd:'…', cfdnet:W
    /// (see `fogbench models`).
    #[arg(long)]
    pub model: String,
    /// Left image (single-pair mode).
    #[arg(long, requires = "right", conflicts_with = "root")]
    pub left: Option<PathBuf>,
    #[arg(long)]
    pub right: Option<PathBuf>,
    #[command(flatten)]
    pub data: Option<DatasetArgs>,
    /// Output: a file (.pfm, .png = KITTI uint16, .npy, .exr) for one pair, or a folder for a
    /// dataset (written as OUT/<sample id>.<format>, resumable).
    #[arg(long)]
    pub out: PathBuf,
    /// Output format for a dataset: pfm, kitti, npy, exr.
    #[arg(long, default_value = "pfm", value_parser = DispFormat::parse)]
    pub format: DispFormat,
    /// Largest disparity to search (default: the model's, capped by the dataset's).
    #[arg(long)]
    pub max_disp: Option<usize>,
    /// Run the network on this burn device (cpu, or wgpu / cuda in builds with that feature);
    /// the same as `,device=NAME` in a cfdnet:/raft-stereo: spec.
    #[arg(long)]
    pub device: Option<String>,
    /// Redo every sample, replacing what OUT holds (also files another model wrote).
    #[arg(long)]
    pub overwrite: bool,
}

pub fn run(mut a: Args) -> anyhow::Result<()> {
    if let Some(d) = &a.device {
        a.model = ::models::on_device(&a.model, d).with_context(|| {
            format!(
                "--device {d}: {} is not a network (cfdnet:, raft-stereo:)",
                a.model
            )
        })?;
    }
    let model = super::models::build(&a.model)?;
    if let (Some(l), Some(r)) = (&a.left, &a.right) {
        stereo_io::ensure_not_input(&a.out, &[l, r])?;
        let (li, ri) = (read_image(l)?, read_image(r)?);
        let mut input = StereoInput::new(&li, &ri);
        input.max_disp = a.max_disp;
        let t = std::time::Instant::now();
        let d = model
            .predict(&input)
            .with_context(|| format!("{} on {} / {}", model.name(), l.display(), r.display()))?;
        write_disparity(&a.out, &d, None)?;
        println!(
            "{} -> {} ({}x{}, {:.1} % valid, {:.2} s)",
            model.name(),
            a.out.display(),
            d.width,
            d.height,
            100.0 * d.valid_fraction(),
            t.elapsed().as_secs_f64()
        );
        return Ok(());
    }
    let data = a.data.as_ref().context("give --left/--right or --root")?;
    let ds = data.open()?;
    anyhow::ensure!(
        !stereo_io::atomic::is_within(&a.out, &ds.root),
        "--out must not be inside the dataset root"
    );
    let max_disp = a
        .max_disp
        .or(stereo_io::descriptor::for_layout(ds.layout).max_disp);
    // Resume knows what produced each file: this model with these parameters from these
    // images, recorded in OUT/provenance.csv; anything else in OUT is not ours to replace.
    let producer = format!(
        "predict {} max_disp={} format={}",
        ::models::identity(&a.model, Some(model.as_ref())),
        max_disp
            .map(|d| d.to_string())
            .unwrap_or_else(|| "model".into()),
        a.format.extension()
    );
    let ledger = Ledger::open(&a.out)?;
    let pb = super::progress::bar(ds.samples.len() as u64, "predict");
    let (mut done, mut skipped, mut redone) = (0, 0, 0);
    // Samples run one after another: every model parallelises inside a pair.
    for s in &ds.samples {
        let rel = format!("{}.{}", s.id, a.format.extension());
        let out = a.out.join(&rel);
        let inputs = provenance::hash_files(&[&s.left, &s.right], "")?;
        match ledger.status(&rel, &out, &producer, &inputs) {
            Status::Fresh if !a.overwrite => {
                skipped += 1;
                pb.inc(1);
                continue;
            }
            Status::Foreign(by) if !a.overwrite => {
                pb.finish_and_clear();
                anyhow::bail!(
                    "{}: already there, written by {by}, not by {producer}; \
                     pass --overwrite to replace it or choose another --out",
                    out.display()
                );
            }
            Status::Stale => redone += 1,
            _ => {}
        }
        let (l, r) = s.read_pair()?;
        let mut input = StereoInput::new(&l, &r);
        input.id = Some(&s.id);
        input.max_disp = max_disp;
        let d = model
            .predict(&input)
            .with_context(|| format!("{} on sample {}", model.name(), s.id))?;
        let bytes = write_disparity_bytes(&out, &d, a.format)?;
        ledger.record(&rel, &producer, &inputs, &provenance::sha256_hex(&bytes))?;
        done += 1;
        pb.inc(1);
    }
    ledger.finish()?;
    pb.finish_and_clear();
    let redone = if redone > 0 {
        format!(" ({redone} redone: inputs or file changed)")
    } else {
        String::new()
    };
    println!(
        "{}: {done} predicted{redone}, {skipped} up to date, in {} ({} layout)",
        model.name(),
        a.out.display(),
        ds.layout
    );
    Ok(())
}
