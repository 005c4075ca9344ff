//! `robustness.png`: each model's metric against fog visibility, one panel per swept dataset
//! and one for the datasets recorded in real fog at known visibilities, with the model's clean
//! score as a dashed line.

use crate::run::{Cell, Results};
use crate::tables::{metric_label, value};
use figures::axis::y_grid;
use figures::{Canvas, PALETTE, fmt_tick, nice_axis};

const W: i64 = 460;
const H: i64 = 320;
const ML: i64 = 64;
const MR: i64 = 16;
const MT: i64 = 36;
const MB: i64 = 48;

/// A model's curve on one dataset: (visibility, value) points and its clean value.
struct Curve {
    model: usize,
    points: Vec<(f64, f64)>,
    clean: Option<f64>,
}

/// The figure, or None when no dataset has a sweep with a scored cell.
pub fn robustness(r: &Results, metric: Option<&str>) -> Option<Vec<u8>> {
    let mut panels = Vec::new();
    for (di, d) in r.datasets.iter().enumerate() {
        let key = metric
            .map(str::to_string)
            .or_else(|| d.metrics.first().cloned())
            .unwrap_or_else(|| "epe".into());
        let clean_ci = r.conditions.iter().position(|c| c.is_clean());
        let mut curves = Vec::new();
        for mi in 0..r.models.len() {
            let mut points = Vec::new();
            for (ci, c) in r.conditions.iter().enumerate() {
                if let (Some((_, v)), Some(Cell::Scored(e))) =
                    (&c.sweep, r.cells.get(&(di, ci, mi)))
                    && let Some((y, _)) = value(e, &key)
                {
                    points.push((*v, y));
                }
            }
            points.sort_by(|a, b| a.0.total_cmp(&b.0));
            let clean = clean_ci.and_then(|ci| match r.cells.get(&(di, ci, mi)) {
                Some(Cell::Scored(e)) => value(e, &key).map(|x| x.0),
                _ => None,
            });
            if !points.is_empty() {
                curves.push(Curve {
                    model: mi,
                    points,
                    clean,
                });
            }
        }
        if !curves.is_empty() {
            panels.push((d.name.clone(), key, curves));
        }
    }
    if let Some(p) = real_panel(r, metric) {
        panels.push(p);
    }
    if panels.is_empty() {
        return None;
    }
    let legend_rows = r.models.len() as i64;
    let total_h = H + 16 + legend_rows * 14 + 8;
    let mut c = Canvas::new(
        (W * panels.len() as i64) as usize,
        total_h as usize,
        [255; 3],
    );
    for (pi, (name, key, curves)) in panels.iter().enumerate() {
        let ox = pi as i64 * W;
        panel(&mut c, ox, name, key, curves);
    }
    let ly = H + 8;
    for (mi, m) in r.models.iter().enumerate() {
        let y = ly + mi as i64 * 14;
        let col = PALETTE[mi % PALETTE.len()];
        c.line((ML, y + 4), (ML + 24, y + 4), 2, col);
        c.text(ML + 32, y, &m.label, 1, [0; 3]);
    }
    let note = "dashed: the model on clean pairs";
    c.text(
        c.width as i64 - Canvas::text_width(note, 1) - 8,
        ly,
        note,
        1,
        [90; 3],
    );
    Some(c.png())
}

