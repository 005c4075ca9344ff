//! The tables in the paper's shapes: methods × (clean | foggy) × metrics per dataset, the
//! ablation rows (seed groups as mean ± std), the depth metrics, the visibility sweeps and the
//! real-visibility tables; rendered as markdown and LaTeX here and as CSV in `table_csv`. Only
//! numbers go in (no timings), so the same inputs give the same bytes.

use crate::run::{Cell, Results};
use std::fmt::Write;

/// A column source: (dataset, condition) positions.
pub type Col = (usize, usize);

/// One table: a heading, column groups (condition → metric keys) and rows of models.
pub struct Table {
    pub(crate) kind: &'static str,
    pub(crate) title: String,
    /// Position of its dataset in the run (for a real-visibility table, the dataset with the
    /// lowest recorded visibility).
    pub dataset: usize,
    /// Column groups: (dataset, condition) → metric keys. Most tables hold one dataset; the
    /// real-visibility table one dataset per recorded visibility.
    pub groups: Vec<(Col, Vec<String>)>,
    pub(crate) rows: Vec<Row>,
}

/// A table row: one model, or the training seeds of one config entry, shown as their mean ±
/// sample standard deviation.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    pub(crate) label: String,
    pub(crate) members: Vec<usize>,
}

impl Row {
    fn one(r: &Results, mi: usize) -> Row {
        Row {
            label: r.models[mi].label.clone(),
            members: vec![mi],
        }
    }
}

/// What a row holds in one column.
pub(crate) enum Stat {
    Missing,
    Failed(String),
    /// The value, or the mean, its standard deviation and count over the seeds.
    Value(f64, Option<(f64, usize)>),
}

pub(crate) fn stat(r: &Results, col: Col, row: &Row, key: &str) -> Stat {
    let mut vals = Vec::new();
    for &mi in &row.members {
        match r.cells.get(&(col.0, col.1, mi)) {
            Some(Cell::Scored(e)) => match e.get(key).filter(|v| v.is_finite()) {
                Some(v) => vals.push(v),
                None => return Stat::Missing,
            },
            Some(Cell::Failed(why)) => return Stat::Failed(why.clone()),
            None => return Stat::Missing,
        }
    }
    match vals.len() {
        0 => Stat::Missing,
        1 if row.members.len() == 1 => Stat::Value(vals[0], None),
        n => {
            let mean = vals.iter().sum::<f64>() / n as f64;
            let var = if n > 1 {
                vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64
            } else {
                0.0
            };
            Stat::Value(mean, Some((var.sqrt(), n)))
        }
    }
}

/// What `key` means (label, unit, direction), as the protocols that report it declare it; a key
/// none declares is shown under its own name, unitless, lower better.
fn info(key: &str) -> metrics::MetricInfo {
    metrics::MetricInfo::lookup(key).unwrap_or_else(|| metrics::MetricInfo::undeclared(key))
}

fn higher_is_better(key: &str) -> bool {
    info(key).higher_is_better()
}

/// Column label: `EPE`, `P1 (%)`, `δ3 (%)`, `EPE noc`, …
pub fn metric_label(key: &str) -> String {
    info(key).label()
}

/// A value as the tables print it: rates in percent with 2 decimals, the rest with 3.
pub fn value(r: &metrics::EvalReport, key: &str) -> Option<(f64, String)> {
    let v = r.get(key)?;
    if !v.is_finite() {
        return None;
    }
    let i = r.info(key);
    let shown = v * i.scale();
    Some((shown, format!("{shown:.*}", i.decimals())))
}

