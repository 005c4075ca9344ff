//! The one typeface of every figure: a subset of DejaVu Sans embedded in the binary (see
//! `fonts/README.md`), so text measures and rasterizes the same on every machine, with no font
//! lookup. Sizes are CSS pixels per em, as SVG's `font-size` reads them.

use ab_glyph::{Font, FontRef, GlyphId, PxScale, ScaleFont, point};
use std::sync::LazyLock;

/// DejaVu Sans Book, printable ASCII, Latin-1, Greek and the few symbols labels use.
pub static FONT_BYTES: &[u8] = include_bytes!("../fonts/DejaVuSans-subset.ttf");

/// The family the SVG names, with fallbacks that have metrics close to it.
pub const SVG_FAMILY: &str = "'DejaVu Sans', 'Bitstream Vera Sans', Verdana, sans-serif";

static FONT: LazyLock<FontRef<'static>> = LazyLock::new(|| {
    // The bytes are part of the binary and checked by a test; they cannot differ at run time.
    FontRef::try_from_slice(FONT_BYTES).expect("the embedded font parses")
});

/// Where text sits relative to its x coordinate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    /// The text begins at x.
    Start,
    /// The text is centred on x.
    Middle,
    /// The text ends at x.
    End,
}

impl Anchor {
    pub(crate) fn svg(self) -> &'static str {
        match self {
            Anchor::Start => "start",
            Anchor::Middle => "middle",
            Anchor::End => "end",
        }
    }
}

/// ab_glyph scales by the font's ascent-to-descent height; CSS by the em.
fn px_scale(size: f64) -> PxScale {
    let f = &*FONT;
    let em = f.units_per_em().unwrap_or(2048.0);
    PxScale::from((size * f64::from(f.height_unscaled()) / f64::from(em)) as f32)
}

/// The glyph drawn for `ch`: characters outside the subset print as `?`.
fn glyph(ch: char) -> GlyphId {
    let id = FONT.glyph_id(ch);
    if id.0 == 0 { FONT.glyph_id('?') } else { id }
}

/// True when the embedded font has a glyph for `ch`.
pub fn has_glyph(ch: char) -> bool {
    FONT.glyph_id(ch).0 != 0
}

/// Advance width of `s` at `size` (no kerning: the subset has none).
pub fn text_width(s: &str, size: f64) -> f64 {
    let sf = FONT.as_scaled(px_scale(size));
    s.chars().map(|c| f64::from(sf.h_advance(glyph(c)))).sum()
}

/// Height of a capital letter above the baseline at `size`, for centring text on a row.
pub fn cap_height(size: f64) -> f64 {
    // DejaVu Sans: capitals are 1493 units of 2048.
    size * 1493.0 / 2048.0
}

/// Rasterizes `s` with its baseline starting at (x, y), calling `put(x, y, coverage)` for each
/// covered pixel.
pub fn raster(s: &str, x: f64, y: f64, size: f64, put: &mut dyn FnMut(i64, i64, f32)) {
    let scale = px_scale(size);
    let sf = FONT.as_scaled(scale);
    let mut pen = x as f32;
    for c in s.chars() {
        let id = glyph(c);
        let g = id.with_scale_and_position(scale, point(pen, y as f32));
        if let Some(o) = FONT.outline_glyph(g) {
            let b = o.px_bounds();
            let (bx, by) = (b.min.x as i64, b.min.y as i64);
            o.draw(|gx, gy, cov| put(bx + i64::from(gx), by + i64::from(gy), cov));
        }
        pen += sf.h_advance(id);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_font_covers_the_labels() {
        assert!(FontRef::try_from_slice(FONT_BYTES).is_ok());
        for c in "AZaz09 ±×°·µβδτ–…↑↓→≤≥(%)".chars() {
            assert!(has_glyph(c), "{c:?} is missing from the subset");
        }
        assert!(!has_glyph('\u{4e2d}'));
        // DejaVu Sans' digits are 1303/2048 em wide.
        assert!((text_width("00", 20.48) - 26.06).abs() < 0.01);
        assert_eq!(text_width("\u{4e2d}", 12.0), text_width("?", 12.0));
    }
}
