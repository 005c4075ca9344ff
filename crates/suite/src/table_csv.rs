//! The tables as long-format CSV (`table.csv`, one line per table, method, condition and
//! metric, full precision) and every sample's metrics (`per_sample.csv`).

use crate::run::{Cell, Results};
use crate::tables::{Stat, Table, columns, stat};
use serde::{Deserialize, Serialize};

/// One line of `table.csv`. Seed groups add their standard deviation and count; `value` is
/// then their mean. Numbers are kept as written (full precision, empty when absent).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TableLine {
    /// The table's kind: `main`, `ablation`, `depth`, `sweep` or `real-visibility`.
    pub table: String,
    /// The dataset's config name.
    pub dataset: String,
    /// The row label: a model, or a seed group's entry name.
    pub method: String,
    /// The condition's name.
    pub condition: String,
    /// The metric key (`metrics.csv` says what it means).
    pub metric: String,
    /// The value, or a seed group's mean, at full precision; empty when there is none.
    pub value: String,
    /// `ok`, or `failed: REASON`.
    pub status: String,
    /// The seeds' sample standard deviation; empty outside seed groups.
    pub std: String,
    /// The seed group's number of seeds; empty outside seed groups.
    pub n: String,
}

/// The column names of `table.csv`, in order.
pub const TABLE_HEADER: [&str; 9] = [
    "table",
    "dataset",
    "method",
    "condition",
    "metric",
    "value",
    "status",
    "std",
    "n",
];

/// The leading columns of `per_sample.csv`; the metrics follow, one column each.
pub const PER_SAMPLE_LEAD: [&str; 5] = ["dataset", "condition", "method", "sample_id", "status"];

/// One line of `per_sample.csv`: a sample's metrics in the header's order (empty where the
/// sample was not scored).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PerSampleLine {
    /// The dataset's config name.
    pub dataset: String,
    /// The condition's name.
    pub condition: String,
    /// The model's row label.
    pub method: String,
    /// The sample's id in its dataset.
    pub sample_id: String,
    /// `ok`, `failed: REASON` (this sample), or `not scored: REASON` (its cell).
    pub status: String,
    /// Full precision, in the header's metric order.
    pub metrics: Vec<String>,
}

/// One line of `metrics.csv`: what a metric key of `table.csv` and `per_sample.csv` means
/// under a dataset's protocol (the metrics crate's [`metrics::MetricInfo`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MetricLine {
    /// The dataset's config name.
    pub dataset: String,
    /// The protocol it was scored under.
    pub protocol: String,
    /// The key, as in `table.csv` and `per_sample.csv`.
    pub metric: String,
    /// The column heading the tables give it (`EPE`, `bad3 (%)`).
    pub label: String,
    /// pixels, metres, rate or ratio.
    pub unit: String,
    /// lower or higher.
    pub better: String,
    /// How the CSVs store a rate: `fraction` (0…1) or `percent` (×100); empty for the rest.
    pub stored_as: String,
}

/// The column names of `metrics.csv`, in order.
pub const METRICS_HEADER: [&str; 7] = [
    "dataset",
    "protocol",
    "metric",
    "label",
    "unit",
    "better",
    "stored_as",
];

/// A unit enum's serde name (`pixels`, `lower`).
fn word(v: &impl Serialize) -> String {
    serde_json::to_value(v)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// `metrics.csv`: every metric key the run reports, per dataset, with its meaning.
pub fn metrics_csv(r: &Results) -> String {
    let mut lines: Vec<MetricLine> = Vec::new();
    for ((di, _, _), c) in &r.cells {
        let Cell::Scored(e) = c else { continue };
        for (k, _) in &e.summary {
            let dataset = &r.datasets[*di].name;
            if lines
                .iter()
                .any(|l| &l.dataset == dataset && &l.metric == k)
            {
                continue;
            }
            let i = e.info(k);
            lines.push(MetricLine {
                dataset: dataset.clone(),
                protocol: e.protocol.clone(),
                metric: k.clone(),
                label: i.label(),
                unit: word(&i.unit),
                better: word(&i.better),
                stored_as: match (i.unit, i.stored_percent) {
                    (metrics::Unit::Rate, false) => "fraction".into(),
                    (_, true) => "percent".into(),
                    _ => String::new(),
                },
            });
        }
    }
    stereo_io::csv::write_rows(&METRICS_HEADER, lines)
}

/// `table.csv`'s text.
pub fn csv(r: &Results, tables: &[Table]) -> String {
    stereo_io::csv::write_rows(&TABLE_HEADER, table_lines(r, tables))
}

fn table_lines(r: &Results, tables: &[Table]) -> Vec<TableLine> {
    let mut out = Vec::new();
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
                out.push(TableLine {
                    table: t.kind.to_string(),
                    dataset: r.datasets[ci.0].name.clone(),
                    method: row.label.clone(),
                    condition: r.conditions[ci.1].name.clone(),
                    metric: k,
                    value,
                    status,
                    std,
                    n,
                });
            }
        }
    }
    out
}

/// Every sample's metrics: dataset, condition, method, sample id, status, then the metrics.
pub fn per_sample_csv(r: &Results) -> String {
    let mut lines = Vec::new();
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
    let mut header: Vec<&str> = PER_SAMPLE_LEAD.to_vec();
    header.extend(keys.iter().map(String::as_str));
    for ((di, ci, mi), c) in &r.cells {
        let lead = |id: &str, status: String, metrics: Vec<String>| PerSampleLine {
            dataset: r.datasets[*di].name.clone(),
            condition: r.conditions[*ci].name.clone(),
            method: r.models[*mi].label.clone(),
            sample_id: id.to_string(),
            status,
            metrics,
        };
        match c {
            Cell::Scored(e) => {
                for ps in &e.per_sample {
                    let metrics = keys
                        .iter()
                        .map(|k| {
                            ps.metrics
                                .iter()
                                .find(|(n, _)| n == k)
                                .map(|(_, v)| format!("{v}"))
                                .unwrap_or_default()
                        })
                        .collect();
                    lines.push(lead(&ps.id, "ok".into(), metrics));
                }
            }
            Cell::Failed(why) => {
                let failed = r.failures.get(&(*di, *ci, *mi));
                for id in &r.datasets[*di].ids {
                    let reason = failed
                        .and_then(|f| f.iter().find(|(i, _)| i == id))
                        .map_or_else(
                            || format!("not scored: {why}"),
                            |(_, w)| format!("failed: {w}"),
                        );
                    lines.push(lead(id, reason, vec![String::new(); keys.len()]));
                }
            }
        }
    }
    stereo_io::csv::write_rows(&header, lines)
}