/// Datasets recorded in real fog (`visibility` in the config): each model's score against the
/// recorded visibility, under the first clean condition; a dataset with infinite visibility
/// (the clear recordings) gives the dashed line.
fn real_panel(r: &Results, metric: Option<&str>) -> Option<(String, String, Vec<Curve>)> {
    let real: Vec<usize> = (0..r.datasets.len())
        .filter(|&di| r.datasets[di].visibility.is_some())
        .collect();
    let first = *real.first()?;
    let key = metric
        .map(str::to_string)
        .or_else(|| r.datasets[first].metrics.first().cloned())
        .unwrap_or_else(|| "epe".into());
    let ci = r.conditions.iter().position(|c| c.is_clean())?;
    let score = |di: usize, mi: usize| match r.cells.get(&(di, ci, mi)) {
        Some(Cell::Scored(e)) => value(e, &key).map(|x| x.0),
        _ => None,
    };
    let mut curves = Vec::new();
    for mi in 0..r.models.len() {
        let mut points: Vec<(f64, f64)> = real
            .iter()
            .filter_map(|&di| {
                let v = r.datasets[di].visibility?;
                (v.is_finite() && v > 0.0)
                    .then(|| score(di, mi).map(|y| (v, y)))
                    .flatten()
            })
            .collect();
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        let clean = real
            .iter()
            .find(|&&di| r.datasets[di].visibility.is_some_and(f64::is_infinite))
            .and_then(|&di| score(di, mi));
        if points.len() >= 2 {
            curves.push(Curve {
                model: mi,
                points,
                clean,
            });
        }
    }
    (!curves.is_empty()).then(|| ("real fog".to_string(), key, curves))
}

fn panel(c: &mut Canvas, ox: i64, name: &str, key: &str, curves: &[Curve]) {
    let xs: Vec<f64> = curves
        .iter()
        .flat_map(|k| k.points.iter().map(|p| p.0))
        .collect();
    let (xmin, xmax) = xs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let log = xmin > 0.0 && xmax / xmin >= 4.0;
    let tx = |x: f64| if log { x.ln() } else { x };
    let (a, b) = (tx(xmin), tx(xmax));
    let span = if b > a { b - a } else { 1.0 };
    let ymax = curves
        .iter()
        .flat_map(|k| k.points.iter().map(|p| p.1).chain(k.clean))
        .fold(0.0f64, f64::max);
    let (ytop, ystep) = nice_axis(ymax);
    let (pw, ph) = (W - ML - MR, H - MT - MB);
    let px = |x: f64| ox + ML + ((tx(x) - a) / span * pw as f64).round() as i64;
    let py = |y: f64| MT + ph - (y / ytop * ph as f64).round() as i64;
    let title = format!("{name}: {}", metric_label(key));
    c.text(ox + ML, 12, &title, 1, [0; 3]);
    // Grid and y ticks.
    y_grid(c, ox + ML, pw, (ytop, ystep), &py);
    // x ticks at the swept visibilities.
    let mut ticks = xs.clone();
    ticks.sort_by(f64::total_cmp);
    ticks.dedup();
    for x in &ticks {
        let xx = px(*x);
        c.line((xx, MT + ph), (xx, MT + ph + 4), 1, [0; 3]);
        let t = fmt_tick(*x);
        c.text(
            xx - Canvas::text_width(&t, 1) / 2,
            MT + ph + 8,
            &t,
            1,
            [0; 3],
        );
    }
    let xl = if log {
        "visibility (m, log scale)"
    } else {
        "visibility (m)"
    };
    c.text(
        ox + ML + pw / 2 - Canvas::text_width(xl, 1) / 2,
        MT + ph + 24,
        xl,
        1,
        [0; 3],
    );
    // Axes.
    c.line((ox + ML, MT), (ox + ML, MT + ph), 1, [0; 3]);
    c.line((ox + ML, MT + ph), (ox + ML + pw, MT + ph), 1, [0; 3]);
    for k in curves {
        let col = PALETTE[k.model % PALETTE.len()];
        if let Some(cl) = k.clean {
            c.dashed((ox + ML, py(cl)), (ox + ML + pw, py(cl)), col, 6, 4);
        }
        for w in k.points.windows(2) {
            c.line((px(w[0].0), py(w[0].1)), (px(w[1].0), py(w[1].1)), 2, col);
        }
        for p in &k.points {
            c.rect(px(p.0) - 3, py(p.1) - 3, 7, 7, col);
        }
    }
}
