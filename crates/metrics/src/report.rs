//! An evaluation's result and its renderings: JSON, per-sample CSV, and summary tables in
//! markdown, CSV or LaTeX.

use crate::info::MetricInfo;
use crate::protocols::Scored;
use stereo_io::csv;

/// A protocol's result on a set of samples.
#[derive(Clone, Debug)]
pub struct EvalReport {
    /// The protocol's name, as [`crate::Protocol::name`] gives it.
    pub protocol: String,
    /// The aggregate metrics, keyed and ordered as the protocol declares them.
    pub summary: Vec<(String, f64)>,
    /// Every scored sample, in the order scored: the ids' order for [`crate::evaluate`].
    pub per_sample: Vec<Scored>,
    /// Samples skipped because their prediction was missing (`--allow-missing`).
    pub missing: Vec<String>,
    /// Ground-truth pixels scored over all samples.
    pub valid_pixels: usize,
    /// What the protocol declares it reports: each key's label, unit, direction, and whether
    /// it is stored ×100 (every other rate is a fraction in [0, 1]).
    pub info: Vec<MetricInfo>,
}

fn num(v: f64) -> serde_json::Value {
    if v.is_finite() {
        serde_json::json!(v)
    } else {
        serde_json::Value::Null
    }
}

impl EvalReport {
    /// The aggregate value of `key`, if the protocol reported it.
    pub fn get(&self, key: &str) -> Option<f64> {
        self.summary.iter().find(|(k, _)| k == key).map(|(_, v)| *v)
    }

    /// JSON: the metrics as lower-case keys, plus `valid_pixels`, `samples`, `protocol`,
    /// `missing` and `scale` (which keys are percentages).
    pub fn to_json(&self) -> serde_json::Value {
        let mut m = serde_json::Map::new();
        for (k, v) in &self.summary {
            m.insert(k.clone(), num(*v));
        }
        m.insert("valid_pixels".into(), serde_json::json!(self.valid_pixels));
        m.insert("samples".into(), serde_json::json!(self.per_sample.len()));
        m.insert("protocol".into(), serde_json::json!(self.protocol));
        m.insert("missing".into(), serde_json::json!(self.missing));
        m.insert(
            "scale".into(),
            serde_json::json!({
                "percent": self.percent_keys(),
                "note": "rates not listed under percent are fractions in [0, 1]; epe/avgerr in pixels; depth errors in metres",
            }),
        );
        // Every metric's label, unit and direction, for plots and tables that show them.
        let info: serde_json::Map<String, serde_json::Value> = self
            .summary
            .iter()
            .map(|(k, _)| {
                let i = self.info(k);
                let v = serde_json::json!({
                    "label": i.label(),
                    "unit": i.unit,
                    "better": i.better,
                    "percent": i.stored_percent,
                });
                (k.clone(), v)
            })
            .collect();
        m.insert("info".into(), serde_json::Value::Object(info));
        serde_json::Value::Object(m)
    }

    /// One row per sample: `sample_id`, then every metric.
    pub fn per_sample_csv(&self) -> String {
        let mut out = String::new();
        if let Some(first) = self.per_sample.first() {
            let mut header = vec!["sample_id".to_string()];
            header.extend(first.metrics.iter().map(|(k, _)| k.clone()));
            out.push_str(&csv::line(&header));
            for s in &self.per_sample {
                let mut row = vec![s.id.clone()];
                row.extend(s.metrics.iter().map(|(_, v)| format!("{v}")));
                out.push_str(&csv::line(&row));
            }
        }
        out
    }

    /// The summary as a two-row table in `md`, `csv` or `latex`.
    pub fn summary_table(&self, format: &str) -> String {
        let keys: Vec<&str> = self.summary.iter().map(|(k, _)| k.as_str()).collect();
        let vals: Vec<String> = self
            .summary
            .iter()
            .map(|(k, v)| self.display(k, *v))
            .collect();
        summary_table(format, &keys, &vals)
    }

    /// What `key` means in this report (its label, unit, scale and direction), as its protocol
    /// declared it; else as any protocol declares it, else [`MetricInfo::undeclared`].
    pub fn info(&self, key: &str) -> MetricInfo {
        self.info
            .iter()
            .find(|m| m.key == key)
            .cloned()
            .or_else(|| MetricInfo::lookup(key))
            .unwrap_or_else(|| MetricInfo::undeclared(key))
    }

    /// Keys the protocol stores ×100.
    pub fn percent_keys(&self) -> Vec<&str> {
        self.info
            .iter()
            .filter(|m| m.stored_percent)
            .map(|m| m.key.as_str())
            .collect()
    }

    /// A value for display: rates as percentages with 2 decimals, the rest with 4 digits.
    pub fn display(&self, key: &str, v: f64) -> String {
        if !v.is_finite() {
            return "-".into();
        }
        let info = self.info(key);
        if info.stored_percent {
            format!("{v:.2}")
        } else if info.unit == crate::Unit::Rate {
            format!("{:.2} %", 100.0 * v)
        } else {
            format!("{v:.4}")
        }
    }
}

/// A summary as a two-row table (names, then values) in `md`, `csv` or `latex` (anything else
/// is `md`), as `fogbench eval --format` prints it.
pub fn summary_table(format: &str, keys: &[&str], vals: &[String]) -> String {
    match format {
        "csv" => {
            let mut s = csv::line(keys);
            s.push_str(&csv::line(vals));
            s
        }
        "latex" => format!(
            "\\begin{{tabular}}{{{}}}\n\\hline\n{} \\\\\n\\hline\n{} \\\\\n\\hline\n\\end{{tabular}}\n",
            "c".repeat(keys.len()),
            keys.iter()
                .map(|k| k.replace('_', "\\_"))
                .collect::<Vec<_>>()
                .join(" & "),
            vals.iter()
                .map(|v| v.replace('%', "\\%"))
                .collect::<Vec<_>>()
                .join(" & ")
        ),
        _ => format!(
            "| {} |\n|{}|\n| {} |\n",
            keys.join(" | "),
            keys.iter().map(|_| "---").collect::<Vec<_>>().join("|"),
            vals.join(" | ")
        ),
    }
}