/// Every table of a run, in a fixed order.
pub fn tables(r: &Results, ablation: &[String]) -> Vec<Table> {
    let mut out = Vec::new();
    let all_rows: Vec<Row> = (0..r.models.len()).map(|mi| Row::one(r, mi)).collect();
    // An ablation name is a model, or a config entry trained with several seeds.
    let abl_rows: Vec<Row> = ablation
        .iter()
        .filter_map(|a| {
            let members: Vec<usize> = (0..r.models.len())
                .filter(|&mi| {
                    let m = &r.models[mi];
                    m.group.as_ref().map_or(&m.label == a, |g| g == a)
                })
                .collect();
            (!members.is_empty()).then(|| Row {
                label: a.clone(),
                members,
            })
        })
        .collect();
    for (di, d) in r.datasets.iter().enumerate() {
        let plain: Vec<usize> = r
            .conditions
            .iter()
            .enumerate()
            .filter(|(_, c)| {
                // Severity levels have their own tables (`scores`).
                c.sweep.is_none()
                    && c.severity.is_none()
                    && r.fogged.contains_key(&(d.name.clone(), c.name.clone()))
            })
            .map(|(ci, _)| ci)
            .collect();
        let groups = |keys: &[String]| plain.iter().map(|&ci| ((di, ci), keys.to_vec())).collect();
        if !plain.is_empty() {
            out.push(Table {
                kind: "main",
                title: format!(
                    "{} ({}, {} sample{})",
                    d.name,
                    d.protocol,
                    d.ids.len(),
                    if d.ids.len() == 1 { "" } else { "s" }
                ),
                dataset: di,
                groups: groups(&d.metrics),
                rows: all_rows.clone(),
            });
            if !abl_rows.is_empty() {
                out.push(Table {
                    kind: "ablation",
                    title: format!("Ablation on {}", d.name),
                    dataset: di,
                    groups: groups(&d.metrics),
                    rows: abl_rows.clone(),
                });
            }
            let depth: Vec<String> = ["rmse", "mae", "srd", "ard", "silog", "delta3"]
                .iter()
                .map(std::string::ToString::to_string)
                .filter(|k| {
                    r.cells.iter().any(|((cd, _, _), c)| {
                        *cd == di
                            && matches!(c, Cell::Scored(e) if e.get(k).is_some_and(f64::is_finite))
                    })
                })
                .collect();
            if !depth.is_empty() && depth != d.metrics {
                out.push(Table {
                    kind: "depth",
                    title: format!("Depth metrics on {}", d.name),
                    dataset: di,
                    groups: groups(&depth),
                    rows: all_rows.clone(),
                });
            }
        }
        let sweep: Vec<usize> = r
            .conditions
            .iter()
            .enumerate()
            .filter(|(_, c)| {
                c.sweep.is_some() && r.fogged.contains_key(&(d.name.clone(), c.name.clone()))
            })
            .map(|(ci, _)| ci)
            .collect();
        // One table per headline metric: a method can win on EPE and lose on bad-3.
        let keys = if d.metrics.is_empty() {
            vec!["epe".to_string()]
        } else {
            d.metrics.clone()
        };
        for key in keys.iter().filter(|_| !sweep.is_empty()) {
            out.push(Table {
                kind: "sweep",
                title: format!("{} of {} against visibility", metric_label(key), d.name),
                dataset: di,
                groups: sweep
                    .iter()
                    .map(|&ci| ((di, ci), vec![key.clone()]))
                    .collect(),
                rows: all_rows.clone(),
            });
        }
    }
    out.extend(real_visibility(r, &all_rows));
    out
}

/// Datasets recorded in real fog at known visibilities (clear ones last), one column each under
/// the first clean condition, one table per headline metric.
fn real_visibility(r: &Results, rows: &[Row]) -> Vec<Table> {
    let mut real: Vec<usize> = (0..r.datasets.len())
        .filter(|&di| r.datasets[di].visibility.is_some())
        .collect();
    let vis = |di: usize| r.datasets[di].visibility.unwrap_or(f64::INFINITY);
    real.sort_by(|&a, &b| vis(a).total_cmp(&vis(b)).then(a.cmp(&b)));
    let (Some(&first), Some(ci)) = (
        real.first(),
        r.conditions
            .iter()
            .position(super::prepare::Condition::is_clean),
    ) else {
        return vec![];
    };
    if real.len() < 2 {
        return vec![];
    }
    r.datasets[first]
        .metrics
        .iter()
        .map(|key| Table {
            kind: "real-visibility",
            title: format!("{} against real visibility", metric_label(key)),
            dataset: first,
            groups: real
                .iter()
                .map(|&di| ((di, ci), vec![key.clone()]))
                .collect(),
            rows: rows.to_vec(),
        })
        .collect()
}

