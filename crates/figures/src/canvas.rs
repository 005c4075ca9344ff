//! The raster side of a figure: an RGB canvas with anti-aliased strokes, fills and text, pasted
//! pictures, and a PNG encoder. Coverage comes from the distance of each pixel centre to the
//! shape (pixel (i, j) spans [i, i+1) × [j, j+1), its centre at (i + 0.5, j + 0.5)), and colours
//! are blended with rounding, so the same drawing gives the same bytes everywhere.

use crate::font;

/// An sRGB colour, one byte per channel, red first.
pub type Rgb = [u8; 3];

/// An RGB raster that strokes, fills, text and pictures are drawn onto.
pub struct Canvas {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Pixels row by row from the top left, 3 bytes (R, G, B) each.
    pub data: Vec<u8>,
}

/// The length of (x, y). `sqrt` is exact in IEEE 754 where `hypot` depends on the platform's
/// maths library, and the pixels must not.
pub(crate) fn len(x: f64, y: f64) -> f64 {
    (x * x + y * y).sqrt()
}

/// Distance from `p` to the segment `a`–`b`.
fn seg_dist(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    len(p.0 - a.0 - t * dx, p.1 - a.1 - t * dy)
}

impl Canvas {
    /// A canvas filled with `fill` (at least 1×1, so that it always encodes).
    pub fn new(width: usize, height: usize, fill: Rgb) -> Self {
        let (width, height) = (width.max(1), height.max(1));
        Canvas {
            width,
            height,
            data: fill.repeat(width * height),
        }
    }

    /// The colour at pixel (x, y), or `None` outside the canvas.
    pub fn get(&self, x: i64, y: i64) -> Option<Rgb> {
        self.index(x, y)
            .map(|i| [self.data[i], self.data[i + 1], self.data[i + 2]])
    }

    fn index(&self, x: i64, y: i64) -> Option<usize> {
        (x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height)
            .then(|| (y as usize * self.width + x as usize) * 3)
    }

    pub(crate) fn set(&mut self, x: i64, y: i64, c: Rgb) {
        if let Some(i) = self.index(x, y) {
            self.data[i..i + 3].copy_from_slice(&c);
        }
    }

    /// Mixes `c` into pixel (x, y) by `alpha` in 0…1.
    pub fn blend(&mut self, x: i64, y: i64, c: Rgb, alpha: f32) {
        let a = alpha.clamp(0.0, 1.0);
        if a <= 0.0 {
            return;
        }
        if let Some(i) = self.index(x, y) {
            for (d, &n) in self.data[i..i + 3].iter_mut().zip(&c) {
                let old = f32::from(*d);
                *d = (old + (f32::from(n) - old) * a).round() as u8;
            }
        }
    }

    /// Pixel bounds of a box, clipped to the canvas: (x0, y0, x1, y1), end exclusive.
    fn clip(&self, x0: f64, y0: f64, x1: f64, y1: f64) -> (i64, i64, i64, i64) {
        (
            x0.floor().max(0.0) as i64,
            y0.floor().max(0.0) as i64,
            x1.ceil().min(self.width as f64) as i64,
            y1.ceil().min(self.height as f64) as i64,
        )
    }

    /// A filled rectangle; fractional edges are blended by the covered fraction.
    pub fn rect(&mut self, x: f64, y: f64, w: f64, h: f64, c: Rgb) {
        let (x0, y0, x1, y1) = self.clip(x, y, x + w, y + h);
        let overlap = |p: i64, lo: f64, hi: f64| ((p + 1) as f64).min(hi) - (p as f64).max(lo);
        for yy in y0..y1 {
            let fy = overlap(yy, y, y + h);
            for xx in x0..x1 {
                self.blend(xx, yy, c, (fy * overlap(xx, x, x + w)) as f32);
            }
        }
    }

