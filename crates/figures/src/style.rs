//! The look shared by every figure: a colour-blind-safe palette, marker shapes that tell the
//! series apart in greyscale too, and the text sizes.

use crate::canvas::Rgb;
use crate::figure::Figure;

/// Okabe & Ito's colour-blind-safe palette ("Color Universal Design", 2008; also Wong,
/// Nature Methods 8:441, 2011), ordered for lines on white: the yellow, weakest on white,
/// comes last.
pub const PALETTE: [Rgb; 8] = [
    [0, 114, 178],   // blue
    [213, 94, 0],    // vermillion
    [0, 158, 115],   // bluish green
    [204, 121, 167], // reddish purple
    [230, 159, 0],   // orange
    [86, 180, 233],  // sky blue
    [0, 0, 0],       // black
    [240, 228, 66],  // yellow
];

/// Text and axes.
pub const INK: Rgb = [26, 26, 26];
/// Secondary text (notes).
pub const MUTED: Rgb = [96, 96, 96];
/// Grid lines.
pub const GRID: Rgb = [224, 224, 224];

/// Font sizes in figure units (CSS px): tick labels, axis labels and legends, titles.
pub const TICK: f64 = 11.0;
/// Font size of axis labels and legends, in figure units (CSS px).
pub const LABEL: f64 = 12.0;
/// Font size of chart titles, in figure units (CSS px).
pub const TITLE: f64 = 13.0;

/// A marker shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Marker {
    /// A filled disc.
    Circle,
    /// An axis-aligned square.
    Square,
    /// A square turned 45°.
    Diamond,
    /// A triangle pointing up.
    TriangleUp,
    /// A triangle pointing down.
    TriangleDown,
}

/// The shapes in series order, cycling with [`PALETTE`].
pub const MARKERS: [Marker; 5] = [
    Marker::Circle,
    Marker::Square,
    Marker::Diamond,
    Marker::TriangleUp,
    Marker::TriangleDown,
];

/// The colour and marker of series `k`.
pub fn series_style(k: usize) -> (Rgb, Marker) {
    (PALETTE[k % PALETTE.len()], MARKERS[k % MARKERS.len()])
}

/// Draws marker `m` of radius `r` (about half its width) centred on `at`; shapes are sized to
/// look about as large as the circle.
pub fn marker(f: &mut Figure, m: Marker, (x, y): (f64, f64), r: f64, fill: Rgb) {
    match m {
        Marker::Circle => f.circle((x, y), r, fill),
        Marker::Square => {
            let h = r * 0.9;
            f.rect(x - h, y - h, 2.0 * h, 2.0 * h, fill);
        }
        Marker::Diamond => {
            let h = r * 1.25;
            f.polygon(vec![(x, y - h), (x + h, y), (x, y + h), (x - h, y)], fill);
        }
        Marker::TriangleUp | Marker::TriangleDown => {
            let s = if m == Marker::TriangleUp { 1.0 } else { -1.0 };
            let h = r * 1.3;
            f.polygon(
                vec![
                    (x, y - s * h),
                    (x + h * 0.866, y + s * h * 0.5),
                    (x - h * 0.866, y + s * h * 0.5),
                ],
                fill,
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_palette_is_okabe_ito() {
        let hex: Vec<String> = PALETTE
            .iter()
            .map(|c| format!("{:02X}{:02X}{:02X}", c[0], c[1], c[2]))
            .collect();
        assert_eq!(
            hex,
            [
                "0072B2", "D55E00", "009E73", "CC79A7", "E69F00", "56B4E9", "000000", "F0E442"
            ]
        );
        assert_eq!(series_style(9), (PALETTE[1], MARKERS[4]));
    }
}