/// Cell text and, for the best-in-column mark, its value (a seed group's mean).
fn cell_text(r: &Results, col: Col, row: &Row, key: &str) -> (String, Option<f64>) {
    let Some(e) = row
        .members
        .iter()
        .find_map(|&mi| match r.cells.get(&(col.0, col.1, mi)) {
            Some(Cell::Scored(e)) => Some(e),
            _ => None,
        })
    else {
        return match stat(r, col, row, key) {
            Stat::Failed(_) => ("failed".into(), None),
            _ => ("".into(), None),
        };
    };
    match stat(r, col, row, key) {
        // The mark compares shown values, so a single row and a seed group's mean agree in unit.
        Stat::Value(v, None) => (
            value(e, key).map(|x| x.1).unwrap_or_default(),
            Some(v * e.info(key).scale()),
        ),
        Stat::Value(v, Some((sd, _))) => {
            let i = e.info(key);
            let (k, d) = (i.scale(), i.decimals());
            (format!("{:.d$} ± {:.d$}", v * k, sd * k), Some(v * k))
        }
        Stat::Failed(_) => ("failed".into(), None),
        Stat::Missing => ("–".into(), None),
    }
}

fn best(r: &Results, t: &Table, col: Col, key: &str) -> Option<f64> {
    let vals = t
        .rows
        .iter()
        .filter_map(|row| cell_text(r, col, row, key).1);
    if higher_is_better(key) {
        vals.fold(None, |a: Option<f64>, v| Some(a.map_or(v, |a| a.max(v))))
    } else {
        vals.fold(None, |a: Option<f64>, v| Some(a.map_or(v, |a| a.min(v))))
    }
}

/// A column group's heading: the condition, a synthetic sweep's visibility, or in the
/// real-visibility table the dataset's recorded one.
fn group_label(r: &Results, t: &Table, (di, ci): Col) -> String {
    if t.kind == "real-visibility" {
        return match r.datasets[di].visibility {
            Some(v) if v.is_infinite() => "clear".into(),
            Some(v) => format!("V = {v} m"),
            None => r.datasets[di].name.clone(),
        };
    }
    match &r.conditions[ci].sweep {
        Some((_, v)) => format!("V = {v} m"),
        None => r.conditions[ci].name.clone(),
    }
}

/// Tables whose columns are visibilities of one metric (headed by the visibility alone).
fn is_sweep(t: &Table) -> bool {
    matches!(t.kind, "sweep" | "real-visibility")
}

pub(crate) fn columns(t: &Table) -> Vec<(Col, String)> {
    t.groups
        .iter()
        .flat_map(|(col, keys)| keys.iter().map(move |k| (*col, k.clone())))
        .collect()
}

pub(crate) fn markdown(r: &Results, tables: &[Table]) -> String {
    let mut s = format!("# {}\n\n", r.title);
    for t in tables {
        let cols = columns(t);
        let _ = writeln!(s, "## {}\n", t.title);
        let mut header = vec!["Method".to_string()];
        header.extend(cols.iter().map(|(ci, k)| {
            let arrow = info(k).arrow();
            if is_sweep(t) {
                group_label(r, t, *ci)
            } else {
                format!("{} {} {arrow}", group_label(r, t, *ci), metric_label(k))
            }
        }));
        let _ = writeln!(s, "| {} |", header.join(" | "));
        let _ = writeln!(
            s,
            "|---|{}",
            cols.iter().map(|_| "---:|").collect::<String>()
        );
        let bests: Vec<Option<f64>> = cols.iter().map(|(ci, k)| best(r, t, *ci, k)).collect();
        for rw in &t.rows {
            let mut row = vec![rw.label.clone()];
            for ((ci, k), b) in cols.iter().zip(&bests) {
                let (txt, v) = cell_text(r, *ci, rw, k);
                let bold = t.rows.len() > 1 && v.is_some() && v == *b;
                row.push(if bold { format!("**{txt}**") } else { txt });
            }
            let _ = writeln!(s, "| {} |", row.join(" | "));
        }
        s.push('\n');
    }
    let failures = failure_lines(r);
    if !failures.is_empty() {
        s.push_str("## Failed\n\n");
        for f in failures {
            let _ = writeln!(s, "- {f}");
        }
        s.push('\n');
    }
    s
}

/// "model on dataset / condition: reason" for every failed cell, and its failed samples.
pub fn failure_lines(r: &Results) -> Vec<String> {
    let mut out = Vec::new();
    for ((di, ci, mi), c) in &r.cells {
        if let Cell::Failed(reason) = c {
            let mut line = format!(
                "{} on {} / {}: {reason}",
                r.models[*mi].label, r.datasets[*di].name, r.conditions[*ci].name
            );
            if let Some(f) = r.failures.get(&(*di, *ci, *mi)) {
                let ids: Vec<&str> = f.iter().map(|(id, _)| id.as_str()).collect();
                let _ = write!(line, " (samples: {})", ids.join(", "));
            }
            out.push(line);
        }
    }
    out
}

