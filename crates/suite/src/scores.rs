//! The robustness scores of the `[[severity]]` scales: per scale, dataset and model the main
//! error at each level and clean, the corruption error (CE) and its relative form (rCE) against
//! the reference model, the relative robustness (RR), the area under the visibility curve
//! (AUVC, physical scale) and their means over the datasets (mCE, mrCE, mRR), with the
//! definitions of `metrics::robustness`; written as `scores.md`, `scores.csv` and `scores.tex`.

use crate::run::{Cell, Results};
use crate::severity::Scheme;
use metrics::robustness::{self as rb, score_info};
use std::fmt::Write;

/// One dataset's scores under one scale, each a vector by model position.
#[derive(Clone, Debug, PartialEq)]
pub struct DatasetScores {
    /// The dataset's position in the run.
    pub dataset: usize,
    /// The main error's metric key.
    pub metric: String,
    /// Each model's clean error (shown units: rates in percent), where a clean condition ran.
    pub clean: Vec<Option<f64>>,
    /// Each model's error at each level.
    pub errors: Vec<Vec<Option<f64>>>,
    /// CE, rCE, RR and AUVC of each model.
    pub ce: Vec<Option<f64>>,
    /// Relative corruption error.
    pub rce: Vec<Option<f64>>,
    /// Relative robustness.
    pub rr: Vec<Option<f64>>,
    /// Area under the visibility curve (the physical scale only).
    pub auvc: Vec<Option<f64>>,
}

/// One `[[severity]]` scale's scores.
#[derive(Clone, Debug, PartialEq)]
pub struct GroupScores {
    /// The scale's name (its conditions are `NAME-sK`).
    pub name: String,
    /// Its scheme.
    pub scheme: Scheme,
    /// The level values, in level order.
    pub levels: Vec<f64>,
    /// The datasets it ran on.
    pub datasets: Vec<DatasetScores>,
    /// Each model's mCE, mrCE and mRR over those datasets.
    pub means: Vec<[Option<f64>; 3]>,
}

/// Every scale's scores and the reference they are relative to.
#[derive(Clone, Debug, PartialEq)]
pub struct Scores {
    /// The reference model's label (its CE is 1).
    pub reference: String,
    /// The scales, in config order.
    pub groups: Vec<GroupScores>,
}

/// The protocol's main error: what its devkit ranks by (KITTI 2015's D1-all, KITTI 2012's
/// Out-Noc at 3 px, Middlebury's bad 2.0 non-occluded, ETH3D's bad 1.0), else the dataset's
/// first table metric.
pub fn main_metric(protocol: &str, metrics: &[String], reported: &dyn Fn(&str) -> bool) -> String {
    let want = match protocol {
        p if p.starts_with("kitti2012") => Some("bad3_noc"),
        p if p.starts_with("kitti") || p == "drivingstereo" => Some("d1"),
        p if p.starts_with("middlebury") => Some("bad2_nonocc"),
        p if p.starts_with("eth3d") => Some("bad1"),
        _ => None,
    };
    match want {
        Some(k) if reported(k) => k.to_string(),
        _ => metrics.first().cloned().unwrap_or_else(|| "epe".into()),
    }
}

/// A cell's value of `key` in the tables' units (rates in percent).
fn error(r: &Results, (di, ci, mi): (usize, usize, usize), key: &str) -> Option<f64> {
    match r.cells.get(&(di, ci, mi)) {
        Some(Cell::Scored(e)) => e
            .get(key)
            .filter(|v| v.is_finite())
            .map(|v| v * e.info(key).scale()),
        _ => None,
    }
}

