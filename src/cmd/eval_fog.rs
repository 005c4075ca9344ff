//! `fogbench eval --protocol fog --pred DIR --root FOGGED`: a model's fog estimates (`predict
//! --aux DIR`) against the fog `synth --write-transmission` rendered into FOGGED: transmission
//! MAE and RMSE of the left view and airlight error (`metrics::fog`), per sample and their
//! per-image means.

use super::eval::Args;
use anyhow::Context;
use fogsynth::manifest;
use fogsynth::synth::transmission_path;
use metrics::fog::{FogMeans, airlight_error, transmission_errors};
use std::path::Path;
use stereo_io::fog_estimate;

pub fn run(a: &Args) -> anyhow::Result<()> {
    let root = &a
        .data
        .as_ref()
        .context(
            "--protocol fog needs --root: the output of `fogbench synth --write-transmission`",
        )?
        .root;
    let rows = manifest::read_all(root)?;
    anyhow::ensure!(
        !rows.is_empty(),
        "{}: no {} (the output of `fogbench synth --write-transmission`)",
        root.display(),
        manifest::MANIFEST
    );
    // The estimates' ledger (written by `predict --aux`) records the images each was made
    // from: estimates made for an earlier fog of the root are stale, not scored. Files with
    // no record (made by other tools, or by hand) are scored as given.
    let ledger = stereo_io::provenance::Ledger::open(&a.pred)?;
    let mut sum = FogMeans::default();
    let mut lines = vec![];
    for (id, row) in &rows {
        let [t_est, a_est] = fog_estimate::paths(&a.pred, id);
        if !t_est.is_file() || !a_est.is_file() {
            anyhow::ensure!(
                a.allow_missing,
                "sample {id}: no fog estimate {} / {}; pass --allow-missing to skip it",
                t_est.display(),
                a_est.display()
            );
            continue;
        }
        let t_true = transmission_path(root, id, true);
        anyhow::ensure!(
            t_true.is_file(),
            "sample {id}: no rendered transmission {}; fog the dataset with `fogbench synth --write-transmission`",
            t_true.display()
        );
        let a_true = row.airlight().with_context(|| {
            format!(
                "sample {id}: {} has no readable airlight",
                root.join(manifest::MANIFEST).display()
            )
        })?;
        let images = [root.join(&row.out_left), root.join(&row.out_right)];
        for (est, rel) in [&t_est, &a_est]
            .iter()
            .zip(fog_estimate::paths(Path::new(""), id))
        {
            let Some(recorded) = ledger.recorded_inputs(&rel.to_string_lossy()) else {
                continue;
            };
            let now = stereo_io::provenance::hash_files(&[&images[0], &images[1]], "")?;
            anyhow::ensure!(
                recorded == now,
                "sample {id}: {} was made from other images than {} holds now (re-fogged since?); \
                 predict the estimates again",
                est.display(),
                root.display()
            );
        }
        let t_map = stereo_io::read_disparity(&t_est, None)?;
        // A transmission is a fraction in [0, 1].
        if let Some(v) = t_map
            .data
            .iter()
            .find(|v| !v.is_nan() && !(0.0..=1.0).contains(*v))
        {
            anyhow::bail!(
                "sample {id}: {}: transmission {v} lies outside [0, 1]",
                t_est.display()
            );
        }
        let t = transmission_errors(
            &t_map,
            &stereo_io::read_disparity(&t_true, None)?,
            &format!("sample {id} ({})", t_est.display()),
        )?;
        let air = airlight_error(fog_estimate::read_airlight(&a_est)?, a_true);
        lines.push(format!("{id},{:.6},{:.6},{air:.6}", t.mae, t.rmse));
        sum.add(t, air);
    }
    anyhow::ensure!(
        sum.samples > 0,
        "nothing to evaluate in {}",
        a.pred.display()
    );
    let m = sum.means();
    if let Some(csv) = &a.csv {
        let mut text = String::from("id,transmission_mae,transmission_rmse,airlight_error\n");
        for l in &lines {
            text.push_str(l);
            text.push('\n');
        }
        stereo_io::atomic::write_bytes_atomic(csv, text.as_bytes())?;
    }
    let json = serde_json::json!({
        "protocol": "fog",
        "samples": m.samples,
        "transmission_mae": m.transmission_mae,
        "transmission_rmse": m.transmission_rmse,
        "airlight_error": m.airlight,
    });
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
        m.samples.to_string(),
        format!("{:.4}", m.transmission_mae),
        format!("{:.4}", m.transmission_rmse),
        format!("{:.4}", m.airlight),
    ];
    match a.format {
        super::TableFormat::Md => {
            println!(
                "| samples | transmission MAE ↓ | transmission RMSE ↓ | airlight error ↓ |\n|---:|---:|---:|---:|"
            );
            println!("| {} | {} | {} | {} |", vals[0], vals[1], vals[2], vals[3]);
        }
        f => print!(
            "{}",
            metrics::report::summary_table(
                f.name(),
                &[
                    "samples",
                    "transmission_mae",
                    "transmission_rmse",
                    "airlight_error"
                ],
                &vals
            )
        ),
    }
    Ok(())
}