    /// A polyline `width` wide with round joins and caps. Each pixel takes the best coverage of
    /// any segment, so joints do not darken where segments overlap.
    pub fn polyline(&mut self, pts: &[(f64, f64)], width: f64, c: Rgb) {
        if pts.is_empty() {
            return;
        }
        let r = width / 2.0;
        let pad = r + 1.0;
        let (mut bx0, mut by0, mut bx1, mut by1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for p in pts {
            (bx0, by0, bx1, by1) = (bx0.min(p.0), by0.min(p.1), bx1.max(p.0), by1.max(p.1));
        }
        let (x0, y0, x1, y1) = self.clip(bx0 - pad, by0 - pad, bx1 + pad, by1 + pad);
        if x1 <= x0 || y1 <= y0 {
            return;
        }
        let bw = (x1 - x0) as usize;
        let mut cov = vec![0f32; bw * (y1 - y0) as usize];
        let segs: Vec<((f64, f64), (f64, f64))> = if pts.len() == 1 {
            vec![(pts[0], pts[0])]
        } else {
            pts.windows(2).map(|w| (w[0], w[1])).collect()
        };
        for (a, b) in segs {
            let (sx0, sy0, sx1, sy1) = self.clip(
                a.0.min(b.0) - pad,
                a.1.min(b.1) - pad,
                a.0.max(b.0) + pad,
                a.1.max(b.1) + pad,
            );
            for yy in sy0.max(y0)..sy1.min(y1) {
                for xx in sx0.max(x0)..sx1.min(x1) {
                    let d = seg_dist((xx as f64 + 0.5, yy as f64 + 0.5), a, b);
                    let v = (r + 0.5 - d).clamp(0.0, 1.0) as f32;
                    let k = (yy - y0) as usize * bw + (xx - x0) as usize;
                    cov[k] = cov[k].max(v);
                }
            }
        }
        for (k, v) in cov.iter().enumerate() {
            let (xx, yy) = (x0 + (k % bw) as i64, y0 + (k / bw) as i64);
            self.blend(xx, yy, c, *v);
        }
    }

    /// A filled convex polygon (either winding): a pixel's coverage is how far its centre lies
    /// inside the nearest edge.
    pub fn convex(&mut self, pts: &[(f64, f64)], c: Rgb) {
        if pts.len() < 3 {
            return;
        }
        let area: f64 = (0..pts.len())
            .map(|i| {
                let (a, b) = (pts[i], pts[(i + 1) % pts.len()]);
                a.0 * b.1 - b.0 * a.1
            })
            .sum();
        let sign = if area < 0.0 { -1.0 } else { 1.0 };
        let edges: Vec<(f64, f64, f64)> = (0..pts.len())
            .filter_map(|i| {
                let (a, b) = (pts[i], pts[(i + 1) % pts.len()]);
                let (dx, dy) = (b.0 - a.0, b.1 - a.1);
                let len = len(dx, dy);
                // Outward normal: (dy, -dx) for a positive (shoelace, y down) area.
                let (nx, ny) = (sign * dy / len, -sign * dx / len);
                (len > 0.0).then_some((nx, ny, -(nx * a.0 + ny * a.1)))
            })
            .collect();
        let (mut bx0, mut by0, mut bx1, mut by1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for p in pts {
            (bx0, by0, bx1, by1) = (bx0.min(p.0), by0.min(p.1), bx1.max(p.0), by1.max(p.1));
        }
        let (x0, y0, x1, y1) = self.clip(bx0 - 1.0, by0 - 1.0, bx1 + 1.0, by1 + 1.0);
        for yy in y0..y1 {
            for xx in x0..x1 {
                let (px, py) = (xx as f64 + 0.5, yy as f64 + 0.5);
                let sd = edges
                    .iter()
                    .map(|(nx, ny, k)| nx * px + ny * py + k)
                    .fold(f64::MIN, f64::max);
                self.blend(xx, yy, c, (0.5 - sd).clamp(0.0, 1.0) as f32);
            }
        }
    }

    /// A filled disc.
    pub fn disc(&mut self, (cx, cy): (f64, f64), r: f64, c: Rgb) {
        let (x0, y0, x1, y1) = self.clip(cx - r - 1.0, cy - r - 1.0, cx + r + 1.0, cy + r + 1.0);
        for yy in y0..y1 {
            for xx in x0..x1 {
                let d = len(xx as f64 + 0.5 - cx, yy as f64 + 0.5 - cy);
                self.blend(xx, yy, c, (r + 0.5 - d).clamp(0.0, 1.0) as f32);
            }
        }
    }

    /// Anti-aliased text in the embedded font with its baseline starting at (x, y).
    pub fn text(&mut self, x: f64, y: f64, s: &str, size: f64, c: Rgb) {
        font::raster(s, x, y, size, &mut |px, py, cov| self.blend(px, py, c, cov));
    }

    /// Pastes an RGB picture of `w`×`h` at (x, y), each pixel `zoom`×`zoom`.
    pub fn paste(&mut self, x: i64, y: i64, rgb: &[u8], w: usize, h: usize, zoom: usize) {
        let zoom = zoom.max(1);
        for yy in 0..h * zoom {
            for xx in 0..w * zoom {
                let i = ((yy / zoom) * w + xx / zoom) * 3;
                if let Some(p) = rgb.get(i..i + 3) {
                    self.set(x + xx as i64, y + yy as i64, [p[0], p[1], p[2]]);
                }
            }
        }
    }

    pub(crate) fn png(&self) -> Vec<u8> {
        let mut out = Vec::new();
        let enc = image::codecs::png::PngEncoder::new(&mut out);
        use image::ImageEncoder;
        // Writing to memory cannot fail for a buffer of width × height pixels (at least 1×1).
        let _ = enc.write_image(
            &self.data,
            self.width as u32,
            self.height as u32,
            image::ExtendedColorType::Rgb8,
        );
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_anti_aliased_with_intermediate_greys() {
        let mut c = Canvas::new(40, 20, [255; 3]);
        c.text(2.0, 15.0, "Ag", 14.0, [0; 3]);
        let greys: Vec<u8> = c.data.chunks(3).map(|p| p[0]).collect();
        assert!(greys.iter().any(|&g| g < 40), "solid stems");
        let mid = greys.iter().filter(|&&g| g > 40 && g < 215).count();
        assert!(mid >= 10, "only {mid} partly covered pixels");
        assert!(c.data.chunks(3).all(|p| p[0] == p[1] && p[1] == p[2]));
    }

    #[test]
    fn lines_reach_both_ends_and_stay_inside() {
        let mut c = Canvas::new(10, 10, [0; 3]);
        c.polyline(&[(1.5, 1.5), (8.5, 5.5)], 1.0, [9; 3]);
        assert_eq!(c.get(1, 1), Some([9; 3]));
        assert_eq!(c.get(8, 5), Some([9; 3]));
        c.polyline(&[(-5.0, -5.0), (20.0, 20.0)], 3.0, [1; 3]);
        assert_eq!(c.data.len(), 300);
        // A 1-pixel horizontal line on pixel centres covers exactly one row.
        let mut c = Canvas::new(10, 5, [255; 3]);
        c.polyline(&[(0.0, 2.5), (10.0, 2.5)], 1.0, [0; 3]);
        assert_eq!(c.get(5, 2), Some([0; 3]));
        assert_eq!((c.get(5, 1), c.get(5, 3)), (Some([255; 3]), Some([255; 3])));
    }

    #[test]
    fn shapes_fill_their_inside_and_blend_their_edges() {
        let mut c = Canvas::new(20, 20, [255; 3]);
        c.convex(
            &[(10.0, 2.0), (18.0, 10.0), (10.0, 18.0), (2.0, 10.0)],
            [0; 3],
        );
        assert_eq!(c.get(10, 10), Some([0; 3]));
        assert_eq!(c.get(1, 1), Some([255; 3]));
        // Reversed winding fills the same.
        let mut d = Canvas::new(20, 20, [255; 3]);
        d.convex(
            &[(2.0, 10.0), (10.0, 18.0), (18.0, 10.0), (10.0, 2.0)],
            [0; 3],
        );
        assert_eq!(c.data, d.data);
        let mut e = Canvas::new(10, 10, [255; 3]);
        e.disc((5.0, 5.0), 3.0, [0; 3]);
        assert_eq!(e.get(4, 4), Some([0; 3]));
        assert!(e.data.chunks(3).any(|p| p[0] > 0 && p[0] < 255));
        let mut f = Canvas::new(4, 1, [255; 3]);
        f.rect(0.5, 0.0, 2.0, 1.0, [0; 3]);
        let row: Vec<u8> = f.data.chunks(3).map(|p| p[0]).collect();
        assert_eq!(row, vec![128, 0, 128, 255]);
    }

    #[test]
    fn png_round_trips() {
        let mut c = Canvas::new(5, 4, [10, 20, 30]);
        c.set(2, 1, [200, 100, 0]);
        let img = image::load_from_memory(&c.png()).unwrap().to_rgb8();
        assert_eq!(img.get_pixel(2, 1).0, [200, 100, 0]);
        assert_eq!(img.get_pixel(0, 0).0, [10, 20, 30]);
    }
}