/// The scores of every severity scale of `r` against the model labelled `reference` (a seed
/// group's name means its first seed); None without scales or without that model.
pub fn compute(r: &Results, reference: &str) -> Option<Scores> {
    let ref_mi = r
        .models
        .iter()
        .position(|m| m.label == reference || m.group.as_deref() == Some(reference))?;
    let mut names: Vec<String> = Vec::new();
    for c in &r.conditions {
        if let Some(l) = &c.severity
            && !names.contains(&l.group)
        {
            names.push(l.group.clone());
        }
    }
    let n_models = r.models.len();
    let groups: Vec<GroupScores> = names
        .into_iter()
        .map(|name| {
            let mut conds: Vec<(usize, &crate::severity::Level)> = r
                .conditions
                .iter()
                .enumerate()
                .filter_map(|(ci, c)| c.severity.as_ref().map(|l| (ci, l)))
                .filter(|(_, l)| l.group == name)
                .collect();
            conds.sort_by_key(|(_, l)| l.level);
            let scheme = conds[0].1.scheme;
            let levels: Vec<f64> = conds.iter().map(|(_, l)| l.value).collect();
            let datasets: Vec<DatasetScores> = r
                .datasets
                .iter()
                .enumerate()
                .filter(|(_, d)| {
                    conds.iter().all(|(ci, _)| {
                        r.fogged
                            .contains_key(&(d.name.clone(), r.conditions[*ci].name.clone()))
                    })
                })
                .map(|(di, d)| {
                    let reported = |k: &str| {
                        r.cells.iter().any(|((cd, _, _), c)| {
                            *cd == di && matches!(c, Cell::Scored(e) if e.get(k).is_some())
                        })
                    };
                    let metric = main_metric(&d.protocol, &d.metrics, &reported);
                    let clean_ci = r.conditions.iter().position(|c| {
                        c.is_clean() && r.fogged.contains_key(&(d.name.clone(), c.name.clone()))
                    });
                    let clean: Vec<Option<f64>> = (0..n_models)
                        .map(|mi| clean_ci.and_then(|ci| error(r, (di, ci, mi), &metric)))
                        .collect();
                    let errors: Vec<Vec<Option<f64>>> = (0..n_models)
                        .map(|mi| {
                            conds
                                .iter()
                                .map(|(ci, _)| error(r, (di, *ci, mi), &metric))
                                .collect()
                        })
                        .collect();
                    let full =
                        |mi: usize| -> Option<Vec<f64>> { errors[mi].iter().copied().collect() };
                    let reference = full(ref_mi);
                    let per = |f: &dyn Fn(usize) -> Option<f64>| (0..n_models).map(f).collect();
                    DatasetScores {
                        dataset: di,
                        ce: per(&|mi| rb::corruption_error(&full(mi)?, reference.as_ref()?)),
                        rce: per(&|mi| {
                            rb::relative_corruption_error(
                                &full(mi)?,
                                clean[mi]?,
                                reference.as_ref()?,
                                clean[ref_mi]?,
                            )
                        }),
                        rr: per(&|mi| rb::relative_robustness(clean[mi]?, &full(mi)?)),
                        auvc: per(&|mi| {
                            (scheme == Scheme::Visibility)
                                .then(|| rb::area_under_visibility(&levels, &full(mi)?))
                                .flatten()
                        }),
                        metric,
                        clean,
                        errors,
                    }
                })
                .collect();
            let means = (0..n_models)
                .map(|mi| {
                    let of = |f: &dyn Fn(&DatasetScores) -> Option<f64>| {
                        let v: Vec<Option<f64>> = datasets.iter().map(f).collect();
                        rb::mean_of(&v)
                    };
                    [of(&|d| d.ce[mi]), of(&|d| d.rce[mi]), of(&|d| d.rr[mi])]
                })
                .collect();
            GroupScores {
                name,
                scheme,
                levels,
                datasets,
                means,
            }
        })
        .collect();
    (!groups.is_empty()).then(|| Scores {
        reference: reference.to_string(),
        groups,
    })
}

/// A level's column heading: `V 50 m`, `T 0.25`, `ImageNet-C 3`.
pub fn level_label(scheme: Scheme, v: f64) -> String {
    match scheme {
        Scheme::Visibility => format!("V {v} m"),
        Scheme::Transmission => format!("T {v}"),
        Scheme::ImagenetC => format!("ImageNet-C {v}"),
    }
}

fn scheme_words(s: Scheme) -> &'static str {
    match s {
        Scheme::Visibility => "physical: visibility in metres",
        Scheme::Transmission => "scene-normalised: median transmission over valid GT pixels",
        Scheme::ImagenetC => "ImageNet-C fog, depth-agnostic",
    }
}

