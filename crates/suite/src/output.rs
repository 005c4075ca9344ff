//! Writes a run's results folder: the tables (md, csv, tex), the per-sample CSV, the figures,
//! copies of the predictions, and `report.md` linking them with provenance and timings. Every
//! file goes through a temporary name and a rename.

use crate::config::{BenchConfig, slug};
use crate::error::{Result, SuiteError};
use crate::run::Results;
use crate::{grid, plot, table_csv, tables};
use std::fmt::Write;
use std::path::{Path, PathBuf};
use stereo_io::atomic::write_bytes_atomic;

/// Where the run came from, for the report.
#[derive(Clone, Debug, Default)]
pub struct Provenance {
    /// Program name and version.
    pub tool: String,
    /// The checkout's commit; None outside a git checkout.
    pub git_commit: Option<String>,
    /// Which config ran, in words (its path, or what the demo embedded).
    pub config: String,
    /// The command line, joined with spaces.
    pub command: String,
}

/// What was written, for the caller to print.
#[derive(Debug)]
pub struct Written {
    /// `report.md` in the results folder.
    pub report: PathBuf,
    /// Every file written except the copied predictions, `report.md` last.
    pub files: Vec<PathBuf>,
    /// Cells that failed, each a line of the tables' Failed list.
    pub failed_cells: usize,
}

fn put(out: &Path, name: &str, bytes: &[u8], files: &mut Vec<PathBuf>) -> Result<()> {
    let p = out.join(name);
    write_bytes_atomic(&p, bytes)?;
    files.push(p);
    Ok(())
}

/// Writes the results folder `out` (made if missing) of `r`, the run of `cfg`.
pub fn write(cfg: &BenchConfig, r: &Results, out: &Path, prov: &Provenance) -> Result<Written> {
    std::fs::create_dir_all(out).map_err(|e| SuiteError::Write {
        path: out.to_path_buf(),
        reason: e.to_string(),
    })?;
    let mut files = Vec::new();
    let ts = tables::tables(r, &cfg.tables.ablation);
    let md = tables::markdown(r, &ts);
    put(out, "table.md", md.as_bytes(), &mut files)?;
    put(
        out,
        "table.csv",
        table_csv::csv(r, &ts).as_bytes(),
        &mut files,
    )?;
    put(
        out,
        "table.tex",
        tables::latex(r, &ts).as_bytes(),
        &mut files,
    )?;
    put(
        out,
        "per_sample.csv",
        table_csv::per_sample_csv(r).as_bytes(),
        &mut files,
    )?;
    put(
        out,
        "metrics.csv",
        table_csv::metrics_csv(r).as_bytes(),
        &mut files,
    )?;
    if !r.fog_estimates.is_empty() {
        put(
            out,
            "fog_estimates.csv",
            fog_estimates_csv(r).as_bytes(),
            &mut files,
        )?;
    }
    let scores = cfg
        .reference()
        .and_then(|reference| crate::scores::compute(r, &reference));
    let scores_md = scores.as_ref().map(|s| crate::scores::markdown(r, s));
    if let (Some(s), Some(md)) = (&scores, &scores_md) {
        put(out, "scores.md", md.as_bytes(), &mut files)?;
        put(
            out,
            "scores.csv",
            crate::scores::csv(r, s).as_bytes(),
            &mut files,
        )?;
        put(
            out,
            "scores.tex",
            crate::scores::latex(r, s).as_bytes(),
            &mut files,
        )?;
    }
    let robust = plot::robustness_figure(r, cfg.figures.robustness_metric.as_deref());
    if let Some(fig) = &robust {
        for (ext, bytes) in fig.outputs() {
            put(out, &format!("robustness.{ext}"), &bytes, &mut files)?;
        }
    }
    let fog_ci = match &cfg.figures.condition {
        Some(n) => r.conditions.iter().position(|c| &c.name == n),
        None => r
            .conditions
            .iter()
            .position(|c| !c.is_clean() && c.sweep.is_none() && c.severity.is_none())
            .or_else(|| r.conditions.iter().position(|c| !c.is_clean())),
    };
    let clean_ci = r
        .conditions
        .iter()
        .position(super::prepare::Condition::is_clean);
    let mut grids = Vec::new();
    let mut grid_errors = Vec::new();
    for q in &cfg.figures.qualitative {
        let Some((dname, id)) = q.split_once('/') else {
            continue;
        };
        let Some(di) = r.datasets.iter().position(|d| d.name == dname) else {
            continue;
        };
        let Some(ci) = fog_ci else {
            grid_errors.push(format!("{q}: no foggy condition to show"));
            continue;
        };
        match grid::grid_figure(r, di, id, ci, clean_ci) {
            Ok(fig) => {
                let stem = format!("qualitative-{}-{}", slug(dname), slug(id));
                for (ext, bytes) in fig.outputs() {
                    put(out, &format!("{stem}.{ext}"), &bytes, &mut files)?;
                }
                grids.push((q.clone(), format!("{stem}.png")));
            }
            Err(e) => grid_errors.push(format!("{q}: {e}")),
        }
    }
    if cfg.output.predictions {
        for ((di, ci, mi, id), src) in &r.preds {
            let dst = out
                .join("predictions")
                .join(slug(&r.datasets[*di].name))
                .join(slug(&r.conditions[*ci].name))
                .join(slug(&r.models[*mi].label))
                .join(format!("{id}.pfm"));
            let bytes = std::fs::read(src).map_err(|e| SuiteError::Write {
                path: src.clone(),
                reason: e.to_string(),
            })?;
            write_bytes_atomic(&dst, &bytes)?;
        }
    }
    if let Some(sc) = &scores {
        let pairs = leaderboard_pairs(cfg, r, out, fog_ci, &mut files)?;
        put(
            out,
            "leaderboard.html",
            crate::leaderboard::html(r, sc, &pairs).as_bytes(),
            &mut files,
        )?;
    }
    let failures = tables::failure_lines(r);
    let report = report(
        cfg,
        r,
        prov,
        &md,
        scores_md.as_deref(),
        robust.is_some(),
        &grids,
        &grid_errors,
    );
    put(out, "report.md", report.as_bytes(), &mut files)?;
    Ok(Written {
        report: out.join("report.md"),
        files,
        failed_cells: failures.len(),
    })
}

