//! File formats for float maps: PFM, NumPy, OpenEXR; the PNG disparity encodings live in
//! [`crate::disparity`].

pub mod archive;
pub mod exr_disp;
pub mod npy;
pub mod pfm;