fn head(key: &str) -> String {
    score_info(key).map_or_else(
        || key.to_string(),
        |s| match s.better {
            metrics::Better::Lower => format!("{} ↓", s.name),
            metrics::Better::Higher => format!("{} ↑", s.name),
        },
    )
}

fn num(v: Option<f64>, decimals: usize) -> String {
    v.map_or_else(|| "–".into(), |v| format!("{v:.decimals$}"))
}

/// The columns of a dataset's table after the errors.
fn score_keys(scheme: Scheme) -> Vec<&'static str> {
    let mut k = vec!["ce", "rce", "rr"];
    if scheme == Scheme::Visibility {
        k.push("auvc");
    }
    k
}

/// One table as a header and rows of cells, rendered as Markdown or LaTeX.
struct Grid {
    title: String,
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

fn grids(r: &Results, s: &Scores) -> Vec<(String, Vec<Grid>)> {
    let mut out = Vec::new();
    for g in &s.groups {
        let mut tables = Vec::new();
        let mut header: Vec<String> = vec!["Method".into(), head("mce"), head("mrce"), head("mrr")];
        header.extend(
            g.datasets
                .iter()
                .map(|d| format!("{} {}", r.datasets[d.dataset].name, head("ce"))),
        );
        let rows = r
            .models
            .iter()
            .enumerate()
            .map(|(mi, m)| {
                let mut row = vec![m.label.clone()];
                row.extend(g.means[mi].iter().map(|v| num(*v, 3)));
                row.extend(g.datasets.iter().map(|d| num(d.ce[mi], 3)));
                row
            })
            .collect();
        tables.push(Grid {
            title: format!("{}: means over the datasets", g.name),
            header,
            rows,
        });
        for d in &g.datasets {
            let info = metrics::MetricInfo::lookup(&d.metric)
                .unwrap_or_else(|| metrics::MetricInfo::undeclared(&d.metric));
            let dec = info.decimals();
            let mut header = vec!["Method".to_string(), "clean".to_string()];
            header.extend(g.levels.iter().map(|v| level_label(g.scheme, *v)));
            header.extend(score_keys(g.scheme).iter().map(|k| head(k)));
            let rows = r
                .models
                .iter()
                .enumerate()
                .map(|(mi, m)| {
                    let mut row = vec![m.label.clone(), num(d.clean[mi], dec)];
                    row.extend(d.errors[mi].iter().map(|v| num(*v, dec)));
                    for k in score_keys(g.scheme) {
                        let v = match k {
                            "ce" => d.ce[mi],
                            "rce" => d.rce[mi],
                            "rr" => d.rr[mi],
                            _ => d.auvc[mi],
                        };
                        row.push(num(v, if k == "auvc" { dec } else { 3 }));
                    }
                    row
                })
                .collect();
            tables.push(Grid {
                title: format!(
                    "{} on {}: {} {}",
                    g.name,
                    r.datasets[d.dataset].name,
                    info.label(),
                    info.arrow()
                ),
                header,
                rows,
            });
        }
        let levels: Vec<String> = g.levels.iter().map(|v| format!("{v}")).collect();
        out.push((
            format!(
                "{} ({}; levels {})",
                g.name,
                scheme_words(g.scheme),
                levels.join(", ")
            ),
            tables,
        ));
    }
    out
}

/// `scores.md`, the section report.md includes.
pub fn markdown(r: &Results, s: &Scores) -> String {
    let mut out = format!(
        "## Fog robustness scores\n\nPer severity scale and dataset, the protocol's main error at \
         each level; CE = Σ E_model / Σ E_reference over the levels with {} as the reference \
         (its CE is 1); rCE the same over the rise from clean; RR = clean error / mean foggy \
         error; AUVC the error's mean over ln visibility (docs/metrics.md).\n\n",
        s.reference
    );
    for (title, tables) in grids(r, s) {
        let _ = writeln!(out, "### {title}\n");
        for t in tables {
            let _ = writeln!(out, "#### {}\n", t.title);
            let _ = writeln!(out, "| {} |", t.header.join(" | "));
            let _ = writeln!(out, "|---|{}", "---:|".repeat(t.header.len() - 1));
            for row in &t.rows {
                let cells: Vec<String> = row.iter().map(|c| c.replace('|', "/")).collect();
                let _ = writeln!(out, "| {} |", cells.join(" | "));
            }
            out.push('\n');
        }
    }
    out
}

/// `scores.tex`: the same tables as LaTeX `tabular`s.
pub fn latex(r: &Results, s: &Scores) -> String {
    let mut out = format!(
        "% {} — fog robustness scores, reference {}, generated by fogbench bench\n",
        r.title, s.reference
    );
    let esc = crate::tables::tex_escape;
    for (title, tables) in grids(r, s) {
        let _ = writeln!(out, "\n% {title}");
        for t in tables {
            let _ = writeln!(out, "% {}", t.title);
            let _ = writeln!(
                out,
                "\\begin{{tabular}}{{l|{}}}\n\\hline",
                "c".repeat(t.header.len() - 1)
            );
            let h: Vec<String> = t.header.iter().map(|c| esc(c)).collect();
            let _ = writeln!(out, "{} \\\\\n\\hline", h.join(" & "));
            for row in &t.rows {
                let cells: Vec<String> = row.iter().map(|c| esc(c).replace('–', "--")).collect();
                let _ = writeln!(out, "{} \\\\", cells.join(" & "));
            }
            out.push_str("\\hline\n\\end{tabular}\n");
        }
    }
    out
}

fn full(v: Option<f64>) -> String {
    v.map_or_else(String::new, |v| format!("{v}"))
}

/// `scores.csv`: `scale,scheme,dataset,metric,method,score,level,value`, full precision; `score`
/// is `error` (one line per level, `level` = 1…, or `clean`), `ce`, `rce`, `rr`, `auvc`, and
/// with an empty dataset `mce`, `mrce`, `mrr`.
pub fn csv(r: &Results, s: &Scores) -> String {
    let mut out = String::from("scale,scheme,dataset,metric,method,score,level,value\n");
    for g in &s.groups {
        let line = |out: &mut String,
                    ds: &str,
                    metric: &str,
                    mi: usize,
                    score: &str,
                    level: &str,
                    v: Option<f64>| {
            let f = [
                g.name.clone(),
                g.scheme.name().to_string(),
                ds.to_string(),
                metric.to_string(),
                r.models[mi].label.clone(),
                score.to_string(),
                level.to_string(),
                full(v),
            ];
            out.push_str(&stereo_io::csv::line(&f));
        };
        for d in &g.datasets {
            let ds = &r.datasets[d.dataset].name;
            for mi in 0..r.models.len() {
                line(&mut out, ds, &d.metric, mi, "error", "clean", d.clean[mi]);
                for (k, v) in d.errors[mi].iter().enumerate() {
                    line(
                        &mut out,
                        ds,
                        &d.metric,
                        mi,
                        "error",
                        &(k + 1).to_string(),
                        *v,
                    );
                }
                for (key, v) in [
                    ("ce", d.ce[mi]),
                    ("rce", d.rce[mi]),
                    ("rr", d.rr[mi]),
                    ("auvc", d.auvc[mi]),
                ] {
                    if key != "auvc" || g.scheme == Scheme::Visibility {
                        line(&mut out, ds, &d.metric, mi, key, "", v);
                    }
                }
            }
        }
        for mi in 0..r.models.len() {
            for (key, v) in ["mce", "mrce", "mrr"].iter().zip(g.means[mi]) {
                line(&mut out, "", "", mi, key, "", v);
            }
        }
    }
    out
}

/// A hand-made run the scores' and the leaderboard's tests share.
#[cfg(test)]
pub(crate) mod tests_support {
    use super::*;
    use crate::prepare::Condition;
    use crate::run::{DatasetInfo, ModelInfo};
    use crate::severity::Level;
    use std::collections::BTreeMap;