/// The clean and foggy left views of each qualitative sample, copied beside the page (the
/// files as they are, so the page shows the exact bytes scored).
fn leaderboard_pairs(
    cfg: &BenchConfig,
    r: &Results,
    out: &Path,
    fog_ci: Option<usize>,
    files: &mut Vec<PathBuf>,
) -> Result<Vec<crate::leaderboard::Pair>> {
    let mut pairs = Vec::new();
    let Some(ci) = fog_ci else {
        return Ok(pairs);
    };
    for q in &cfg.figures.qualitative {
        let Some((dname, id)) = q.split_once('/') else {
            continue;
        };
        let Some(di) = r.data.iter().position(|d| d.name == dname) else {
            continue;
        };
        let data = &r.data[di].data;
        let (Some(s), Some(f)) = (
            data.samples.iter().find(|s| s.id == id),
            r.fogged
                .get(&(dname.to_string(), r.conditions[ci].name.clone())),
        ) else {
            continue;
        };
        if f.failed.contains_key(id) {
            continue;
        }
        let (foggy, _) = crate::fog::pair_paths(data, s, f);
        let mut names = Vec::new();
        for (src, kind) in [(&s.left, "clean"), (&foggy, "foggy")] {
            let ext = src.extension().and_then(|e| e.to_str()).unwrap_or("png");
            let name = format!("leaderboard-{}-{}-{kind}.{ext}", slug(dname), slug(id));
            let bytes = std::fs::read(src).map_err(|e| SuiteError::Write {
                path: src.clone(),
                reason: e.to_string(),
            })?;
            put(out, &name, &bytes, files)?;
            names.push(name);
        }
        pairs.push(crate::leaderboard::Pair {
            title: format!("{q} · {}", r.conditions[ci].name),
            clean: names[0].clone(),
            foggy: names[1].clone(),
        });
    }
    Ok(pairs)
}

