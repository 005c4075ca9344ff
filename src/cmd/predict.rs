//! `fogbench predict`: run a model on one pair or a whole dataset.

use super::dataset::DatasetArgs;
use anyhow::Context;
use clap::Parser;
use matcher::StereoInput;
use std::path::Path;
use std::path::PathBuf;
use stereo_io::atomic::canonical_or_self;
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
    /// Also write the model's fog estimates into this folder: the left view's transmission as
    /// `<id>.pfm` and the airlight as `<id>.json` (models that estimate them: sdnet:W, ssmdnet:W, foggystereo:W). One
    /// pair is named after its left image.
    #[arg(long)]
    pub aux: Option<PathBuf>,
}

/// Where `--aux DIR` puts the transmission and airlight of sample `id` (relative to DIR).
fn aux_names(id: &str) -> [String; 2] {
    stereo_io::fog_estimate::paths(std::path::Path::new(""), id)
        .map(|p| p.to_string_lossy().into_owned())
}

/// Writes a model's fog estimates of sample `id` into `dir` (atomically); returns the files
/// written (relative to `dir`) with the SHA-256 of their bytes.
fn write_aux(
    dir: &std::path::Path,
    id: &str,
    model: &str,
    fog: Option<matcher::FogEstimate>,
) -> anyhow::Result<Vec<(String, String)>> {
    let fog = fog.with_context(|| {
        format!("--aux: {model} estimates no transmission or airlight (sdnet:W, ssmdnet:W and foggystereo:W do)")
    })?;
    let [t_rel, a_rel] = aux_names(id);
    if let Some(parent) = dir.join(&t_rel).parent() {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("--aux: creating {}", parent.display()))?;
    }
    let mut written = vec![];
    if let Some(t) = &fog.transmission {
        let bytes = write_disparity_bytes(&dir.join(&t_rel), t, DispFormat::Pfm)?;
        written.push((t_rel, stereo_io::hash::sha256_hex(&bytes)));
    }
    if let Some(a) = fog.airlight {
        let bytes = stereo_io::fog_estimate::write_airlight(&dir.join(&a_rel), a)?;
        written.push((a_rel, stereo_io::hash::sha256_hex(&bytes)));
    }
    Ok(written)
}

/// Checks the estimates of sample `id` may go into `dir`: none of them lands on `out` (the
/// disparity of the same sample: `--aux` and `--out` would overwrite each other), and each
/// file already there was made by `producer` (per `dir`'s ledger), unless `overwrite`.
/// Returns whether all of them are fresh.
fn check_aux(
    dir: &Path,
    ledger: &Ledger,
    id: &str,
    out: &Path,
    producer: &str,
    inputs: &str,
    overwrite: bool,
) -> anyhow::Result<bool> {
    let mut fresh = true;
    for rel in aux_names(id) {
        let p = dir.join(&rel);
        anyhow::ensure!(
            canonical_or_self(&p) != canonical_or_self(out),
            "--aux {}: the estimate {} is where --out writes the disparity; give --aux a \
             folder of its own",
            dir.display(),
            p.display()
        );
        match ledger.status(&rel, &p, producer, inputs) {
            Status::Fresh => {}
            Status::Foreign(by) if !overwrite => anyhow::bail!(
                "--aux {}: {} is already there, written by {by}, not by {producer}; pass \
                 --overwrite to replace it or choose another --aux",
                dir.display(),
                p.display()
            ),
            _ => fresh = false,
        }
    }
    Ok(fresh)
}

