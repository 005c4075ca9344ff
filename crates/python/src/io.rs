//! `fogbench.io`: the file readers fogbench itself uses, for arrays that agree with the CLI.

use crate::arrays;
use crate::error::py_err;
use pyo3::prelude::*;
use stereo_io::DispFormat;

/// An image file (PNG 8/16-bit, JPEG, WebP) as `uint8` or `uint16`, H×W or H×W×3.
#[pyfunction]
pub fn read_image<'py>(py: Python<'py>, path: std::path::PathBuf) -> PyResult<Bound<'py, PyAny>> {
    let img = py.detach(|| stereo_io::read_image(&path)).map_err(py_err)?;
    let pixel = match img.bit_depth {
        stereo_io::image::BitDepth::Eight => arrays::PixelType::U8,
        stereo_io::image::BitDepth::Sixteen => arrays::PixelType::U16,
    };
    let flat = img.channels == 1;
    arrays::image_out(py, img, pixel, flat)
}

/// A disparity file (PFM, KITTI PNG, Middlebury 2006 PNG, .npy, .exr) as H×W `float32`,
/// NaN where unknown.
#[pyfunction]
#[pyo3(signature = (path, format=None))]
pub fn read_disparity<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
    format: Option<&str>,
) -> PyResult<Bound<'py, PyAny>> {
    let format = format
        .map(DispFormat::parse)
        .transpose()
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    let d = py
        .detach(|| stereo_io::read_disparity(&path, format))
        .map_err(py_err)?;
    arrays::map_out(py, d.width, d.height, d.data)
}
