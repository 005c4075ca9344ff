//! A figure as a list of drawing primitives, recorded once and rendered both to a raster
//! [`Canvas`] (for the PNG) and to SVG (for LaTeX and vector editors), so the two never
//! disagree. Coordinates are in figure units (CSS pixels), y down; a raster at `scale` 2 has
//! twice as many pixels each way.

use crate::canvas::{Canvas, Rgb};
use crate::error::FigureError;
use crate::font::Anchor;

/// One drawing primitive.
#[derive(Clone, Debug, PartialEq)]
pub enum Item {
    /// A filled axis-aligned rectangle.
    Rect {
        /// Left edge.
        x: f64,
        /// Top edge.
        y: f64,
        /// Width.
        w: f64,
        /// Height.
        h: f64,
        /// Fill colour.
        fill: Rgb,
    },
    /// An open line through `points`, `width` wide, dashed `(on, off)` when given.
    Path {
        /// The vertices in order.
        points: Vec<(f64, f64)>,
        /// Stroke width.
        width: f64,
        /// Stroke colour.
        color: Rgb,
        /// Dash and gap lengths; `None` draws a solid line.
        dash: Option<(f64, f64)>,
    },
    /// A filled convex polygon (markers).
    Polygon {
        /// The vertices in order, either winding.
        points: Vec<(f64, f64)>,
        /// Fill colour.
        fill: Rgb,
    },
    /// A filled circle (markers).
    Circle {
        /// Centre.
        c: (f64, f64),
        /// Radius.
        r: f64,
        /// Fill colour.
        fill: Rgb,
    },
    /// Text with its baseline at `y`.
    Text {
        /// The anchor point's x.
        x: f64,
        /// The baseline's y.
        y: f64,
        /// The text itself, one line.
        text: String,
        /// Font size in units per em.
        size: f64,
        /// Text colour.
        color: Rgb,
        /// Which end or the middle of the text sits at `x`.
        anchor: Anchor,
    },
    /// An RGB picture, one figure unit per pixel, at an integer position.
    Image {
        /// Left edge.
        x: i64,
        /// Top edge.
        y: i64,
        /// Width in pixels.
        w: usize,
        /// Height in pixels.
        h: usize,
        /// Pixels row by row, 3 bytes (R, G, B) each, `w * h * 3` in all.
        rgb: Vec<u8>,
    },
}

/// A figure: its size, background, the primitives in drawing order, and the raster scale its
/// PNG is written at.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// Width in figure units.
    pub width: usize,
    /// Height in figure units.
    pub height: usize,
    /// The colour under every item.
    pub background: Rgb,
    /// The primitives, later ones drawn over earlier ones.
    pub items: Vec<Item>,
    /// PNG pixels per figure unit (1 keeps pictures pixel for pixel; charts use 2).
    pub scale: usize,
}

/// Splits a polyline into its dashes: `on` units drawn every `on + off`, from the start.
pub(crate) fn dashes(points: &[(f64, f64)], on: f64, off: f64) -> Vec<Vec<(f64, f64)>> {
    let period = on + off;
    if on <= 0.0 || period <= 0.0 {
        return vec![points.to_vec()];
    }
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let mut t = 0.0f64; // distance along the line
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = crate::canvas::len(b.0 - a.0, b.1 - a.1);
        let at = |s: f64| {
            let f = if len > 0.0 { s / len } else { 0.0 };
            (a.0 + (b.0 - a.0) * f, a.1 + (b.1 - a.1) * f)
        };
        let mut s = 0.0;
        while s < len {
            let phase = t.rem_euclid(period);
            let drawing = phase < on;
            let left = if drawing { on - phase } else { period - phase };
            let step = left.min(len - s);
            if drawing {
                if cur.is_empty() {
                    cur.push(at(s));
                }
                cur.push(at(s + step));
            } else if !cur.is_empty() {
                out.push(std::mem::take(&mut cur));
            }
            s += step;
            t += step;
        }
    }
    if cur.len() >= 2 {
        out.push(cur);
    }
    out
}

impl Figure {
    /// An empty figure of `width`×`height` units on `background`, at PNG scale 1.
    pub fn new(width: usize, height: usize, background: Rgb) -> Self {
        Figure {
            width,
            height,
            background,
            items: Vec::new(),
            scale: 1,
        }
    }

    /// A filled rectangle with its top left corner at (x, y).
    pub fn rect(&mut self, x: f64, y: f64, w: f64, h: f64, fill: Rgb) {
        self.items.push(Item::Rect { x, y, w, h, fill });
    }

    /// A solid line from `a` to `b`.
    pub fn line(&mut self, a: (f64, f64), b: (f64, f64), width: f64, color: Rgb) {
        self.path(vec![a, b], width, color, None);
    }

    /// An open line through `points`, dashed `(on, off)` when `dash` is given.
    pub fn path(
        &mut self,
        points: Vec<(f64, f64)>,
        width: f64,
        color: Rgb,
        dash: Option<(f64, f64)>,
    ) {
        self.items.push(Item::Path {
            points,
            width,
            color,
            dash,
        });
    }

