//! The tables as long-format CSV (`table.csv`, one line per table, method, condition and
//! metric, full precision) and every sample's metrics (`per_sample.csv`).

use crate::run::{Cell, Results};
use crate::tables::{Stat, Table, columns, stat};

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
