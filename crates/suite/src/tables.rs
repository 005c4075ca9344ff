//! The tables in the paper's shapes: methods × (clean | foggy) × metrics per dataset, the
//! ablation rows, the depth metrics and the visibility sweep; rendered as markdown, LaTeX and a
//! long-format CSV. Only numbers go in (no timings), so the same inputs give the same bytes.

use crate::run::{Cell, Results};
use std::fmt::Write;

/// One table: a heading, column groups (condition → metric keys) and rows of models.
pub struct Table {
    pub kind: &'static str,
    pub title: String,
    pub dataset: usize,
    pub groups: Vec<(usize, Vec<String>)>,
    pub rows: Vec<usize>,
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

/// A value as the tables print it: rates in percent with 2 decimals, the rest with 3.
pub fn value(r: &metrics::EvalReport, key: &str) -> Option<(f64, String)> {
    let v = r.get(key)?;
    if !v.is_finite() {
        return None;
    }
    let shown = if r.percent_keys.iter().any(|k| k == key) {
        v
    } else if is_rate(key) || key.starts_with("delta") {
        100.0 * v
    } else {
        v
    };
    let decimals = if is_rate(key) || key.starts_with("delta") {
        2
    } else {
        3
    };
    Some((shown, format!("{shown:.decimals$}")))
}

/// Every table of a run, in a fixed order.
pub fn tables(r: &Results, ablation: &[String]) -> Vec<Table> {
    let mut out = Vec::new();
    let all_rows: Vec<usize> = (0..r.models.len()).collect();
    let abl_rows: Vec<usize> = ablation
        .iter()
        .filter_map(|a| r.models.iter().position(|m| &m.label == a))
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
        let groups = |keys: &[String]| plain.iter().map(|&ci| (ci, keys.to_vec())).collect();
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
        if !sweep.is_empty() {
            let key = d.metrics.first().cloned().unwrap_or_else(|| "epe".into());
            out.push(Table {
                kind: "sweep",
                title: format!("{} of {} against visibility", metric_label(&key), d.name),
                dataset: di,
                groups: sweep.iter().map(|&ci| (ci, vec![key.clone()])).collect(),
                rows: all_rows.clone(),
            });
        }
    }
    out
}

/// Cell text and, for the best-in-column mark, its value.
fn cell_text(r: &Results, t: &Table, ci: usize, mi: usize, key: &str) -> (String, Option<f64>) {
    match r.cells.get(&(t.dataset, ci, mi)) {
        Some(Cell::Scored(e)) => match value(e, key) {
            Some((v, s)) => (s, Some(v)),
            None => ("–".into(), None),
        },
        Some(Cell::Failed(_)) => ("failed".into(), None),
        None => ("".into(), None),
    }
}

fn best(r: &Results, t: &Table, ci: usize, key: &str) -> Option<f64> {
    let vals = t
        .rows
        .iter()
        .filter_map(|&mi| cell_text(r, t, ci, mi, key).1);
    if higher_is_better(key) {
        vals.fold(None, |a: Option<f64>, v| Some(a.map_or(v, |a| a.max(v))))
    } else {
        vals.fold(None, |a: Option<f64>, v| Some(a.map_or(v, |a| a.min(v))))
    }
}

fn group_label(r: &Results, ci: usize) -> String {
    match &r.conditions[ci].sweep {
        Some((_, v)) => format!("V = {v} m"),
        None => r.conditions[ci].name.clone(),
    }
}

fn columns(t: &Table) -> Vec<(usize, String)> {
    t.groups
        .iter()
        .flat_map(|(ci, keys)| keys.iter().map(move |k| (*ci, k.clone())))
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
        for &mi in &t.rows {
            let mut row = vec![r.models[mi].label.clone()];
            for ((ci, k), b) in cols.iter().zip(&bests) {
                let (txt, v) = cell_text(r, t, *ci, mi, k);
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
        for &mi in &t.rows {
            let mut row = vec![tex_escape(&r.models[mi].label)];
            for ((ci, k), b) in cols.iter().zip(&bests) {
                let (txt, v) = cell_text(r, t, *ci, mi, k);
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
pub fn csv(r: &Results, tables: &[Table]) -> String {
    let mut s = stereo_io::csv::line(&[
        "table",
        "dataset",
        "method",
        "condition",
        "metric",
        "value",
        "status",
    ]);
    for t in tables {
        for &mi in &t.rows {
            for (ci, k) in columns(t) {
                let (value, status) = match r.cells.get(&(t.dataset, ci, mi)) {
                    Some(Cell::Scored(e)) => (
                        e.get(&k)
                            .filter(|v| v.is_finite())
                            .map(|v| format!("{v}"))
                            .unwrap_or_default(),
                        "ok".to_string(),
                    ),
                    Some(Cell::Failed(why)) => (String::new(), format!("failed: {why}")),
                    None => continue,
                };
                s.push_str(&stereo_io::csv::line(&[
                    t.kind.to_string(),
                    r.datasets[t.dataset].name.clone(),
                    r.models[mi].label.clone(),
                    r.conditions[ci].name.clone(),
                    k,
                    value,
                    status,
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