fn median(v: &[f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    Some(s[s.len() / 2])
}

#[allow(clippy::too_many_arguments)]
fn report(
    cfg: &BenchConfig,
    r: &Results,
    prov: &Provenance,
    table_md: &str,
    scores_md: Option<&str>,
    robust: bool,
    grids: &[(String, String)],
    grid_errors: &[String],
) -> String {
    let mut s = format!("# {}\n\n", r.title);
    let _ = writeln!(
        s,
        "Files: [table.md](table.md) · [table.csv](table.csv) · [table.tex](table.tex) · \
         [per_sample.csv](per_sample.csv) · [metrics.csv](metrics.csv) (what each metric \
         key means){}{}{}\n",
        if scores_md.is_some() {
            " · [scores.md](scores.md) · [scores.csv](scores.csv) · [scores.tex](scores.tex) · [leaderboard.html](leaderboard.html)"
        } else {
            ""
        },
        if robust {
            " · [robustness.png](robustness.png)"
        } else {
            ""
        },
        if cfg.output.predictions {
            " · predictions/ (PFM, by dataset/condition/model)"
        } else {
            ""
        }
    );
    // The tables themselves, without their top heading.
    let body = table_md.split_once('\n').map_or(table_md, |x| x.1);
    s.push_str(body.trim_start());
    s.push('\n');
    if let Some(sc) = scores_md {
        s.push_str(sc);
    }
    s.push_str(&dehazing_md(r));
    s.push_str(&fog_estimates_md(r));
    if robust {
        s.push_str("## Robustness\n\n![robustness](robustness.png)\n\n");
    }
    if !grids.is_empty() || !grid_errors.is_empty() {
        s.push_str("## Qualitative\n\n");
        for (q, name) in grids {
            let _ = writeln!(s, "{q}\n\n![{q}]({name})\n");
        }
        for e in grid_errors {
            let _ = writeln!(s, "- not drawn: {e}");
        }
        s.push('\n');
    }
    s.push_str("## Setup\n\n");
    let _ = writeln!(s, "- fogbench: {}", prov.tool);
    let _ = writeln!(
        s,
        "- git commit: {}",
        prov.git_commit
            .as_deref()
            .unwrap_or("unknown (not run from a git checkout)")
    );
    let _ = writeln!(s, "- config: {} (sha256 {})", prov.config, r.config_hash);
    let _ = writeln!(s, "- command: `{}`", prov.command);
    let _ = writeln!(
        s,
        "- fog seed: {} (each condition mixes in its name)",
        r.seed
    );
    s.push_str("\nDatasets:\n\n");
    for d in &r.datasets {
        let _ = writeln!(
            s,
            "- {}: {}; protocol {}; max disparity {}",
            d.name,
            d.source,
            d.protocol,
            d.max_disp.map_or_else(|| "-".into(), |m| m.to_string())
        );
    }
    s.push_str("\nConditions:\n\n");
    for c in &r.conditions {
        let fog = match &c.fog {
            None => "clean".to_string(),
            Some(f) => serde_json::to_string(f).unwrap_or_default(),
        };
        let _ = writeln!(s, "- {}: {fog}", c.name);
    }
    for d in &cfg.datasets {
        for (c, f) in &d.fog {
            let _ = writeln!(
                s,
                "- {c} on {}: {}",
                d.name,
                serde_json::to_string(f).unwrap_or_default()
            );
        }
    }
    s.push_str("\nModels:\n\n| Method | spec | pairs run | cached | median s/pair | trained (s) |\n|---|---|---:|---:|---:|---:|\n");
    for m in &r.models {
        let _ = writeln!(
            s,
            "| {} | `{}` | {} | {} | {} | {} |",
            m.label,
            m.spec,
            m.seconds.len(),
            m.cached,
            median(&m.seconds).map_or_else(|| "-".into(), |v| format!("{v:.3}")),
            m.train_seconds
                .map_or_else(|| "-".into(), |v| format!("{v:.0}")),
        );
    }
    s.push_str("\nWall time per stage:\n\n");
    for (k, v) in &r.timings {
        let _ = writeln!(s, "- {k}: {v:.1} s");
    }
    s
}

/// A table with a row per model and a column per (dataset, condition) of `cells`, each cell
/// formatted by `cell` (empty when there are no cells).
fn cell_table<T>(
    r: &Results,
    cells: &std::collections::BTreeMap<(usize, usize, usize), T>,
    heading: &str,
    cell: impl Fn(&T) -> String,
) -> String {
    if cells.is_empty() {
        return String::new();
    }
    let mut cols: Vec<(usize, usize)> = cells.keys().map(|k| (k.0, k.1)).collect();
    cols.sort();
    cols.dedup();
    let mut rows: Vec<usize> = cells.keys().map(|k| k.2).collect();
    rows.sort();
    rows.dedup();
    let mut s = format!("{heading}\n\n| Method |");
    for (di, ci) in &cols {
        let _ = write!(s, " {} {} |", r.datasets[*di].name, r.conditions[*ci].name);
    }
    s.push_str("\n|---|");
    s.push_str(&"---:|".repeat(cols.len()));
    s.push('\n');
    for mi in rows {
        let _ = write!(s, "| {} |", r.models[mi].label);
        for (di, ci) in &cols {
            let text = cells.get(&(*di, *ci, mi)).map(&cell).unwrap_or_default();
            let text = text.replace('|', "/").replace(['\n', '\r'], " / ");
            let _ = write!(s, " {text} |");
        }
        s.push('\n');
    }
    s.push('\n');
    s
}

/// `## Dehazing quality`: a row per model with a dehazing stage, PSNR / SSIM per dataset and
/// foggy condition (empty when no model dehazes).
pub fn dehazing_md(r: &Results) -> String {
    use crate::quality::Quality;
    cell_table(
        r,
        &r.quality,
        "## Dehazing quality\n\nPSNR (dB) / SSIM of the dehazed left views against the clean ones \
         (scikit-image's definitions), means over the samples.",
        |q| match q {
            Quality::Scored { psnr, ssim, .. } => format!("{psnr:.2} / {ssim:.3}"),
            Quality::Failed(e) => format!("failed: {e}"),
        },
    )
}

/// `fog_estimates.csv`: one row per (dataset, condition, model) of [`fog_estimates_md`].
pub fn fog_estimates_csv(r: &Results) -> String {
    use crate::fog_scores::FogScore;
    let mut s = String::from(
        "dataset,condition,model,samples,transmission_mae,transmission_rmse,airlight_error,error\n",
    );
    for ((di, ci, mi), f) in &r.fog_estimates {
        let names = [
            &r.datasets[*di].name,
            &r.conditions[*ci].name,
            &r.models[*mi].label,
        ];
        let mut fields: Vec<String> = names.iter().map(|n| (*n).clone()).collect();
        match f {
            FogScore::Scored(m) => fields.extend([
                m.samples.to_string(),
                format!("{:.6}", m.transmission_mae),
                format!("{:.6}", m.transmission_rmse),
                format!("{:.6}", m.airlight),
                String::new(),
            ]),
            FogScore::Failed(e) => {
                fields.extend(["", "", "", ""].map(String::from));
                fields.push(e.clone());
            }
        }
        s.push_str(&stereo_io::csv::line(&fields));
    }
    s
}

/// `## Fog estimates`: a row per model that estimates the fog, transmission MAE / RMSE and
/// airlight error per dataset and foggy condition (empty when no model estimates it).
pub fn fog_estimates_md(r: &Results) -> String {
    use crate::fog_scores::FogScore;
    cell_table(
        r,
        &r.fog_estimates,
        "## Fog estimates\n\nThe left view's transmission (MAE / RMSE) and the airlight (mean \
         absolute error over R, G, B) against the rendered fog, per-image means; lower is better.",
        |f| match f {
            FogScore::Scored(m) => format!(
                "{:.3} / {:.3} · A {:.3}",
                m.transmission_mae, m.transmission_rmse, m.airlight
            ),
            FogScore::Failed(e) => format!("failed: {e}"),
        },
    )
}
