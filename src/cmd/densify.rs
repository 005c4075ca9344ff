//! `fogbench densify`: pseudo-dense disparity for sparse-GT datasets.

use super::dataset::DatasetArgs;
use clap::Parser;
use fogsynth::densify::{DensifyMethod, densify_dataset};
use std::path::PathBuf;

#[derive(Parser, Debug)]
pub struct Args {
    #[command(flatten)]
    pub data: DatasetArgs,
    /// Output folder: OUT/<image path>.pfm for the left and the right view of every sample.
    #[arg(long)]
    pub out: PathBuf,
    /// Classical completion of the sparse GT: background (the KITTI devkit's interpolation) or
    /// edge-aware (spread along similar colours of the left image).
    #[arg(long, default_value = "edge-aware", conflicts_with = "model")]
    pub method: String,
    /// A stereo model instead (any registered name, e.g. sgm, dcp+sgm, cfdnet:W, preds:DIR).
    #[arg(long)]
    pub model: Option<String>,
    /// With --model: keep the sparse GT where it exists.
    #[arg(long)]
    pub keep_gt: bool,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let ds = a.data.open()?;
    let model = match &a.model {
        Some(m) => Some(super::models::build(m)?),
        None => None,
    };
    let method = match (&model, a.method.as_str()) {
        (Some(m), _) => DensifyMethod::Model(m.as_ref()),
        (None, "background") => DensifyMethod::Background,
        (None, "edge-aware") => DensifyMethod::EdgeAware,
        (None, other) => anyhow::bail!("unknown densify method {other:?} (background, edge-aware)"),
    };
    let pb = super::progress::bar(ds.samples.len() as u64, "densify");
    let identity = match &a.model {
        Some(spec) => ::models::identity(spec, model.as_deref()),
        None => method.name(),
    };
    let rep = densify_dataset(&ds, &a.out, &method, &identity, a.keep_gt, &|| pb.inc(1))?;
    pb.finish_and_clear();
    println!(
        "densified {} samples with {} ({} already done) into {}",
        rep.written,
        method.name(),
        rep.skipped,
        a.out.display()
    );
    Ok(())
}
