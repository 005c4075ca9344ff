//! `fogbench eval --protocol dehaze --pred DIR --root CLEAN`: PSNR and SSIM (scikit-image's
//! definitions, `crates/metrics/src/quality.rs`) of dehazed left views `DIR/<id>.png` against
//! the clean left views of a dataset, per sample and their means.

use super::eval::Args;
use metrics::quality::QualityMeans;

pub fn run(a: &Args) -> anyhow::Result<()> {
    let data = a
        .data
        .as_ref()
        .ok_or_else(|| anyhow::anyhow!("--protocol dehaze needs --root: the clean dataset"))?;
    let ds = data.open()?;
    let cov = metrics::quality::Covariance::default();
    let mut rows = vec![];
    let mut means = QualityMeans::default();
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
        means.add(psnr, ssim);
        rows.push((s.id.clone(), psnr, ssim));
    }
    // PSNR is averaged per image, as dehazing papers report it.
    let Some((psnr, ssim)) = means.means() else {
        anyhow::bail!("nothing to evaluate in {}", a.pred.display());
    };
    if let Some(csv) = &a.csv {
        let mut text = String::from("id,psnr,ssim\n");
        for (id, p, s) in &rows {
            text.push_str(&format!("{id},{p:.6},{s:.6}\n"));
        }
        stereo_io::atomic::write_bytes_atomic(csv, text.as_bytes())?;
    }
    let json = serde_json::json!({
        "protocol": "dehaze",
        "samples": means.samples(),
        "psnr": psnr,
        "ssim": ssim,
    });
    // `--json -` is the report on standard output, alone (as for every protocol).
    match a.json.as_deref() {
        Some(p) if p.as_os_str() == "-" => {
            println!("{}", serde_json::to_string_pretty(&json)?);
            return Ok(());
        }
        Some(p) => {
            let text = serde_json::to_string_pretty(&json)? + "\n";
            stereo_io::atomic::write_bytes_atomic(p, text.as_bytes())?;
        }
        None => {}
    }
    let vals = [
        means.samples().to_string(),
        format!("{psnr:.3}"),
        format!("{ssim:.4}"),
    ];
    match a.format {
        super::TableFormat::Md => {
            println!("| samples | PSNR (dB) ↑ | SSIM ↑ |\n|---:|---:|---:|");
            println!("| {} | {} | {} |", vals[0], vals[1], vals[2]);
        }
        f => print!(
            "{}",
            metrics::report::summary_table(f.name(), &["samples", "psnr", "ssim"], &vals)
        ),
    }
    Ok(())
}
