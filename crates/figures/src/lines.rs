//! Line charts on linear axes, side by side in one PNG: the training curves (loss, validation
//! EPE and bad-3 against the step).

use crate::axis::{PALETTE, fmt_tick, nice_axis, y_grid};
use crate::canvas::Canvas;

/// One named line of (x, y) points; non-finite points are skipped.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

/// One panel: a title, an x-axis label and its lines (coloured in order from [`PALETTE`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub series: Vec<Series>,
}

const W: i64 = 420;
const H: i64 = 300;
const ML: i64 = 60;
const MR: i64 = 16;
const MT: i64 = 30;
const MB: i64 = 44;

fn finite(s: &Series) -> impl Iterator<Item = (f64, f64)> + '_ {
    s.points
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
}

/// Draws the charts left to right, each with its legend below it.
pub fn draw(charts: &[Chart]) -> Canvas {
    let rows = charts.iter().map(|c| c.series.len()).max().unwrap_or(0) as i64;
    let total_h = H + 8 + rows * 14 + 8;
    let mut c = Canvas::new(
        (W * charts.len().max(1) as i64) as usize,
        total_h as usize,
        [255; 3],
    );
    for (i, ch) in charts.iter().enumerate() {
        panel(&mut c, i as i64 * W, ch);
    }
    c
}

fn panel(c: &mut Canvas, ox: i64, ch: &Chart) {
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
    let (pw, ph) = (W - ML - MR, H - MT - MB);
    let px = |x: f64| ox + ML + ((x - xmin) / (xmax - xmin) * pw as f64).round() as i64;
    let py = |y: f64| MT + ph - (y.clamp(0.0, ytop) / ytop * ph as f64).round() as i64;
    c.text(ox + ML, 10, &ch.title, 1, [0; 3]);
    y_grid(c, ox + ML, pw, (ytop, ystep), &py);
    let (xtop, xstep) = nice_axis(xmax);
    let mut x = (xmin / xstep).ceil() * xstep;
    while x <= xtop.min(xmax) + 1e-9 {
        let xx = px(x);
        c.line((xx, MT + ph), (xx, MT + ph + 4), 1, [0; 3]);
        let t = fmt_tick(x);
        c.text(
            xx - Canvas::text_width(&t, 1) / 2,
            MT + ph + 8,
            &t,
            1,
            [0; 3],
        );
        x += xstep;
    }
    c.text(
        ox + ML + pw / 2 - Canvas::text_width(&ch.x_label, 1) / 2,
        MT + ph + 24,
        &ch.x_label,
        1,
        [0; 3],
    );
    c.line((ox + ML, MT), (ox + ML, MT + ph), 1, [0; 3]);
    c.line((ox + ML, MT + ph), (ox + ML + pw, MT + ph), 1, [0; 3]);
    for (k, s) in ch.series.iter().enumerate() {
        let col = PALETTE[k % PALETTE.len()];
        let p: Vec<(f64, f64)> = finite(s).collect();
        for w in p.windows(2) {
            c.line((px(w[0].0), py(w[0].1)), (px(w[1].0), py(w[1].1)), 2, col);
        }
        if p.len() < 40 {
            for q in &p {
                c.rect(px(q.0) - 2, py(q.1) - 2, 5, 5, col);
            }
        }
        let ly = H + 8 + k as i64 * 14;
        c.line((ox + ML, ly + 4), (ox + ML + 24, ly + 4), 2, col);
        c.text(ox + ML + 32, ly, &s.label, 1, [0; 3]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_land_where_their_values_say() {
        let ch = Chart {
            title: "t".into(),
            x_label: "step".into(),
            series: vec![Series {
                label: "a".into(),
                points: vec![(0.0, 0.0), (10.0, 5.0), (f64::NAN, 1.0)],
            }],
        };
        let c = draw(&[ch]);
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
}
