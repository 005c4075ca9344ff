//! numpy arrays in and out: images (`uint8`, `uint16`, `float32`; H×W or H×W×C), disparity
//! and depth maps (`float32`, `float64`; H×W) and masks (`bool`, any integer: non-zero is true).
//!
//! Contiguous arrays are read in place; others are read through their strides. The library's
//! images are float in [0, 1], so 8- and 16-bit pixels are converted exactly as the file
//! readers convert them (`v / 255`, `v / 65535`), which is what makes `fogbench.fog` agree
//! byte for byte with `fogbench fog` on the same pixels.

use numpy::ndarray::ArrayViewD;
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::{PyMemoryError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use rayon::prelude::*;
use std::borrow::Cow;
use stereo_io::image::{BitDepth, quantize8, quantize16};
use stereo_io::{DisparityMap, Image};

/// The sample type an image came in, which its fogged version goes back out as.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PixelType {
    U8,
    U16,
    F32,
}

/// An image array borrowed from numpy (the borrow keeps it alive and read-only), converted to
/// the library's float image by [`Held::image`] without the GIL.
pub enum Held<'py> {
    U8(PyReadonlyArrayDyn<'py, u8>),
    U16(PyReadonlyArrayDyn<'py, u16>),
    F32(PyReadonlyArrayDyn<'py, f32>),
}

/// Array elements borrowed from numpy: a slice when contiguous, a strided view otherwise.
/// Both can be read with the GIL released (they are `Send`); a Python thread writing the
/// same array meanwhile races with the read, as it would with any numpy C extension.
pub enum Src<'a, T> {
    Slice(&'a [T]),
    Strided(ArrayViewD<'a, T>),
}

impl<T: Copy> Src<'_, T> {
    /// The elements in logical (C) order: borrowed when contiguous, gathered otherwise.
    fn values(&self) -> Cow<'_, [T]> {
        match self {
            Src::Slice(s) => Cow::Borrowed(s),
            Src::Strided(v) => Cow::Owned(v.iter().copied().collect()),
        }
    }
}

/// The pixels of a [`Held`] array.
pub enum Pixels<'a> {
    U8(Src<'a, u8>),
    U16(Src<'a, u16>),
    F32(Src<'a, f32>),
}

/// An image array's pixels and layout.
pub struct ImageView<'a> {
    pub pixels: Pixels<'a>,
    pub width: usize,
    pub height: usize,
    pub channels: usize,
    /// The input was H×W (no channel axis).
    pub flat: bool,
}

fn cow<'a, T: numpy::Element + Copy>(a: &'a PyReadonlyArrayDyn<'_, T>) -> Cow<'a, [T]> {
    match src(a) {
        Src::Slice(s) => Cow::Borrowed(s),
        Src::Strided(v) => Cow::Owned(v.iter().copied().collect()),
    }
}

/// The elements as a slice only when C-contiguous: numpy's `as_slice` also accepts a
/// Fortran-ordered array, whose memory order is not the row-major order read here.
fn src<'a, T: numpy::Element + Copy>(a: &'a PyReadonlyArrayDyn<'_, T>) -> Src<'a, T> {
    match a.as_slice() {
        Ok(s) if a.is_c_contiguous() => Src::Slice(s),
        _ => Src::Strided(a.as_array()),
    }
}

fn values<T: numpy::Element + Copy>(a: &PyReadonlyArrayDyn<'_, T>) -> Vec<T> {
    cow(a).into_owned()
}

/// Converts in place when contiguous, through the strides otherwise.
fn convert<T: numpy::Element + Copy>(
    a: &PyReadonlyArrayDyn<'_, T>,
    f: impl Fn(T) -> f32,
) -> Vec<f32> {
    match src(a) {
        Src::Slice(s) => s.iter().map(|&v| f(v)).collect(),
        Src::Strided(v) => v.iter().map(|&v| f(v)).collect(),
    }
}

/// H, W, C of an image array (C = 1 to 4; alpha is dropped as the file readers drop it).
fn image_shape(shape: &[usize], what: &str) -> PyResult<(usize, usize, usize, bool)> {
    let (h, w, c, flat) = match *shape {
        [h, w] => (h, w, 1, true),
        [h, w, c @ 1..=4] => (h, w, c, false),
        _ => {
            return Err(PyValueError::new_err(format!(
                "{what}: an image is H×W or H×W×C with C = 1 to 4, got shape {shape:?}"
            )));
        }
    };
    if h == 0 || w == 0 {
        return Err(PyValueError::new_err(format!(
            "{what}: empty image (shape {shape:?})"
        )));
    }
    Ok((h, w, c, flat))
}

/// Grey + alpha becomes grey, RGBA becomes RGB.
fn drop_alpha(data: Vec<f32>, c: usize) -> (Vec<f32>, usize) {
    let keep = match c {
        2 => 1,
        4 => 3,
        _ => return (data, c),
    };
    let mut out = Vec::with_capacity(data.len() / c * keep);
    for p in data.chunks_exact(c) {
        out.extend_from_slice(&p[..keep]);
    }
    (out, keep)
}

/// Values per parallel task in conversions.
const CHUNK: usize = 1 << 16;

impl<'a> ImageView<'a> {
    /// Fails with `MemoryError` unless the machine has the memory this view's conversion needs
    /// (a float copy, the fogged float image and its quantised copy): a broadcast array can
    /// claim gigabytes it does not hold. Once per image, before any pixel is read.
    pub fn ensure_fits(&self, what: &str) -> PyResult<()> {
        let bytes = (self.height as u64)
            .saturating_mul(self.width as u64)
            .saturating_mul(self.channels as u64)
            .saturating_mul(12);
        stereo_io::memory::ensure_fits(bytes, what)
            .map_err(|e| PyMemoryError::new_err(e.to_string()))
    }

    /// The pixels as one contiguous 8-bit grey or RGB slice, when they are that.
    pub fn bytes(&self) -> Option<&[u8]> {
        match &self.pixels {
            Pixels::U8(Src::Slice(s)) if self.channels == 1 || self.channels == 3 => Some(s),
            _ => None,
        }
    }

    pub fn pixel(&self) -> PixelType {
        match self.pixels {
            Pixels::U8(_) => PixelType::U8,
            Pixels::U16(_) => PixelType::U16,
            Pixels::F32(_) => PixelType::F32,
        }
    }

    /// The float image, converted exactly as the file readers convert (in parallel); alpha is
    /// dropped as they drop it. Meant to run with the GIL released.
    pub fn image(&self, what: &str) -> PyResult<Image> {
        let data: Vec<f32> = match &self.pixels {
            Pixels::U8(p) => {
                let lut: [f32; 256] = std::array::from_fn(|i| i as f32 / 255.0);
                par_map(&p.values(), |v| lut[v as usize])
            }
            Pixels::U16(p) => par_map(&p.values(), |v| f32::from(v) / 65535.0),
            Pixels::F32(p) => {
                let v = p.values().into_owned();
                if let Some(bad) = v.iter().find(|v| !v.is_finite()) {
                    return Err(PyValueError::new_err(format!(
                        "{what}: float32 pixels must be finite (found {bad})"
                    )));
                }
                v
            }
        };
        let (data, c) = drop_alpha(data, self.channels);
        let mut image = Image::from_vec(self.width, self.height, c, data);
        image.bit_depth = if self.pixel() == PixelType::U16 {
            BitDepth::Sixteen
        } else {
            BitDepth::Eight
        };
        Ok(image)
    }
}

/// `f` over `src` in parallel chunks, as plain slice loops (which vectorise; a collecting
/// parallel iterator pushes element by element).
fn par_map<T: Copy + Sync, U: Copy + Default + Send>(
    src: &[T],
    f: impl Fn(T) -> U + Sync + Send,
) -> Vec<U> {
    let mut out = vec![U::default(); src.len()];
    out.par_chunks_mut(CHUNK)
        .zip(src.par_chunks(CHUNK))
        .for_each(|(d, s)| d.iter_mut().zip(s).for_each(|(d, &s)| *d = f(s)));
    out
}

impl<'py> Held<'py> {
    /// Borrows an image array of `uint8`, `uint16` or `float32` pixels.
    pub fn new(obj: &Bound<'py, PyAny>, what: &str) -> PyResult<Self> {
        if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<u8>>() {
            Ok(Held::U8(a))
        } else if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<u16>>() {
            Ok(Held::U16(a))
        } else if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<f32>>() {
            Ok(Held::F32(a))
        } else {
            Err(PyTypeError::new_err(format!(
                "{what}: expected a numpy array of uint8, uint16 or float32 pixels, got {}",
                describe(obj)
            )))
        }
    }

    /// The pixels and layout, with the shape checked. Reads no pixel.
    pub fn view(&self, what: &str) -> PyResult<ImageView<'_>> {
        let (shape, pixels) = match self {
            Held::U8(a) => (a.shape().to_vec(), Pixels::U8(src(a))),
            Held::U16(a) => (a.shape().to_vec(), Pixels::U16(src(a))),
            Held::F32(a) => (a.shape().to_vec(), Pixels::F32(src(a))),
        };
        let (h, w, c, flat) = image_shape(&shape, what)?;
        Ok(ImageView {
            pixels,
            width: w,
            height: h,
            channels: c,
            flat,
        })
    }
}

/// Quantised pixels ready to become a numpy array (made without the GIL).
pub enum OutPixels {
    U8(Vec<u8>),
    U16(Vec<u16>),
    F32(Vec<f32>),
}

/// An image's pixels in `pixel`'s type: quantised as the PNG writers quantise, in parallel.
pub fn quantise(img: Image, pixel: PixelType) -> (OutPixels, [usize; 3]) {
    let dims = [img.height, img.width, img.channels];
    let out = match pixel {
        PixelType::U8 => OutPixels::U8(par_map(&img.data, quantize8)),
        PixelType::U16 => OutPixels::U16(par_map(&img.data, quantize16)),
        PixelType::F32 => OutPixels::F32(img.data),
    };
    (out, dims)
}

/// Quantised pixels to numpy (the buffer moves, no copy), H×W×C or H×W when `flat`.
pub fn pixels_out<'py>(
    py: Python<'py>,
    (pixels, [h, w, c]): (OutPixels, [usize; 3]),
    flat: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let shape: Vec<usize> = if flat && c == 1 {
        vec![h, w]
    } else {
        vec![h, w, c]
    };
    Ok(match pixels {
        OutPixels::U8(v) => PyArray1::from_vec(py, v).reshape(shape)?.into_any(),
        OutPixels::U16(v) => PyArray1::from_vec(py, v).reshape(shape)?.into_any(),
        OutPixels::F32(v) => PyArray1::from_vec(py, v).reshape(shape)?.into_any(),
    })
}