pub(crate) fn tex_escape(s: &str) -> String {
    s.replace('\\', "\\textbackslash{}")
        .replace('_', "\\_")
        .replace('%', "\\%")
        .replace('&', "\\&")
        .replace('#', "\\#")
        .replace('δ', "$\\delta$")
        .replace('↓', "$\\downarrow$")
        .replace('↑', "$\\uparrow$")
}

pub(crate) fn latex(r: &Results, tables: &[Table]) -> String {
    let mut s = format!("% {} — generated by fogbench bench\n", r.title);
    for t in tables {
        let cols = columns(t);
        let _ = writeln!(s, "\n% {}", t.title);
        let _ = writeln!(s, "\\begin{{tabular}}{{l|{}}}", {
            t.groups
                .iter()
                .map(|(_, k)| "c".repeat(k.len()))
                .collect::<Vec<_>>()
                .join("|")
        });
        s.push_str("\\hline\n");
        if !is_sweep(t) {
            let mut top = vec!["".to_string()];
            for (ci, keys) in &t.groups {
                top.push(format!(
                    "\\multicolumn{{{}}}{{c}}{{{}}}",
                    keys.len(),
                    tex_escape(&group_label(r, t, *ci))
                ));
            }
            let _ = writeln!(s, "{} \\\\", top.join(" & "));
        }
        let mut header = vec!["Method".to_string()];
        header.extend(cols.iter().map(|(ci, k)| {
            if is_sweep(t) {
                tex_escape(&group_label(r, t, *ci))
            } else {
                let arrow = info(k).arrow();
                tex_escape(&format!("{}{arrow}", metric_label(k)))
            }
        }));
        let _ = writeln!(s, "{} \\\\\n\\hline", header.join(" & "));
        let bests: Vec<Option<f64>> = cols.iter().map(|(ci, k)| best(r, t, *ci, k)).collect();
        for rw in &t.rows {
            let mut row = vec![tex_escape(&rw.label)];
            for ((ci, k), b) in cols.iter().zip(&bests) {
                let (txt, v) = cell_text(r, *ci, rw, k);
                let bold = t.rows.len() > 1 && v.is_some() && v == *b;
                row.push(if bold {
                    format!("\\textbf{{{txt}}}")
                } else {
                    tex_escape(&txt)
                });
            }
            let _ = writeln!(s, "{} \\\\", row.join(" & "));
        }
        s.push_str("\\hline\n\\end{tabular}\n");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report(summary: &[(&str, f64)], percent: &[&str]) -> metrics::EvalReport {
        metrics::EvalReport {
            protocol: "x".into(),
            summary: summary.iter().map(|(k, v)| (k.to_string(), *v)).collect(),
            per_sample: Vec::new(),
            missing: Vec::new(),
            valid_pixels: 1,
            info: summary
                .iter()
                .map(|(k, _)| metrics::MetricInfo {
                    stored_percent: percent.contains(k),
                    ..info(k)
                })
                .collect(),
        }
    }

    #[test]
    fn rates_print_in_percent_once() {
        // A fraction is scaled, a key the protocol already reports ×100 is not.
        let r = report(&[("bad3", 0.12345), ("p1", 7.5), ("epe", 1.23456)], &["p1"]);
        assert_eq!(value(&r, "bad3").unwrap().1, "12.35");
        assert_eq!(value(&r, "p1").unwrap().1, "7.50");
        assert_eq!(value(&r, "epe").unwrap().1, "1.235");
        assert!(value(&r, "d1").is_none());
        let r = report(&[("epe", f64::NAN)], &[]);
        assert!(value(&r, "epe").is_none());
    }

    #[test]
    fn labels_say_the_unit_and_the_subset() {
        assert_eq!(metric_label("epe"), "EPE");
        assert_eq!(metric_label("p1"), "P1 (%)");
        assert_eq!(metric_label("bad3_noc"), "bad3 noc (%)");
        assert_eq!(metric_label("epe_noc"), "EPE noc");
        assert_eq!(metric_label("delta3"), "δ3 (%)");
        assert!(higher_is_better("delta1") && !higher_is_better("rmse"));
    }
}