pub fn run(mut a: Args) -> anyhow::Result<()> {
    if let Some(d) = &a.device {
        a.model = ::models::on_device(&a.model, d).with_context(|| {
            let networks: Vec<&str> = ::models::Model::ALL
                .into_iter()
                .filter(|m| m.is_network())
                .map(::models::Model::name)
                .collect();
            format!(
                "--device {d}: {} is not a network ({})",
                a.model,
                networks.join(", ")
            )
        })?;
    }
    let model = super::models::build(&a.model)?;
    if let (Some(l), Some(r)) = (&a.left, &a.right) {
        stereo_io::ensure_not_input(&a.out, &[l, r])?;
        // Everything --aux would replace is checked before the first file is written.
        let stem = l.file_stem().and_then(|s| s.to_str()).unwrap_or("left");
        let producer = format!(
            "predict {} max_disp={}",
            ::models::identity(&a.model, Some(model.as_ref())),
            a.max_disp.map_or_else(|| "model".into(), |d| d.to_string())
        );
        let inputs = provenance::hash_files(&[l, r], "")?;
        let aux = match &a.aux {
            Some(dir) => {
                for rel in aux_names(stem) {
                    stereo_io::ensure_not_input(&dir.join(rel), &[l, r])?;
                }
                let ledger = Ledger::open(dir)?;
                check_aux(dir, &ledger, stem, &a.out, &producer, &inputs, a.overwrite)?;
                Some((dir, ledger))
            }
            None => None,
        };
        let (li, ri) = (read_image(l)?, read_image(r)?);
        let mut input = StereoInput::new(&li, &ri);
        input.max_disp = a.max_disp;
        let t = std::time::Instant::now();
        let (d, fog) = model
            .predict_with_fog(&input)
            .with_context(|| format!("{} on {} / {}", model.name(), l.display(), r.display()))?;
        write_disparity(&a.out, &d, None)?;
        if let Some((dir, ledger)) = aux {
            for (rel, sha) in write_aux(dir, stem, &model.name(), fog)? {
                ledger.record(&rel, &producer, &inputs, &sha)?;
            }
            ledger.finish()?;
        }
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
        max_disp.map_or_else(|| "model".into(), |d| d.to_string()),
        a.format.extension()
    );
    let ledger = Ledger::open(&a.out)?;
    // The estimates keep a ledger of their own, so retrained weights redo them too.
    let aux = match &a.aux {
        Some(dir) => {
            anyhow::ensure!(
                !stereo_io::atomic::is_within(dir, &ds.root),
                "--aux {} must not be inside the dataset root {}",
                dir.display(),
                ds.root.display()
            );
            // One folder for both would share `<id>.pfm` and one ledger.
            anyhow::ensure!(
                canonical_or_self(dir) != canonical_or_self(&a.out),
                "--aux {} is --out too: the transmission <id>.pfm and the disparity <id>.pfm \
                 would overwrite each other; give --aux a folder of its own",
                dir.display()
            );
            Some((dir, Ledger::open(dir)?))
        }
        None => None,
    };
    // Every file this run would replace, in --out and --aux, is checked before the first one
    // is written: a refused run leaves both folders as they were.
    let mut todo = Vec::with_capacity(ds.samples.len());
    for s in &ds.samples {
        let rel = format!("{}.{}", s.id, a.format.extension());
        let out = a.out.join(&rel);
        let inputs = provenance::hash_files(&[&s.left, &s.right], "")?;
        let status = ledger.status(&rel, &out, &producer, &inputs);
        if let Status::Foreign(by) = &status
            && !a.overwrite
        {
            anyhow::bail!(
                "{}: already there, written by {by}, not by {producer}; \
                 pass --overwrite to replace it or choose another --out",
                out.display()
            );
        }
        // A fresh disparity is redone when --aux asks for estimates that are missing or were
        // made by another model or from other images.
        let aux_done = match &aux {
            Some((dir, l)) => check_aux(dir, l, &s.id, &out, &producer, &inputs, a.overwrite)?,
            None => true,
        };
        todo.push((rel, out, inputs, status, aux_done));
    }
    let pb = super::progress::bar(ds.samples.len() as u64, "predict");
    let (mut done, mut skipped, mut redone) = (0, 0, 0);
    // Samples run one after another: every model parallelises inside a pair.
    for (s, (rel, out, inputs, status, aux_done)) in ds.samples.iter().zip(todo) {
        match status {
            Status::Fresh if !a.overwrite && aux_done => {
                skipped += 1;
                pb.inc(1);
                continue;
            }
            Status::Stale => redone += 1,
            _ => {}
        }
        // The runner the benchmark uses: the clean pair for models that need one, the map's
        // size checked.
        let run = suite::predict::run_sample(
            &*model,
            s,
            (s.left.as_path(), s.right.as_path()),
            max_disp,
            true,
        )
        .with_context(|| format!("{} on sample {}", model.name(), s.id))?;
        let (d, fog) = (run.disparity, run.fog);
        if let Some((dir, l)) = &aux {
            for (rel, sha) in write_aux(dir, &s.id, &model.name(), fog)? {
                l.record(&rel, &producer, &inputs, &sha)?;
            }
        }
        let bytes = write_disparity_bytes(&out, &d, a.format)?;
        ledger.record(
            &rel,
            &producer,
            &inputs,
            &stereo_io::hash::sha256_hex(&bytes),
        )?;
        done += 1;
        pb.inc(1);
    }
    ledger.finish()?;
    if let Some((_, l)) = aux {
        l.finish()?;
    }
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
