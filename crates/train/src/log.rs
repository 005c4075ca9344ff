//! A run's `log.csv` and its curves, `training.png` and `training.svg`. One row per step: the learning rate, the total loss,
//! the network's own columns (its loss terms and a score on the batch), the validation scores
//! where the step validated, and the step's time, last so that everything before it is
//! deterministic.
//!
//! Validation columns are named `val_MEASURE_CONDITION` (`val_epe_clean`) or `val_MEASURE`;
//! the curves draw one panel per measure.

use crate::error::TrainError;
use figures::Figure;
use figures::lines::{Chart, Series, draw};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

/// Named values of one step; `None` is an empty cell.
pub type Values = Vec<(&'static str, Option<f32>)>;

/// One logged step.
#[derive(Clone, Debug, PartialEq)]
pub struct StepLog {
    /// The step just completed, 1-based.
    pub step: usize,
    /// Learning rate the step used.
    pub lr: f64,
    /// Total loss of the step's batch.
    pub total: f32,
    /// The network's columns (loss terms, a score on the batch).
    pub values: Values,
    /// The held-out set's scores, on steps that validated (else empty).
    pub val: Values,
    /// Wall time of the step in milliseconds, its validation included.
    pub ms: f64,
}

impl StepLog {
    /// The value of column `name`, training or validation.
    pub fn get(&self, name: &str) -> Option<f32> {
        self.values
            .iter()
            .chain(&self.val)
            .find(|(n, _)| *n == name)
            .and_then(|(_, v)| *v)
    }

    /// Whether the step validated, filling the `val_…` columns.
    pub fn validated(&self) -> bool {
        !self.val.is_empty()
    }
}

/// A log's header for a network's columns.
pub fn header(values: &[&str], val: &[&str]) -> String {
    let mut h = vec!["step", "lr", "total"];
    h.extend(values);
    h.extend(val);
    h.push("ms");
    h.join(",")
}

/// One row; validation cells are empty unless the step validated. Validation scores are written
/// in full (shortest exact) precision: a resumed run compares with them.
pub fn row(l: &StepLog, val_names: &[&str]) -> String {
    let mut f = vec![
        l.step.to_string(),
        format!("{:.8}", l.lr),
        format!("{:.6}", l.total),
    ];
    f.extend(
        l.values
            .iter()
            .map(|(_, v)| v.map(|x| format!("{x:.6}")).unwrap_or_default()),
    );
    for name in val_names {
        let v = l.val.iter().find(|(n, _)| n == name).and_then(|(_, v)| *v);
        f.push(v.map(|x| format!("{x}")).unwrap_or_default());
    }
    f.push(format!("{:.1}", l.ms));
    f.join(",")
}

/// A row of a log read back: step, total loss and every other numeric cell by column name.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The step the row logs, 1-based.
    pub step: usize,
    /// Total loss of the step's batch.
    pub total: f64,
    /// Every other numeric cell but `lr` and `ms`; empty cells are absent.
    pub cells: BTreeMap<String, f64>,
}

impl Row {
    /// The validation cells, in `names` order; `None` where empty.
    pub fn val(&self, names: &[&'static str]) -> Values {
        names
            .iter()
            .map(|n| (*n, self.cells.get(*n).map(|v| *v as f32)))
            .collect()
    }

    fn validated(&self) -> bool {
        self.cells.keys().any(|k| k.starts_with("val_"))
    }
}

/// Parses a log's rows by column name (logs of earlier formats read too); unreadable rows are
/// skipped.
pub fn rows(text: &str) -> Vec<Row> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    lines
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let mut step = None;
            let mut total = None;
            let mut cells = BTreeMap::new();
            for (h, v) in header.iter().zip(&f) {
                match *h {
                    "step" => step = v.parse().ok(),
                    "total" => total = v.parse().ok(),
                    "lr" | "ms" => {}
                    name => {
                        if let Ok(x) = v.parse::<f64>() {
                            cells.insert(name.to_string(), x);
                        }
                    }
                }
            }
            Some(Row {
                step: step?,
                total: total?,
                cells,
            })
        })
        .collect()
}

