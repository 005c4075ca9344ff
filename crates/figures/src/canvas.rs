//! A small RGB canvas for the figures: filled rectangles, thick lines, 8×8 bitmap text
//! (font8x8, public domain), pasted pictures, and a PNG encoder. No font files, no system
//! libraries, and the same drawing gives the same bytes everywhere.

use font8x8::UnicodeFonts;

pub type Rgb = [u8; 3];

pub struct Canvas {
    pub width: usize,
    pub height: usize,
    pub data: Vec<u8>,
}

impl Canvas {
    pub fn new(width: usize, height: usize, fill: Rgb) -> Self {
        let mut data = Vec::with_capacity(width * height * 3);
        for _ in 0..width * height {
            data.extend_from_slice(&fill);
        }
        Canvas {
            width,
            height,
            data,
        }
    }

    pub fn set(&mut self, x: i64, y: i64, c: Rgb) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            let i = (y as usize * self.width + x as usize) * 3;
            self.data[i..i + 3].copy_from_slice(&c);
        }
    }

    pub fn rect(&mut self, x: i64, y: i64, w: i64, h: i64, c: Rgb) {
        for yy in y..y + h {
            for xx in x..x + w {
                self.set(xx, yy, c);
            }
        }
    }

    /// A line `thick` pixels wide (a square brush along Bresenham's path).
    pub fn line(&mut self, (x0, y0): (i64, i64), (x1, y1): (i64, i64), thick: i64, c: Rgb) {
        let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
        let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
        let (mut x, mut y, mut err) = (x0, y0, dx + dy);
        let r = thick / 2;
        loop {
            self.rect(x - r, y - r, thick, thick, c);
            if x == x1 && y == y1 {
                break;
            }
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x += sx;
            }
            if e2 <= dx {
                err += dx;
                y += sy;
            }
        }
    }

    /// Dashes of `on` pixels every `on + off`.
    pub fn dashed(&mut self, a: (i64, i64), b: (i64, i64), c: Rgb, on: i64, off: i64) {
        let len = ((b.0 - a.0) as f64).hypot((b.1 - a.1) as f64).max(1.0);
        let mut t = 0.0;
        while t < len {
            let t1 = (t + on as f64).min(len);
            let p = |t: f64| {
                (
                    a.0 + ((b.0 - a.0) as f64 * t / len).round() as i64,
                    a.1 + ((b.1 - a.1) as f64 * t / len).round() as i64,
                )
            };
            self.line(p(t), p(t1), 1, c);
            t += (on + off) as f64;
        }
    }

    /// Text at (x, y) (top left), each glyph 8×8 pixels times `scale`; unknown characters
    /// print as `?`.
    pub fn text(&mut self, x: i64, y: i64, s: &str, scale: i64, c: Rgb) {
        for (i, ch) in s.chars().enumerate() {
            let glyph = font8x8::BASIC_FONTS
                .get(ch)
                .or_else(|| font8x8::LATIN_FONTS.get(ch))
                .or_else(|| font8x8::GREEK_FONTS.get(ch))
                .or_else(|| font8x8::BASIC_FONTS.get('?'))
                .unwrap_or([0; 8]);
            let gx = x + i as i64 * 8 * scale;
            for (row, bits) in glyph.iter().enumerate() {
                for col in 0..8 {
                    if bits >> col & 1 == 1 {
                        self.rect(gx + col * scale, y + row as i64 * scale, scale, scale, c);
                    }
                }
            }
        }
    }

    /// Width in pixels of `s` at `scale`.
    pub fn text_width(s: &str, scale: i64) -> i64 {
        s.chars().count() as i64 * 8 * scale
    }

    /// Text on a filled box, for labels over pictures.
    pub fn label(&mut self, x: i64, y: i64, s: &str, fg: Rgb, bg: Rgb) {
        self.rect(x, y, Self::text_width(s, 1) + 4, 12, bg);
        self.text(x + 2, y + 2, s, 1, fg);
    }

    /// Pastes an RGB picture of `w`×`h` at (x, y), shrunk by the integer factor `step`.
    pub fn paste(&mut self, x: i64, y: i64, rgb: &[u8], w: usize, h: usize, step: usize) {
        let step = step.max(1);
        for yy in 0..h / step {
            for xx in 0..w / step {
                let i = ((yy * step) * w + xx * step) * 3;
                self.set(
                    x + xx as i64,
                    y + yy as i64,
                    [rgb[i], rgb[i + 1], rgb[i + 2]],
                );
            }
        }
    }

    pub fn png(&self) -> Vec<u8> {
        let mut out = Vec::new();
        let enc = image::codecs::png::PngEncoder::new(&mut out);
        use image::ImageEncoder;
        // Writing to memory cannot fail for a well-formed buffer.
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
    fn text_sets_the_glyph_pixels() {
        let mut c = Canvas::new(16, 8, [0; 3]);
        c.text(0, 0, "I", 1, [255; 3]);
        let lit = c.data.chunks(3).filter(|p| p[0] == 255).count();
        let want: u32 = font8x8::BASIC_FONTS
            .get('I')
            .unwrap()
            .iter()
            .map(|b| b.count_ones())
            .sum();
        assert_eq!(lit as u32, want);
        assert!(want > 0);
    }

    #[test]
    fn lines_reach_both_ends_and_stay_inside() {
        let mut c = Canvas::new(10, 10, [0; 3]);
        c.line((1, 1), (8, 5), 1, [9; 3]);
        assert_eq!(&c.data[(10 + 1) * 3..(10 + 1) * 3 + 3], &[9; 3]);
        assert_eq!(&c.data[(5 * 10 + 8) * 3..(5 * 10 + 8) * 3 + 3], &[9; 3]);
        c.line((-5, -5), (20, 20), 3, [1; 3]);
        assert_eq!(c.data.len(), 300);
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
