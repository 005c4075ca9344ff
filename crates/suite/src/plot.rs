//! `robustness.png` and `robustness.svg`: each model's metric against fog visibility, one panel
//! per swept dataset and one for the datasets recorded in real fog at known visibilities, with
//! the model's clean score as a dashed line. Each model keeps its colour and marker across the
//! panels.

use crate::run::{Cell, Results};
use crate::tables::{metric_label, value};
use figures::axis::{fmt_tick, nice_axis, x_tick, y_grid};
use figures::font::cap_height;
use figures::lines::legend_entry;
use figures::style::{INK, LABEL, MUTED, TITLE, marker, series_style};
use figures::{Anchor, Figure};

const W: i64 = 460;
const H: i64 = 320;
const ML: i64 = 64;
const MR: i64 = 16;
const MT: i64 = 36;
const MB: i64 = 48;
/// Height of a legend row.
const ROW: i64 = 14;
/// Clean scores' dashes: (on, off).
const DASH: (f64, f64) = (6.0, 4.0);

/// A model's curve on one dataset: (visibility, value) points and its clean value.
struct Curve {
    model: usize,
    points: Vec<(f64, f64)>,
    clean: Option<f64>,
}

/// The figure as PNG bytes, or None when no dataset has a sweep with a scored cell.
pub fn robustness(r: &Results, metric: Option<&str>) -> Option<Vec<u8>> {
    robustness_figure(r, metric).map(|f| f.png())
}