/// The validated row with the lowest `key` (the earliest of equals).
pub fn best(rows: &[Row], key: &dyn Fn(&Row) -> Option<f32>) -> Option<usize> {
    let mut out: Option<(usize, f32)> = None;
    for r in rows.iter().filter(|r| r.validated()) {
        if let Some(k) = key(r)
            && out.is_none_or(|(_, b)| k < b)
        {
            out = Some((r.step, k));
        }
    }
    out.map(|(s, _)| s)
}

/// Opens the log for appending, keeping only the rows of steps up to `start` (a resumed run
/// continues the log exactly where its checkpoint was taken).
pub fn open(path: &Path, header: &str, start: usize) -> Result<std::fs::File, TrainError> {
    let ferr = |e| TrainError::File {
        path: path.to_path_buf(),
        source: e,
    };
    let mut keep = vec![header.to_string()];
    if start > 0
        && let Ok(text) = std::fs::read_to_string(path)
    {
        keep.extend(
            text.lines()
                .skip(1)
                .filter(|l| {
                    l.split(',')
                        .next()
                        .and_then(|s| s.parse::<usize>().ok())
                        .is_some_and(|s| s <= start)
                })
                .map(str::to_string),
        );
    }
    let mut f = std::fs::File::create(path).map_err(ferr)?;
    for l in keep {
        writeln!(f, "{l}").map_err(ferr)?;
    }
    Ok(f)
}

/// Mean of each consecutive window of `w` points, so a noisy per-step loss reads as a curve.
fn smooth(points: &[(f64, f64)], w: usize) -> Vec<(f64, f64)> {
    points
        .chunks(w.max(1))
        .map(|c| {
            let n = c.len() as f64;
            (
                c.iter().map(|p| p.0).sum::<f64>() / n,
                c.iter().map(|p| p.1).sum::<f64>() / n,
            )
        })
        .collect()
}

/// `training.png`: the total loss and the batch score `batch_metric` (window means, a panel
/// each), then one panel per validation measure with a line per condition.
pub fn curves_png(rows: &[Row], batch_metric: Option<&str>) -> Vec<u8> {
    curves_figure(rows, batch_metric).png()
}

/// Writes the curves as `png` and, beside it with the same stem, as SVG; each atomically.
pub fn write_curves(
    png: &Path,
    rows: &[Row],
    batch_metric: Option<&str>,
) -> Result<(), TrainError> {
    for (ext, bytes) in curves_figure(rows, batch_metric).outputs() {
        stereo_io::atomic::write_bytes_atomic(&png.with_extension(ext), &bytes)?;
    }
    Ok(())
}

/// The curves of [`curves_png`] as a figure, for its PNG and SVG.
pub fn curves_figure(rows: &[Row], batch_metric: Option<&str>) -> Figure {
    let w = (rows.len() / 200).max(1);
    let pick = |name: &str, w: usize| {
        smooth(
            &rows
                .iter()
                .filter_map(|r| {
                    let v = if name == "total" {
                        Some(r.total)
                    } else {
                        r.cells.get(name).copied()
                    };
                    Some((r.step as f64, v?))
                })
                .collect::<Vec<_>>(),
            w,
        )
    };
    // The loss and the batch score on panels of their own: their scales differ by orders.
    let mut charts = vec![Chart {
        title: format!("total loss (means of {w} steps)"),
        x_label: "step".into(),
        series: vec![Series {
            label: "total loss".into(),
            points: pick("total", w),
        }],
    }];
    if let Some(m) = batch_metric {
        charts.push(Chart {
            title: format!("{m} on the batch (means of {w})"),
            x_label: "step".into(),
            series: vec![Series {
                label: m.to_string(),
                points: pick(m, w),
            }],
        });
    }
    // Validation columns grouped by measure, in order of first appearance.
    let mut measures: Vec<(String, Vec<(String, String)>)> = vec![];
    let mut names: Vec<&String> = rows.iter().flat_map(|r| r.cells.keys()).collect();
    names.sort();
    names.dedup();
    for n in names {
        let Some(rest) = n.strip_prefix("val_") else {
            continue;
        };
        let (measure, cond) = rest.split_once('_').unwrap_or((rest, ""));
        match measures.iter_mut().find(|(m, _)| m == measure) {
            Some((_, v)) => v.push((cond.to_string(), n.clone())),
            None => measures.push((measure.to_string(), vec![(cond.to_string(), n.clone())])),
        }
    }
    for (measure, conds) in measures {
        charts.push(Chart {
            title: format!("validation {measure}"),
            x_label: "step".into(),
            series: conds
                .iter()
                .map(|(cond, col)| Series {
                    label: if cond.is_empty() {
                        measure.clone()
                    } else {
                        cond.clone()
                    },
                    points: pick(col, 1),
                })
                .collect(),
        });
    }
    draw(&charts)
}