    fn d1_report(v: f64) -> metrics::EvalReport {
        metrics::EvalReport {
            protocol: "kitti2015".into(),
            summary: vec![("epe".into(), 1.0), ("d1".into(), v)],
            per_sample: Vec::new(),
            missing: Vec::new(),
            valid_pixels: 1,
            info: ["epe", "d1"]
                .iter()
                .map(|k| metrics::MetricInfo::lookup(k).unwrap())
                .collect(),
        }
    }

    fn model(label: &str) -> ModelInfo {
        ModelInfo {
            label: label.into(),
            group: None,
            spec: label.to_lowercase(),
            identity: String::new(),
            build_error: None,
            seconds: Vec::new(),
            cached: 0,
            train_seconds: None,
        }
    }

    /// One KITTI 2015 dataset, clean and two visibility levels; D1 (fractions):
    /// SGM 0.10 | 0.20, 0.40 and Net 0.05 | 0.10, 0.30.
    pub(crate) fn results() -> Results {
        let cond = |name: &str, level: Option<(usize, f64)>| Condition {
            name: name.into(),
            fog: level.map(|(_, v)| fogsynth::FogSpec::visibility(v)),
            sweep: level.map(|(_, v)| ("vis".to_string(), v)),
            severity: level.map(|(k, v)| Level {
                group: "vis".into(),
                scheme: Scheme::Visibility,
                level: k,
                value: v,
            }),
            datasets: None,
        };
        let conditions = vec![
            cond("clean", None),
            cond("vis-s1", Some((1, 100.0))),
            cond("vis-s2", Some((2, 10.0))),
        ];
        let mut cells = BTreeMap::new();
        for (mi, vals) in [[0.10, 0.20, 0.40], [0.05, 0.10, 0.30]].iter().enumerate() {
            for (ci, v) in vals.iter().enumerate() {
                cells.insert((0, ci, mi), Cell::Scored(d1_report(*v)));
            }
        }
        let fogged = conditions
            .iter()
            .map(|c| (("k".to_string(), c.name.clone()), Default::default()))
            .collect();
        Results {
            title: "t".into(),
            config_hash: String::new(),
            seed: 0,
            datasets: vec![DatasetInfo {
                name: "k".into(),
                protocol: "kitti2015".into(),
                metrics: vec!["epe".into(), "d1".into()],
                source: String::new(),
                ids: vec!["a".into()],
                max_disp: None,
                visibility: None,
            }],
            conditions,
            models: vec![model("SGM"), model("Net")],
            cells,
            failures: BTreeMap::new(),
            preds: BTreeMap::new(),
            fogged,
            timings: Vec::new(),
            data: Vec::new(),
            quality: BTreeMap::new(),
            fog_estimates: BTreeMap::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::tests_support::results;
    use super::*;

    #[test]
    fn scores_of_a_hand_made_run() {
        let r = results();
        let s = compute(&r, "SGM").unwrap();
        let g = &s.groups[0];
        let d = &g.datasets[0];
        // The main error of KITTI 2015 is D1, in percent.
        assert_eq!(d.metric, "d1");
        assert_eq!(d.errors[1], vec![Some(10.0), Some(30.0)]);
        // CE: (10 + 30) / (20 + 40); the reference's is exactly 1.
        assert_eq!(d.ce[0], Some(1.0));
        assert!((d.ce[1].unwrap() - 40.0 / 60.0).abs() < 1e-12);
        // rCE: (40 − 2·5) / (60 − 2·10) = 0.75; RR: 5 / 20 and 10 / 30.
        assert!((d.rce[1].unwrap() - 0.75).abs() < 1e-12);
        assert!((d.rr[1].unwrap() - 0.25).abs() < 1e-12);
        assert!((d.rr[0].unwrap() - 1.0 / 3.0).abs() < 1e-12);
        // AUVC of two points is their mean: (10 + 30) / 2.
        assert!((d.auvc[1].unwrap() - 20.0).abs() < 1e-12);
        assert!((g.means[1][0].unwrap() - 40.0 / 60.0).abs() < 1e-12);
        let csv = csv(&r, &s);
        assert!(
            csv.contains("vis,visibility,k,d1,Net,error,2,30\n"),
            "{csv}"
        );
        assert!(csv.contains("vis,visibility,,,SGM,mce,,1\n"), "{csv}");
        let md = markdown(&r, &s);
        assert!(
            md.contains("| Net | 0.667 | 0.750 | 0.250 | 0.667 |"),
            "{md}"
        );
        assert!(latex(&r, &s).contains("Net & 5.00 & 10.00 & 30.00 & 0.667"));
        // An unknown reference gives no scores rather than CEs against nothing.
        assert!(compute(&r, "nope").is_none());
    }
}
