//! Line charts on linear axes, side by side in one figure: the training curves (loss,
//! validation EPE and bad-3 against the step).

use crate::axis::{fmt_tick, nice_axis, x_tick, y_grid};
use crate::figure::Figure;
use crate::font::{Anchor, cap_height};
use crate::style::{INK, LABEL, TITLE, marker, series_style};

/// One named line of (x, y) points; non-finite points are skipped.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// The name the legend shows.
    pub label: String,
    /// The (x, y) points in drawing order.
    pub points: Vec<(f64, f64)>,
}

/// One panel: a title, an x-axis label and its lines (coloured and marked in order from
/// [`crate::style::PALETTE`] and [`crate::style::MARKERS`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Chart {
    /// The panel's title, above the plot.
    pub title: String,
    /// The label under the x axis.
    pub x_label: String,
    /// The lines, drawn in order.
    pub series: Vec<Series>,
}

const W: i64 = 420;
const H: i64 = 300;
const ML: i64 = 60;
const MR: i64 = 16;
const MT: i64 = 30;
const MB: i64 = 44;
/// Height of a legend row.
const ROW: i64 = 14;
/// Lines with fewer points than this also mark each point.
const MARK_BELOW: usize = 40;

fn finite(s: &Series) -> impl Iterator<Item = (f64, f64)> + '_ {
    s.points
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
}

/// Draws the charts left to right, each with its legend below it; the PNG is at twice the
/// figure's size.
pub fn draw(charts: &[Chart]) -> Figure {
    let rows = charts.iter().map(|c| c.series.len()).max().unwrap_or(0) as i64;
    let total_h = H + 8 + rows * ROW + 8;
    let mut f = Figure::new(
        (W * charts.len().max(1) as i64) as usize,
        total_h as usize,
        [255; 3],
    );
    f.scale = 2;
    for (i, ch) in charts.iter().enumerate() {
        panel(&mut f, (i as i64 * W) as f64, ch);
    }
    f
}

/// A legend entry at row top `y`: a line sample (with the marker when points are marked) and
/// the label.
pub fn legend_entry(f: &mut Figure, x: f64, y: f64, k: usize, label: &str, marked: bool) {
    let (col, m) = series_style(k);
    let mid = y + (ROW as f64) / 2.0;
    f.line((x, mid), (x + 24.0, mid), 2.0, col);
    if marked {
        marker(f, m, (x + 12.0, mid), 3.0, col);
    }
    f.text(
        x + 30.0,
        mid + cap_height(LABEL) / 2.0,
        label,
        LABEL,
        INK,
        Anchor::Start,
    );
}

fn panel(f: &mut Figure, ox: f64, ch: &Chart) {
    let pts: Vec<(f64, f64)> = ch.series.iter().flat_map(finite).collect();
    let (xmin, xmax) = pts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    let (xmin, xmax) = if xmin.is_finite() && xmax > xmin {
        (xmin, xmax)
    } else {
        (0.0, 1.0)
    };
    let ymax = pts.iter().map(|p| p.1).fold(0.0f64, f64::max);
    let (ytop, ystep) = nice_axis(ymax);
    let (pw, ph) = ((W - ML - MR) as f64, (H - MT - MB) as f64);
    let (left, top) = (ox + ML as f64 + 0.5, MT as f64 + 0.5);
    let bottom = top + ph;
    let px = |x: f64| left + (x - xmin) / (xmax - xmin) * pw;
    let py = |y: f64| bottom - y.clamp(0.0, ytop) / ytop * ph;
    f.text(left, MT as f64 - 10.0, &ch.title, TITLE, INK, Anchor::Start);
    y_grid(f, left, pw, (ytop, ystep), &py);
    let (xtop, xstep) = nice_axis(xmax);
    let mut x = (xmin / xstep).ceil() * xstep;
    while x <= xtop.min(xmax) + 1e-9 {
        x_tick(f, px(x), bottom, &fmt_tick(x));
        x += xstep;
    }
    f.text(
        left + pw / 2.0,
        bottom + 36.0,
        &ch.x_label,
        LABEL,
        INK,
        Anchor::Middle,
    );
    f.line((left, top), (left, bottom), 1.0, INK);
    f.line((left, bottom), (left + pw, bottom), 1.0, INK);
    for (k, s) in ch.series.iter().enumerate() {
        let (col, m) = series_style(k);
        let p: Vec<(f64, f64)> = finite(s).map(|q| (px(q.0), py(q.1))).collect();
        if p.len() >= 2 {
            f.path(p.clone(), 2.0, col, None);
        }
        let marked = p.len() < MARK_BELOW;
        if marked {
            for q in &p {
                marker(f, m, *q, 3.0, col);
            }
        }
        let ly = (H + 8 + k as i64 * ROW) as f64;
        legend_entry(f, left, ly, k, &s.label, marked);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::style::PALETTE;

    fn chart() -> Chart {
        Chart {
            title: "t".into(),
            x_label: "step".into(),
            series: vec![Series {
                label: "a".into(),
                points: vec![(0.0, 0.0), (10.0, 5.0), (f64::NAN, 1.0)],
            }],
        }
    }

    #[test]
    fn lines_land_where_their_values_say() {
        let c = draw(&[chart()]).raster(1);
        assert_eq!((c.width, c.height as i64), (W as usize, H + 8 + 14 + 8));
        let at = |x: i64, y: i64| {
            let i = (y as usize * c.width + x as usize) * 3;
            [c.data[i], c.data[i + 1], c.data[i + 2]]
        };
        // y axis 0…5: (0, 0) is the plot's lower-left corner, (10, 5) its upper-right.
        let (pw, ph) = (W - ML - MR, H - MT - MB);
        assert_eq!(at(ML + 1, MT + ph - 1), PALETTE[0]);
        assert_eq!(at(ML + pw - 1, MT + 1), PALETTE[0]);
        // Halfway along x the line is halfway up.
        assert_eq!(at(ML + pw / 2, MT + ph / 2), PALETTE[0]);
        assert_eq!(at(ML + pw / 2, MT + 5), [255; 3]);
    }

    #[test]
    fn the_svg_holds_the_labels_and_the_line_at_its_coordinates() {
        let f = draw(&[chart()]);
        let s = f.svg();
        let (pw, ph) = ((W - ML - MR) as f64, (H - MT - MB) as f64);
        let (x0, y0) = (ML as f64 + 0.5, MT as f64 + 0.5 + ph);
        let want = format!(
            "<polyline points=\"{},{} {},{}\" fill=\"none\" stroke=\"#0072b2\"",
            x0,
            y0,
            x0 + pw,
            y0 - ph
        );
        assert!(s.contains(&want), "{want} not in\n{s}");
        for label in [
            ">t</text>",
            ">step</text>",
            ">a</text>",
            ">4</text>",
            ">10</text>",
        ] {
            assert!(s.contains(label), "{label} not in the SVG");
        }
        // As many opening as closing text tags, and one root.
        assert_eq!(s.matches("<text ").count(), s.matches("</text>").count());
        assert_eq!(s.matches("<svg ").count(), 1);
        // The PNG is the same drawing at twice the size.
        let png = image::load_from_memory(&f.png()).unwrap();
        assert_eq!(
            (png.width(), png.height()),
            (2 * W as u32, 2 * (H + 30) as u32)
        );
    }

    #[test]
    fn two_renders_are_byte_identical() {
        let charts = [chart(), chart()];
        assert_eq!(draw(&charts).png(), draw(&charts).png());
        assert_eq!(draw(&charts).svg(), draw(&charts).svg());
    }
}
