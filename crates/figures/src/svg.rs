//! SVG 1.1 output of a [`Figure`]: text stays `<text>` in DejaVu Sans (with fallbacks) so LaTeX
//! and Inkscape keep it as vector text, pictures are embedded PNGs, and every number is written
//! with at most two decimals so the file is byte-identical on every machine.

use crate::canvas::{Canvas, Rgb};
use crate::figure::{Figure, Item};
use crate::font::SVG_FAMILY;
use base64::Engine;
use std::fmt::Write;

/// A coordinate with at most two decimals and no trailing zeros (`-0` prints as `0`).
pub fn num(v: f64) -> String {
    let v = if v.is_finite() { v } else { 0.0 };
    let mut s = format!("{:.2}", (v * 100.0).round() / 100.0);
    if s.contains('.') {
        while s.ends_with('0') {
            s.pop();
        }
        if s.ends_with('.') {
            s.pop();
        }
    }
    if s == "-0" { "0".into() } else { s }
}

fn hex(c: Rgb) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// Text with the five XML specials escaped and control characters (invalid in XML) dropped.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if c.is_control() => {}
            c => out.push(c),
        }
    }
    out
}

fn points(p: &[(f64, f64)]) -> String {
    p.iter()
        .map(|(x, y)| format!("{},{}", num(*x), num(*y)))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The whole document.
pub fn render(f: &Figure) -> String {
    let mut s = String::new();
    // `write!` to a String cannot fail.
    let _ = writeln!(s, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" xmlns:xlink=\"http://www.w3.org/1999/xlink\" \
         version=\"1.1\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">",
        w = f.width,
        h = f.height
    );
    let _ = writeln!(
        s,
        "<rect x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" fill=\"{}\"/>",
        f.width,
        f.height,
        hex(f.background)
    );
    for it in &f.items {
        item(&mut s, it);
    }
    s.push_str("</svg>\n");
    s
}

fn item(s: &mut String, it: &Item) {
    match it {
        Item::Rect { x, y, w, h, fill } => {
            let _ = writeln!(
                s,
                "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\"/>",
                num(*x),
                num(*y),
                num(*w),
                num(*h),
                hex(*fill)
            );
        }
        Item::Path {
            points: p,
            width,
            color,
            dash,
        } => {
            let dash = dash
                .map(|(on, off)| format!(" stroke-dasharray=\"{} {}\"", num(on), num(off)))
                .unwrap_or_default();
            let _ = writeln!(
                s,
                "<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{}\" \
                 stroke-linecap=\"round\" stroke-linejoin=\"round\"{dash}/>",
                points(p),
                hex(*color),
                num(*width)
            );
        }
        Item::Polygon { points: p, fill } => {
            let _ = writeln!(
                s,
                "<polygon points=\"{}\" fill=\"{}\"/>",
                points(p),
                hex(*fill)
            );
        }
        Item::Circle { c, r, fill } => {
            let _ = writeln!(
                s,
                "<circle cx=\"{}\" cy=\"{}\" r=\"{}\" fill=\"{}\"/>",
                num(c.0),
                num(c.1),
                num(*r),
                hex(*fill)
            );
        }
        Item::Text {
            x,
            y,
            text,
            size,
            color,
            anchor,
        } => {
            let _ = writeln!(
                s,
                "<text x=\"{}\" y=\"{}\" font-family=\"{SVG_FAMILY}\" font-size=\"{}\" \
                 fill=\"{}\" text-anchor=\"{}\" xml:space=\"preserve\">{}</text>",
                num(*x),
                num(*y),
                num(*size),
                hex(*color),
                anchor.svg(),
                escape(text)
            );
        }
        Item::Image { x, y, w, h, rgb } => {
            let mut c = Canvas::new(*w, *h, [0; 3]);
            c.paste(0, 0, rgb, *w, *h, 1);
            let b64 = base64::engine::general_purpose::STANDARD.encode(c.png());
            let _ = writeln!(
                s,
                "<image x=\"{x}\" y=\"{y}\" width=\"{w}\" height=\"{h}\" \
                 preserveAspectRatio=\"none\" style=\"image-rendering:pixelated\" \
                 xlink:href=\"data:image/png;base64,{b64}\"/>"
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::font::Anchor;

    #[test]
    fn numbers_are_short_and_fixed() {
        assert_eq!(num(1.0), "1");
        assert_eq!(num(2.5), "2.5");
        assert_eq!(num(1.23456), "1.23");
        assert_eq!(num(-0.001), "0");
        assert_eq!(num(f64::NAN), "0");
        assert_eq!(num(120.0), "120");
        assert_eq!(escape("a<b & \"c\"\u{7}"), "a&lt;b &amp; &quot;c&quot;");
    }

    #[test]
    fn every_primitive_becomes_its_element() {
        let mut f = Figure::new(30, 20, [255; 3]);
        f.rect(1.0, 2.0, 3.0, 4.0, [1, 2, 3]);
        f.path(
            vec![(0.5, 0.5), (10.25, 3.0)],
            2.0,
            [0, 114, 178],
            Some((6.0, 4.0)),
        );
        f.circle((5.0, 5.0), 3.5, [0; 3]);
        f.polygon(vec![(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)], [0; 3]);
        f.text(15.0, 12.0, "β < 1", 12.0, [0; 3], Anchor::Middle);
        f.image(2, 3, 1, 1, vec![9, 9, 9]).unwrap();
        let s = render(&f);
        assert!(s.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg "));
        assert!(s.ends_with("</svg>\n"));
        for want in [
            "viewBox=\"0 0 30 20\"",
            "<rect x=\"1\" y=\"2\" width=\"3\" height=\"4\" fill=\"#010203\"/>",
            "<polyline points=\"0.5,0.5 10.25,3\" fill=\"none\" stroke=\"#0072b2\" \
             stroke-width=\"2\"",
            "stroke-dasharray=\"6 4\"",
            "<circle cx=\"5\" cy=\"5\" r=\"3.5\"",
            "<polygon points=\"0,0 1,0 0,1\"",
            "font-family=\"'DejaVu Sans', 'Bitstream Vera Sans', Verdana, sans-serif\"",
            "text-anchor=\"middle\" xml:space=\"preserve\">β &lt; 1</text>",
            "<image x=\"2\" y=\"3\" width=\"1\" height=\"1\"",
            "xlink:href=\"data:image/png;base64,iVBORw0KGgo",
        ] {
            assert!(s.contains(want), "{want} not in\n{s}");
        }
    }
}
