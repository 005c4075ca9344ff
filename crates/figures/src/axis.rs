//! Axis ticks: "nice" ranges, tick labels and the grid and tick marks every chart draws.

use crate::figure::Figure;
use crate::font::{Anchor, cap_height};
use crate::style::{GRID, INK, TICK};

pub use crate::style::PALETTE;

/// A "nice" upper bound for an axis starting at 0 and its tick step (1, 2, 2.5 or 5 × 10^k).
pub fn nice_axis(max: f64) -> (f64, f64) {
    let max = if max > 0.0 && max.is_finite() {
        max
    } else {
        1.0
    };
    let raw = max / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    ((max / step).ceil() * step, step)
}

/// Horizontal grid lines and labels of a y axis from 0 to `top` every `step`, for a plot whose
/// left edge is `x0`, `width` wide, `py` mapping a value to its y (a pixel centre, so that
/// 1-unit lines stay crisp).
pub fn y_grid(
    f: &mut Figure,
    x0: f64,
    width: f64,
    (top, step): (f64, f64),
    py: &dyn Fn(f64) -> f64,
) {
    let mut y = 0.0;
    while y <= top + 1e-9 {
        let yy = py(y);
        f.line((x0, yy), (x0 + width, yy), 1.0, GRID);
        let baseline = yy + cap_height(TICK) / 2.0;
        f.text(x0 - 6.0, baseline, &fmt_tick(y), TICK, INK, Anchor::End);
        y += step;
    }
}

/// A tick mark below the x axis at `x` (the axis at `y_axis`) and its label.
pub fn x_tick(f: &mut Figure, x: f64, y_axis: f64, label: &str) {
    f.line((x, y_axis), (x, y_axis + 4.0), 1.0, INK);
    f.text(
        x,
        y_axis + 7.0 + cap_height(TICK),
        label,
        TICK,
        INK,
        Anchor::Middle,
    );
}

/// A tick label with no more decimals than it needs.
pub fn fmt_tick(v: f64) -> String {
    if v.fract().abs() < 1e-9 {
        format!("{v:.0}")
    } else if (v * 10.0).fract().abs() < 1e-9 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_are_rounded_up_to_nice_steps() {
        let near = |(a, b): (f64, f64), (c, d): (f64, f64)| {
            assert!(
                (a - c).abs() < 1e-12 && (b - d).abs() < 1e-12,
                "{a},{b} vs {c},{d}"
            );
        };
        near(nice_axis(4.3), (5.0, 1.0));
        near(nice_axis(23.0), (25.0, 5.0));
        near(nice_axis(0.37), (0.4, 0.1));
        near(nice_axis(0.0), (1.0, 0.2));
        assert_eq!(fmt_tick(2.5), "2.5");
        assert_eq!(fmt_tick(20.0), "20");
    }
}
