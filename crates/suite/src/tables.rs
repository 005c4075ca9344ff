//! The tables in the paper's shapes: methods × (clean | foggy) × metrics per dataset, the
//! ablation rows, the depth metrics and the visibility sweep; rendered as markdown, LaTeX and a
//! long-format CSV. Only numbers go in (no timings), so the same inputs give the same bytes.

use crate::run::{Cell, Results};
use std::fmt::Write;

/// A column source: (dataset, condition) positions.
pub type Col = (usize, usize);

/// One table: a heading, column groups (condition → metric keys) and rows of models.
pub struct Table {
    pub kind: &'static str,
    pub title: String,
    pub dataset: usize,
    /// Column groups: (dataset, condition) → metric keys. Most tables hold one dataset; the
    /// real-visibility table one dataset per recorded visibility.
    pub groups: Vec<(Col, Vec<String>)>,
    pub rows: Vec<Row>,
}

/// A table row: one model, or the training seeds of one config entry, shown as their mean ±
/// sample standard deviation.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    pub label: String,
    pub members: Vec<usize>,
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
enum Stat {
    Missing,
    Failed(String),
    /// The value, or the mean, its standard deviation and count over the seeds.
    Value(f64, Option<(f64, usize)>),
}

fn stat(r: &Results, col: Col, row: &Row, key: &str) -> Stat {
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

fn higher_is_better(key: &str) -> bool {
    key.starts_with("delta") || key.starts_with("density")
}

fn is_rate(key: &str) -> bool {
    ["bad", "d1", "p1", "density"]
        .iter()
        .any(|p| key.starts_with(p))
}

/// Column label: `EPE`, `P1 (%)`, `δ3 (%)`, `EPE noc`, …
pub fn metric_label(key: &str) -> String {
    let upper = [
        "epe", "rmse", "mae", "srd", "ard", "silog", "d1", "p1", "rms",
    ];
    let (head, tail) = key.split_once('_').unwrap_or((key, ""));
    let mut s = if let Some(n) = head.strip_prefix("delta") {
        format!("δ{n}")
    } else if upper.contains(&head) {
        head.to_uppercase()
    } else {
        head.to_string()
    };
    if !tail.is_empty() {
        s.push(' ');
        s.push_str(&tail.replace('_', " "));
    }
    if is_rate(key) || key.starts_with("delta") {
        s.push_str(" (%)");
    }
    s
}

/// The factor from a report's value to the shown one: rates in percent unless already.
fn scale(r: &metrics::EvalReport, key: &str) -> f64 {
    let rate = is_rate(key) || key.starts_with("delta");
    if rate && !r.percent_keys.iter().any(|k| k == key) {
        100.0
    } else {
        1.0
    }
}

/// Rates with 2 decimals, the rest with 3.
fn decimals(key: &str) -> usize {
    if is_rate(key) || key.starts_with("delta") {
        2
    } else {
        3
    }
}

/// A value as the tables print it: rates in percent with 2 decimals, the rest with 3.
pub fn value(r: &metrics::EvalReport, key: &str) -> Option<(f64, String)> {
    let v = r.get(key)?;
    if !v.is_finite() {
        return None;
    }
    let shown = v * scale(r, key);
    Some((shown, format!("{shown:.*}", decimals(key))))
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
                c.sweep.is_none() && r.fogged.contains_key(&(d.name.clone(), c.name.clone()))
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
                .map(|s| s.to_string())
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
    let (Some(&first), Some(ci)) = (real.first(), r.conditions.iter().position(|c| c.is_clean()))
    else {
        return vec![];
    };
    if real.len() < 2 {
        return vec![];
    }
    r.datasets[first]
        .metrics
        .iter()
        .map(|key| Table {
            kind: "sweep",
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
        Stat::Value(v, None) => (value(e, key).map(|x| x.1).unwrap_or_default(), Some(v)),
        Stat::Value(v, Some((sd, _))) => {
            let (k, d) = (scale(e, key), decimals(key));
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

fn group_label(r: &Results, (di, ci): Col) -> String {
    match r.datasets[di].visibility {
        Some(v) if v.is_infinite() => return "clear".into(),
        Some(v) => return format!("V = {v} m"),
        None => {}
    }
    match &r.conditions[ci].sweep {
        Some((_, v)) => format!("V = {v} m"),
        None => r.conditions[ci].name.clone(),
    }
}

fn columns(t: &Table) -> Vec<(Col, String)> {
    t.groups
        .iter()
        .flat_map(|(col, keys)| keys.iter().map(move |k| (*col, k.clone())))
        .collect()
}

pub fn markdown(r: &Results, tables: &[Table]) -> String {
    let mut s = format!("# {}\n\n", r.title);
    for t in tables {
        let cols = columns(t);
        let _ = writeln!(s, "## {}\n", t.title);
        let mut header = vec!["Method".to_string()];
        header.extend(cols.iter().map(|(ci, k)| {
            let arrow = if higher_is_better(k) { "↑" } else { "↓" };
            if t.kind == "sweep" {
                group_label(r, *ci)
            } else {
                format!("{} {} {arrow}", group_label(r, *ci), metric_label(k))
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

fn tex_escape(s: &str) -> String {
    s.replace('\\', "\\textbackslash{}")
        .replace('_', "\\_")
        .replace('%', "\\%")
        .replace('&', "\\&")
        .replace('#', "\\#")
        .replace('δ', "$\\delta$")
        .replace('↓', "$\\downarrow$")
        .replace('↑', "$\\uparrow$")
}

pub fn latex(r: &Results, tables: &[Table]) -> String {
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
        if t.kind != "sweep" {
            let mut top = vec!["".to_string()];
            for (ci, keys) in &t.groups {
                top.push(format!(
                    "\\multicolumn{{{}}}{{c}}{{{}}}",
                    keys.len(),
                    tex_escape(&group_label(r, *ci))
                ));
            }
            let _ = writeln!(s, "{} \\\\", top.join(" & "));
        }
        let mut header = vec!["Method".to_string()];
        header.extend(cols.iter().map(|(ci, k)| {
            if t.kind == "sweep" {
                tex_escape(&group_label(r, *ci))
            } else {
                let arrow = if higher_is_better(k) { "↑" } else { "↓" };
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

/// Long format: one line per (table, method, condition, metric), with the full-precision value.
/// Seed groups add their standard deviation and count; `value` is then their mean.
pub fn csv(r: &Results, tables: &[Table]) -> String {
    let mut s = stereo_io::csv::line(&[
        "table",
        "dataset",
        "method",
        "condition",
        "metric",
        "value",
        "status",
        "std",
        "n",
    ]);
    for t in tables {
        for row in &t.rows {
            for (ci, k) in columns(t) {
                let (value, status, std, n) = match stat(r, ci, row, &k) {
                    Stat::Value(v, None) => {
                        (format!("{v}"), "ok".into(), String::new(), String::new())
                    }
                    Stat::Value(v, Some((sd, n))) => {
                        (format!("{v}"), "ok".into(), format!("{sd}"), format!("{n}"))
                    }
                    Stat::Failed(why) => (
                        String::new(),
                        format!("failed: {why}"),
                        String::new(),
                        String::new(),
                    ),
                    Stat::Missing => {
                        let scored = row.members.iter().any(|&mi| {
                            matches!(r.cells.get(&(ci.0, ci.1, mi)), Some(Cell::Scored(_)))
                        });
                        if !scored {
                            continue;
                        }
                        (String::new(), "ok".into(), String::new(), String::new())
                    }
                };
                s.push_str(&stereo_io::csv::line(&[
                    t.kind.to_string(),
                    r.datasets[ci.0].name.clone(),
                    row.label.clone(),
                    r.conditions[ci.1].name.clone(),
                    k,
                    value,
                    status,
                    std,
                    n,
                ]));
            }
        }
    }
    s
}

/// Every sample's metrics: dataset, condition, method, sample id, status, then the metrics.
pub fn per_sample_csv(r: &Results) -> String {
    let mut s = String::new();
    let mut keys: Vec<String> = Vec::new();
    for c in r.cells.values() {
        if let Cell::Scored(e) = c
            && let Some(first) = e.per_sample.first()
        {
            for (k, _) in &first.metrics {
                if !keys.contains(k) {
                    keys.push(k.clone());
                }
            }
        }
    }
    let mut header: Vec<String> = ["dataset", "condition", "method", "sample_id", "status"]
        .iter()
        .map(|x| x.to_string())
        .collect();
    header.extend(keys.iter().cloned());
    s.push_str(&stereo_io::csv::line(&header));
    for ((di, ci, mi), c) in &r.cells {
        let lead = |id: &str, status: &str| {
            vec![
                r.datasets[*di].name.clone(),
                r.conditions[*ci].name.clone(),
                r.models[*mi].label.clone(),
                id.to_string(),
                status.to_string(),
            ]
        };
        match c {
            Cell::Scored(e) => {
                for ps in &e.per_sample {
                    let mut row = lead(&ps.id, "ok");
                    for k in &keys {
                        row.push(
                            ps.metrics
                                .iter()
                                .find(|(n, _)| n == k)
                                .map(|(_, v)| format!("{v}"))
                                .unwrap_or_default(),
                        );
                    }
                    s.push_str(&stereo_io::csv::line(&row));
                }
            }
            Cell::Failed(why) => {
                let failed = r.failures.get(&(*di, *ci, *mi));
                for id in &r.datasets[*di].ids {
                    let reason = failed
                        .and_then(|f| f.iter().find(|(i, _)| i == id))
                        .map(|(_, w)| format!("failed: {w}"))
                        .unwrap_or_else(|| format!("not scored: {why}"));
                    let mut row = lead(id, &reason);
                    row.extend(keys.iter().map(|_| String::new()));
                    s.push_str(&stereo_io::csv::line(&row));
                }
            }
        }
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
            percent_keys: percent.iter().map(|k| k.to_string()).collect(),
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