#[cfg(test)]
mod tests {
    use super::*;

    const VAL: [&str; 2] = ["val_epe_clean", "val_epe_fog"];

    fn log(step: usize, val: Option<(f32, f32)>) -> StepLog {
        StepLog {
            step,
            lr: 1e-4,
            total: 2.5,
            values: vec![
                ("disp_clean", Some(1.0)),
                ("dist", None),
                ("epe", Some(3.0)),
            ],
            val: val
                .map(|(c, f)| vec![(VAL[0], Some(c)), (VAL[1], Some(f))])
                .unwrap_or_default(),
            ms: 10.0,
        }
    }

    #[test]
    fn rows_read_back_what_was_written_and_the_best_step_is_the_lowest_key() {
        let names = ["disp_clean", "dist", "epe"];
        let mut text = format!("{}\n", header(&names, &VAL));
        assert_eq!(
            text.trim(),
            "step,lr,total,disp_clean,dist,epe,val_epe_clean,val_epe_fog,ms"
        );
        for l in [
            log(1, None),
            log(2, Some((2.0, 4.0))),
            log(3, None),
            log(4, Some((1.0, 4.0))),
            log(6, Some((3.0, 2.0))),
        ] {
            text.push_str(&row(&l, &VAL));
            text.push('\n');
        }
        let r = rows(&text);
        assert_eq!(r.len(), 5);
        assert_eq!(r[1].val(&VAL), log(2, Some((2.0, 4.0))).val);
        assert_eq!(r[0].cells.get("dist"), None);
        assert_eq!(r[0].cells.get("epe"), Some(&3.0));
        // Mean EPE 3.0, 2.5, 2.5: step 4 is the first of the two lowest.
        let mean = |r: &Row| {
            let v = r.val(&VAL);
            Some((v[0].1? + v[1].1?) / 2.0)
        };
        assert_eq!(best(&r, &mean), Some(4));
        // A log of the earlier format (no validation columns) still reads.
        let old = rows("step,lr,total,disp_clean,disp_fog,dist,cont,epe,ms\n7,0.1,2.0,,,,,1.5,3\n");
        assert_eq!((old[0].step, old[0].cells["epe"]), (7, 1.5));
        assert_eq!(best(&old, &mean), None);
        assert!(curves_png(&r, Some("epe")).starts_with(b"\x89PNG"));
        let l = log(4, Some((1.0, 4.0)));
        assert_eq!(
            (l.get("epe"), l.get("val_epe_fog"), l.get("dist")),
            (Some(3.0), Some(4.0), None)
        );
    }

    #[test]
    fn the_curves_are_written_as_png_and_svg_with_the_same_stem() {
        let text = "step,lr,total,epe,val_epe_clean,val_epe_fog,ms\n\
                    1,0.1,4.0,3.0,,,1\n2,0.1,3.0,2.5,2.0,2.5,1\n4,0.1,2.0,2.0,1.5,2.0,1\n";
        let r = rows(text);
        let dir = tempfile::tempdir().unwrap();
        let png = dir.path().join("training.png");
        write_curves(&png, &r, Some("epe")).unwrap();
        let svg = std::fs::read_to_string(dir.path().join("training.svg")).unwrap();
        assert_eq!(std::fs::read(&png).unwrap(), curves_png(&r, Some("epe")));
        for want in [
            ">total loss (means of 1 steps)</text>",
            ">validation epe</text>",
            ">clean</text>",
            ">fog</text>",
            "<polyline ",
        ] {
            assert!(svg.contains(want), "{want} not in the SVG");
        }
        // Nothing but the two files (no temporaries left behind).
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }

    #[test]
    fn smoothing_averages_windows() {
        let p = [(1.0, 2.0), (2.0, 4.0), (3.0, 9.0)];
        assert_eq!(smooth(&p, 2), vec![(1.5, 3.0), (3.0, 9.0)]);
    }
}