/// What a Python object is, for error messages.
pub fn describe(obj: &Bound<'_, PyAny>) -> String {
    if let Ok(a) = obj.cast::<numpy::PyUntypedArray>() {
        let dtype = a
            .dtype()
            .str()
            .map_or_else(|_| "?".into(), |s| s.to_string());
        return format!("an array of dtype {dtype} and shape {:?}", a.shape());
    }
    obj.get_type()
        .name()
        .map_or_else(|_| "an object".into(), |n| format!("a {n}"))
}

/// An image back to numpy, in the sample type and rank it came in.
pub fn image_out<'py>(
    py: Python<'py>,
    img: Image,
    pixel: PixelType,
    flat: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let q = py.detach(|| quantise(img, pixel));
    pixels_out(py, q, flat)
}

/// An H×W map of floats (`float32` or `float64`; an H×W×1 array is accepted).
fn map_values(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<(usize, usize, Vec<f32>)> {
    let (shape, data) = if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<f32>>() {
        (a.shape().to_vec(), values(&a))
    } else if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<f64>>() {
        (a.shape().to_vec(), convert(&a, |v| v as f32))
    } else {
        return Err(PyTypeError::new_err(format!(
            "{what}: expected a float32 or float64 numpy array, got {}",
            describe(obj)
        )));
    };
    match *shape {
        [h, w] | [h, w, 1] if h > 0 && w > 0 => Ok((h, w, data)),
        _ => Err(PyValueError::new_err(format!(
            "{what}: expected an H×W map, got shape {shape:?}"
        ))),
    }
}

/// A disparity map: NaN and ±inf are invalid (the file readers' convention), other values are
/// kept as given.
pub fn disparity(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<DisparityMap> {
    let (h, w, mut data) = map_values(obj, what)?;
    for v in &mut data {
        if !v.is_finite() {
            *v = f32::NAN;
        }
    }
    Ok(DisparityMap::from_vec(w, h, data))
}

/// A float map kept exactly as given (metric depth, with 0 where unknown).
pub fn float_map(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<(usize, usize, Vec<f32>)> {
    map_values(obj, what)
}

/// A boolean mask: `bool` or any integer array, non-zero meaning true.
pub fn mask(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<(usize, usize, Vec<bool>)> {
    macro_rules! try_int {
        ($($t:ty),*) => {
            $(if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<$t>>() {
                let v: Vec<bool> = values(&a).into_iter().map(|x| x != 0).collect();
                (a.shape().to_vec(), v)
            } else)* if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<bool>>() {
                (a.shape().to_vec(), values(&a))
            } else {
                return Err(PyTypeError::new_err(format!(
                    "{what}: expected a bool or integer numpy array, got {}",
                    describe(obj)
                )));
            }
        };
    }
    let (shape, data) = try_int!(u8, i8, u16, i16, u32, i32, u64, i64);
    match *shape {
        [h, w] if h > 0 && w > 0 => Ok((h, w, data)),
        _ => Err(PyValueError::new_err(format!(
            "{what}: expected an H×W mask, got shape {shape:?}"
        ))),
    }
}

/// A float map to numpy as H×W `float32` (the buffer moves, no copy).
pub fn map_out<'py>(
    py: Python<'py>,
    width: usize,
    height: usize,
    data: Vec<f32>,
) -> PyResult<Bound<'py, PyAny>> {
    Ok(PyArray1::from_vec(py, data)
        .reshape([height, width])?
        .into_any())
}

/// A mask to numpy as H×W `bool`.
pub fn mask_out<'py>(
    py: Python<'py>,
    width: usize,
    height: usize,
    data: &[bool],
) -> PyResult<Bound<'py, PyAny>> {
    Ok(PyArray1::from_slice(py, data)
        .reshape([height, width])?
        .into_any())
}

/// Fails unless the map is `width`×`height`.
pub fn same_size(what: &str, got: (usize, usize), want: (usize, usize)) -> PyResult<()> {
    if got != want {
        return Err(PyValueError::new_err(format!(
            "{what} is {}x{} but the left image is {}x{}",
            got.0, got.1, want.0, want.1
        )));
    }
    Ok(())
}
