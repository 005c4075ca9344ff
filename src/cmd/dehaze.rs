//! `fogbench dehaze`: dehazing by the dark-channel prior (the stage of `dcp+MODEL`, the
//! default) or a trained FFA-Net / AOD-Net (`--model ffa:W`, `aod:W`), of one image
//! (`IN OUT`) or of every left view of a dataset (`--root FOGGY --out DIR`: `DIR/<id>.png`, for
//! `fogbench eval --protocol dehaze`).

use anyhow::Context;
use clap::Parser;
use std::path::{Path, PathBuf};
use stereo_io::Image;
use stereo_io::provenance::{self, Ledger, Status};

#[derive(Parser, Debug)]
pub struct Args {
    /// The hazy image (one-image mode).
    #[arg(required_unless_present = "root", conflicts_with = "root")]
    pub input: Option<PathBuf>,
    /// Where the dehazed image goes (one-image mode).
    #[arg(required_unless_present = "root")]
    pub output: Option<PathBuf>,
    /// A dataset whose left views to dehaze (--root, with --out).
    #[command(flatten)]
    pub data: Option<super::dataset::DatasetArgs>,
    /// With --root: the folder that receives `<sample id>.png`.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write the refined transmission as a grey PNG (dcp, one image only).
    #[arg(long)]
    pub transmission: Option<PathBuf>,
    /// `dcp` (default), `ffa:WEIGHTS` or `aod:WEIGHTS` (`,device=…` allowed).
    #[arg(long, default_value = "dcp")]
    pub model: String,
    /// With --root: replace files in --out that another command or model wrote.
    #[arg(long)]
    pub overwrite: bool,
}

/// A dehazer chosen by name: the dark-channel prior (which also gives a transmission map) or
/// any stage the model catalogue builds (`ffa:tiny`, `aod:W,device=wgpu`).
enum Method {
    Dcp,
    Learned(String, ::models::DehazeFn),
}

impl Method {
    fn open(model: &str) -> anyhow::Result<Self> {
        if model.trim() == "dcp" {
            return Ok(Method::Dcp);
        }
        let name = matcher::ModelSpec::parse_stage(model)?.name;
        let d = ::models::dehazer_stage(model)
            .with_context(|| format!("--model {model}: dcp, ffa:WEIGHTS or aod:WEIGHTS"))?;
        Ok(Method::Learned(name, d))
    }

    fn dehaze(&self, img: &Image) -> anyhow::Result<Image> {
        Ok(match self {
            Method::Dcp => baselines::dcp::dehaze(img, &baselines::DcpParams::default()).image,
            Method::Learned(_, d) => d(img)?,
        })
    }
}

fn dataset(
    a: &Args,
    data: &super::dataset::DatasetArgs,
    out: &Path,
    m: &Method,
) -> anyhow::Result<()> {
    let root = &data.root;
    anyhow::ensure!(a.transmission.is_none(), "--transmission is for one image");
    anyhow::ensure!(
        !stereo_io::atomic::is_within(out, root),
        "--out {} lies inside --root {}; the dataset would be written into",
        out.display(),
        root.display()
    );
    let ds = data.open()?;
    anyhow::ensure!(
        !ds.samples.is_empty(),
        "{} holds no samples",
        root.display()
    );
    // The folder's ledger says which files this command wrote; anything else there (another
    // dataset's images, another model's output) is refused before the first write.
    let producer = format!("dehaze {}", a.model);
    let ledger = Ledger::open(out)?;
    let mut todo = Vec::with_capacity(ds.samples.len());
    for s in &ds.samples {
        let rel = format!("{}.png", s.id);
        let path = out.join(&rel);
        let inputs = provenance::hash_files(&[&s.left], "")?;
        if let Status::Foreign(by) = ledger.status(&rel, &path, &producer, &inputs)
            && !a.overwrite
        {
            anyhow::bail!(
                "--out {}: {} is already there, written by {by}, not by {producer}; pass \
                 --overwrite to replace it or choose another --out",
                out.display(),
                path.display()
            );
        }
        todo.push((rel, path, inputs));
    }
    for (s, (rel, path, inputs)) in ds.samples.iter().zip(todo) {
        let img = s.read_left()?;
        let bytes =
            stereo_io::image::encode_image(&m.dehaze(&img)?, stereo_io::image::ImageFormat::Png)
                .with_context(|| format!("encoding {}", path.display()))?;
        stereo_io::atomic::write_bytes_atomic(&path, &bytes)?;
        ledger.record(
            &rel,
            &producer,
            &inputs,
            &stereo_io::hash::sha256_hex(&bytes),
        )?;
    }
    ledger.finish()?;
    println!(
        "{} left views dehazed ({}) -> {}",
        ds.samples.len(),
        a.model,
        out.display()
    );
    Ok(())
}

pub fn run(a: Args) -> anyhow::Result<()> {
    anyhow::ensure!(
        a.data.is_none() || a.out.is_some(),
        "--root needs --out DIR: the folder that receives <sample id>.png"
    );
    let m = Method::open(&a.model)?;
    if let (Some(data), Some(out)) = (&a.data, &a.out) {
        return dataset(&a, data, out, &m);
    }
    let (Some(input), Some(output)) = (&a.input, &a.output) else {
        anyhow::bail!("give IN OUT, or --root DATASET --out DIR");
    };
    stereo_io::ensure_not_input(output, &[input])?;
    if let Some(t) = &a.transmission {
        anyhow::ensure!(
            matches!(m, Method::Dcp),
            "--transmission is the dark-channel prior's; {} estimates none",
            a.model
        );
        stereo_io::ensure_not_input(t, &[input])?;
        anyhow::ensure!(
            stereo_io::atomic::canonical_or_self(t) != stereo_io::atomic::canonical_or_self(output),
            "--transmission {} is the output image too; one would be lost",
            t.display()
        );
    }
    let img = stereo_io::read_image(input)?;
    if let Method::Learned(name, _) = &m {
        stereo_io::write_image(output, &m.dehaze(&img)?)?;
        println!("{name} dehazed -> {}", output.display());
        return Ok(());
    }
    let d = baselines::dcp::dehaze(&img, &baselines::DcpParams::default());
    stereo_io::write_image(output, &d.image)?;
    if let Some(t) = &a.transmission {
        let timg = stereo_io::Image::from_vec(img.width, img.height, 1, d.transmission.clone());
        stereo_io::write_image(t, &timg)?;
    }
    println!(
        "airlight {:.3},{:.3},{:.3}; mean transmission {:.3} -> {}",
        d.airlight[0],
        d.airlight[1],
        d.airlight[2],
        d.transmission.iter().sum::<f32>() / d.transmission.len() as f32,
        output.display()
    );
    Ok(())
}
