//! fogbench's figures: a small RGB canvas with bitmap text, "nice" axes and a line chart, each
//! drawing encoded as PNG with the same bytes on every machine (no font files, no system
//! libraries). The benchmark runner's robustness curves and the training curves are drawn here.
//! It is not a plotting library: no log axes beyond what those figures need, no legends outside
//! the chart.

pub mod axis;
pub mod canvas;
pub mod lines;

pub use axis::{PALETTE, fmt_tick, nice_axis};
pub use canvas::{Canvas, Rgb};
pub use lines::{Chart, Series};