/// The figure, for its PNG and SVG ([`Figure::outputs`]), or None as for [`robustness`].
pub fn robustness_figure(r: &Results, metric: Option<&str>) -> Option<Figure> {
    let mut panels = Vec::new();
    for (di, d) in r.datasets.iter().enumerate() {
        let key = metric
            .map(str::to_string)
            .or_else(|| d.metrics.first().cloned())
            .unwrap_or_else(|| "epe".into());
        let clean_ci = r
            .conditions
            .iter()
            .position(super::prepare::Condition::is_clean);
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
    // One row per model, then the note on the dashed lines.
    let legend_rows = r.models.len() as i64 + 1;
    let total_h = H + 8 + legend_rows * ROW + 8;
    let mut f = Figure::new(
        (W * panels.len() as i64) as usize,
        total_h as usize,
        [255; 3],
    );
    f.scale = 2;
    for (pi, (name, key, curves)) in panels.iter().enumerate() {
        panel(&mut f, (pi as i64 * W) as f64, name, key, curves);
    }
    let (x, ly) = (ML as f64 + 0.5, (H + 8) as f64);
    for (mi, m) in r.models.iter().enumerate() {
        legend_entry(&mut f, x, ly + (mi as i64 * ROW) as f64, mi, &m.label, true);
    }
    let y = ly + (r.models.len() as i64 * ROW) as f64 + ROW as f64 / 2.0;
    f.path(vec![(x, y), (x + 24.0, y)], 1.5, MUTED, Some(DASH));
    let note = "dashed: the model on clean pairs";
    f.text(
        x + 30.0,
        y + cap_height(LABEL) / 2.0,
        note,
        LABEL,
        MUTED,
        Anchor::Start,
    );
    Some(f)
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
    let ci = r
        .conditions
        .iter()
        .position(super::prepare::Condition::is_clean)?;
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

fn panel(f: &mut Figure, ox: f64, name: &str, key: &str, curves: &[Curve]) {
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
    let (pw, ph) = ((W - ML - MR) as f64, (H - MT - MB) as f64);
    // Values map to pixel centres, so 1-unit axis and grid lines stay crisp.
    let (left, top) = (ox + ML as f64 + 0.5, MT as f64 + 0.5);
    let bottom = top + ph;
    let px = |x: f64| left + (tx(x) - a) / span * pw;
    let py = |y: f64| bottom - y / ytop * ph;
    let title = format!("{name}: {}", metric_label(key));
    f.text(left, MT as f64 - 14.0, &title, TITLE, INK, Anchor::Start);
    y_grid(f, left, pw, (ytop, ystep), &py);
    // x ticks at the swept visibilities.
    let mut ticks = xs.clone();
    ticks.sort_by(f64::total_cmp);
    ticks.dedup();
    for x in &ticks {
        x_tick(f, px(*x), bottom, &fmt_tick(*x));
    }
    let xl = if log {
        "visibility (m, log scale)"
    } else {
        "visibility (m)"
    };
    f.text(
        left + pw / 2.0,
        bottom + 38.0,
        xl,
        LABEL,
        INK,
        Anchor::Middle,
    );
    f.line((left, top), (left, bottom), 1.0, INK);
    f.line((left, bottom), (left + pw, bottom), 1.0, INK);
    // The clean scores first, so the curves and their markers sit on top.
    for k in curves {
        if let Some(cl) = k.clean {
            let (col, _) = series_style(k.model);
            f.path(
                vec![(left, py(cl)), (left + pw, py(cl))],
                1.5,
                col,
                Some(DASH),
            );
        }
    }
    for k in curves {
        let (col, m) = series_style(k.model);
        let pts: Vec<(f64, f64)> = k.points.iter().map(|p| (px(p.0), py(p.1))).collect();
        if pts.len() >= 2 {
            f.path(pts.clone(), 2.0, col, None);
        }
        for p in pts {
            marker(f, m, p, 3.5, col);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panel_puts_curves_ticks_and_the_dashed_clean_score_where_the_values_say() {
        let mut f = Figure::new(W as usize, H as usize, [255; 3]);
        let curves = [Curve {
            model: 1,
            points: vec![(10.0, 4.0), (40.0, 2.0), (160.0, 1.0)],
            clean: Some(1.0),
        }];
        panel(&mut f, 0.0, "fs", "epe", &curves);
        let s = f.svg();
        let (pw, ph) = ((W - ML - MR) as f64, (H - MT - MB) as f64);
        let (l, b) = (ML as f64 + 0.5, MT as f64 + 0.5 + ph);
        // Log x from 10 to 160 (40 halfway), y from 0 to the nice top 4.
        let y = |v: f64| b - v / 4.0 * ph;
        let want = format!(
            "<polyline points=\"{},{} {},{} {},{}\" fill=\"none\" stroke=\"#d55e00\"",
            svg_num(l),
            svg_num(y(4.0)),
            svg_num(l + pw / 2.0),
            svg_num(y(2.0)),
            svg_num(l + pw),
            svg_num(y(1.0))
        );
        assert!(s.contains(&want), "{want} not in\n{s}");
        let dashed = format!(
            "<polyline points=\"{l},{0} {1},{0}\" fill=\"none\" stroke=\"#d55e00\" \
             stroke-width=\"1.5\" stroke-linecap=\"round\" stroke-linejoin=\"round\" \
             stroke-dasharray=\"6 4\"/>",
            svg_num(y(1.0)),
            svg_num(l + pw)
        );
        assert!(s.contains(&dashed), "{dashed} not in\n{s}");
        for t in [
            ">fs: EPE</text>",
            ">10</text>",
            ">40</text>",
            ">160</text>",
            ">visibility (m, log scale)</text>",
        ] {
            assert!(s.contains(t), "{t} not in the SVG");
        }
        // Model 1's marker is a square, in its colour, on each point.
        assert_eq!(s.matches("<rect ").count() - 1, 3);
        // The raster agrees: the curve's colour at its middle point.
        let c = f.raster(1);
        let (mx, my) = (l + pw / 2.0, y(2.0));
        assert_eq!(c.get(mx as i64, my as i64), Some(PALETTE_1));
    }

    const PALETTE_1: figures::Rgb = figures::PALETTE[1];

    fn svg_num(v: f64) -> String {
        figures::svg::num(v)
    }
}
