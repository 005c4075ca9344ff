//! `fogbench eval --protocol dehaze --pred DIR --root CLEAN`: PSNR and SSIM (scikit-image's
//! definitions, `crates/metrics/src/quality.rs`) of dehazed left views `DIR/<id>.png` against
//! the clean left views of a dataset, per sample and their means.

use super::eval::Args;
use stereo_io::layout::{self, LayoutOptions, split};

pub fn run(a: &Args) -> anyhow::Result<()> {
    let root = a
        .root
        .as_ref()
        .ok_or_else(|| anyhow::anyhow!("--protocol dehaze needs --root: the clean dataset"))?;
    let mut ds = layout::discover(root, a.layout, &LayoutOptions::default())?;
    if let Some(s) = &a.split {
        split::apply(&mut ds, s)?;
    }
    let cov = metrics::quality::Covariance::default();
    let mut rows = vec![];
    for s in &ds.samples {
        let p = a.pred.join(format!("{}.png", s.id));
        if !p.is_file() {
            anyhow::ensure!(
                a.allow_missing,
                "sample {}: no dehazed image {}; pass --allow-missing to skip it",
                s.id,
                p.display()
            );
            continue;
        }
        let (img, clean) = (stereo_io::read_image(&p)?, s.read_left()?);
        let psnr = metrics::quality::psnr(&img, &clean)
            .map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?;
        let ssim = metrics::quality::ssim(&img, &clean, cov)
            .map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?;
        rows.push((s.id.clone(), psnr, ssim));
    }
    anyhow::ensure!(
        !rows.is_empty(),
        "nothing to evaluate in {}",
        a.pred.display()
    );
    let n = rows.len() as f64;
    // PSNR is averaged per image, as dehazing papers report it.
    let psnr = rows
        .iter()
        .map(|r| r.1.min(metrics::quality::PSNR_CAP))
        .sum::<f64>()
        / n;
    let ssim = rows.iter().map(|r| r.2).sum::<f64>() / n;
    if let Some(csv) = &a.csv {
        let mut text = String::from("id,psnr,ssim\n");
        for (id, p, s) in &rows {
            text.push_str(&format!("{id},{p:.6},{s:.6}\n"));
        }
        stereo_io::atomic::write_bytes_atomic(csv, text.as_bytes())?;
    }
    if let Some(json) = &a.json {
        let j = format!(
            "{{\"protocol\": \"dehaze\", \"samples\": {}, \"psnr\": {psnr}, \"ssim\": {ssim}}}\n",
            rows.len()
        );
        stereo_io::atomic::write_bytes_atomic(json, j.as_bytes())?;
    }
    println!("| samples | PSNR (dB) ↑ | SSIM ↑ |\n|---:|---:|---:|");
    println!("| {} | {psnr:.3} | {ssim:.4} |", rows.len());
    Ok(())
}