    pub(crate) fn polygon(&mut self, points: Vec<(f64, f64)>, fill: Rgb) {
        self.items.push(Item::Polygon { points, fill });
    }

    pub(crate) fn circle(&mut self, c: (f64, f64), r: f64, fill: Rgb) {
        self.items.push(Item::Circle { c, r, fill });
    }

    /// One line of text with its baseline at `y`, placed at `x` by `anchor`.
    pub fn text(&mut self, x: f64, y: f64, text: &str, size: f64, color: Rgb, anchor: Anchor) {
        self.items.push(Item::Text {
            x,
            y,
            text: text.to_string(),
            size,
            color,
            anchor,
        });
    }

    /// A `w`×`h` RGB picture at (x, y); its buffer must hold exactly `w * h * 3` bytes.
    pub fn image(
        &mut self,
        x: i64,
        y: i64,
        w: usize,
        h: usize,
        rgb: Vec<u8>,
    ) -> Result<(), FigureError> {
        if rgb.len() != w * h * 3 {
            return Err(FigureError::ImageSize {
                width: w,
                height: h,
                len: rgb.len(),
            });
        }
        self.items.push(Item::Image { x, y, w, h, rgb });
        Ok(())
    }

    /// The figure drawn at `scale` raster pixels per unit.
    pub fn raster(&self, scale: usize) -> Canvas {
        let k = scale.max(1);
        let s = k as f64;
        let mut c = Canvas::new(self.width * k, self.height * k, self.background);
        let sc = |p: &(f64, f64)| (p.0 * s, p.1 * s);
        for it in &self.items {
            match it {
                Item::Rect { x, y, w, h, fill } => c.rect(x * s, y * s, w * s, h * s, *fill),
                Item::Path {
                    points,
                    width,
                    color,
                    dash,
                } => {
                    let pts: Vec<(f64, f64)> = points.iter().map(sc).collect();
                    match dash {
                        Some((on, off)) => {
                            for d in dashes(&pts, on * s, off * s) {
                                c.polyline(&d, width * s, *color);
                            }
                        }
                        None => c.polyline(&pts, width * s, *color),
                    }
                }
                Item::Polygon { points, fill } => {
                    c.convex(&points.iter().map(sc).collect::<Vec<_>>(), *fill);
                }
                Item::Circle { c: ctr, r, fill } => c.disc(sc(ctr), r * s, *fill),
                Item::Text {
                    x,
                    y,
                    text,
                    size,
                    color,
                    anchor,
                } => {
                    let w = crate::font::text_width(text, *size);
                    let x0 = match anchor {
                        Anchor::Start => *x,
                        Anchor::Middle => x - w / 2.0,
                        Anchor::End => x - w,
                    };
                    c.text(x0 * s, y * s, text, size * s, *color);
                }
                Item::Image { x, y, w, h, rgb } => {
                    c.paste(x * k as i64, y * k as i64, rgb, *w, *h, k);
                }
            }
        }
        c
    }

    /// The PNG at the figure's own scale.
    pub fn png(&self) -> Vec<u8> {
        self.raster(self.scale).png()
    }

    /// The same figure as SVG (see [`crate::svg`]).
    pub fn svg(&self) -> String {
        crate::svg::render(self)
    }

    /// Both files of the figure, by extension: write each beside the other with the same stem.
    pub fn outputs(&self) -> [(&'static str, Vec<u8>); 2] {
        [("png", self.png()), ("svg", self.svg().into_bytes())]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dashes_alternate_along_the_whole_line() {
        let d = dashes(&[(0.0, 0.0), (10.0, 0.0), (10.0, 10.0)], 6.0, 4.0);
        // 0–6 along x, then 10–16 turning the corner onto y.
        assert_eq!(d.len(), 2);
        assert_eq!(d[0], vec![(0.0, 0.0), (6.0, 0.0)]);
        assert_eq!(d[1], vec![(10.0, 0.0), (10.0, 6.0)]);
        let d = dashes(&[(0.0, 0.0), (25.0, 0.0)], 6.0, 4.0);
        assert_eq!(d.len(), 3);
        assert_eq!(d[2], vec![(20.0, 0.0), (25.0, 0.0)]);
    }

    #[test]
    fn images_of_the_wrong_size_are_refused_and_scaled_rasters_grow() {
        let mut f = Figure::new(4, 3, [255; 3]);
        assert!(matches!(
            f.image(0, 0, 2, 2, vec![0; 11]),
            Err(FigureError::ImageSize { len: 11, .. })
        ));
        f.image(1, 1, 2, 1, vec![10, 20, 30, 40, 50, 60]).unwrap();
        let c = f.raster(2);
        assert_eq!((c.width, c.height), (8, 6));
        assert_eq!(c.get(2, 2), Some([10, 20, 30]));
        assert_eq!(c.get(3, 3), Some([10, 20, 30]));
        assert_eq!(c.get(4, 2), Some([40, 50, 60]));
        assert_eq!(c.get(1, 2), Some([255; 3]));
    }
}
