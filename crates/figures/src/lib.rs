//! fogbench's figures: a figure is recorded once as drawing primitives (lines, rectangles,
//! markers, text, pictures) and written both as PNG, through a small anti-aliasing rasterizer,
//! and as SVG with real `<text>` for LaTeX. Text is set in a subset of DejaVu Sans embedded in
//! the binary, colours come from the colour-blind-safe Okabe–Ito palette, and both files have
//! the same bytes on every machine (no font lookup, no system libraries). The benchmark
//! runner's robustness curves, its qualitative grids and the training curves are drawn here.
//! It is not a plotting library: no log axes beyond what those figures need, no legends outside
//! the chart, no file I/O (callers write the bytes where their other outputs go).

#![warn(missing_docs)]

pub mod axis;
pub mod canvas;
pub mod error;
pub mod figure;
pub mod font;
pub mod lines;
pub mod style;
pub mod svg;

pub use axis::{fmt_tick, nice_axis};
pub use canvas::{Canvas, Rgb};
pub use error::FigureError;
pub use figure::{Figure, Item};
pub use font::Anchor;
pub use lines::{Chart, Series};
pub use style::{MARKERS, Marker, PALETTE};
