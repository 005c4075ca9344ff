//! Image filters that several fogbench crates need: box means, guided filters (grey and colour
//! guide, He et al. 2010), square min filters (erosion, for dark channels), exact
//! nearest-valid-pixel filling by Euclidean distance transform, and the KITTI devkit's
//! background interpolation of invalid pixels along rows (`background`: the fill the devkit
//! applies to sparse predictions, and fogsynth's densifier), and resampling to another size
//! (`resize`: antialiased bilinear for images, nearest for disparity).
//!
//! All work on row-major `f32` planes of a given width and height and run in parallel over
//! rows. This crate knows nothing about files or datasets; the KITTI fill is the one stereo
//! convention it holds (a disparity row is a plane row like any other).
#![warn(missing_docs)]

pub mod boxfilter;
pub mod guided;
pub mod minfilter;
pub mod nearest;
pub mod resize;

pub use boxfilter::box_mean;
pub use guided::{guided_filter_color, guided_filter_gray};
pub use minfilter::min_filter;
pub use nearest::{nearest_fill, nearest_indices};
pub use resize::{resize_bilinear, resize_nearest};

pub mod background;
pub use background::{fill_row_background, kitti_interpolate_background};
