//! Fogging one stereo pair consistently: each view with its own depth, the same fog field,
//! the same airlight.

use crate::error::{FogError, Result};
use crate::params::{FogOptions, FogParams};
use crate::render::{apply_fog, fog_view_homogeneous, fog_view_homogeneous_u8};
use crate::transmission::{ViewGeometry, depth_map, transmission};
use crate::warp::warp_left_to_right;
use stereo_io::{Calibration, DisparityMap, Image};

/// Where the right view's disparity came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RightDisparity {
    /// The dataset's (or a densified) right-view map.
    Given,
    /// The left map forward-warped to the right view.
    Warped,
}

/// A stereo pair to fog, with its ground truth and calibration.
pub struct PairInput<'a> {
    /// Clean left view; its size is the pair's.
    pub left: &'a Image,
    /// Clean right view, the left one's size.
    pub right: &'a Image,
    /// Left-view disparity in pixels, the left image's size; invalid pixels follow the sky policy.
    pub disp_left: &'a DisparityMap,
    /// Right-view disparity; `None` forward-warps `disp_left` to the right view.
    pub disp_right: Option<&'a DisparityMap>,
    /// Focal length, baseline and `doffs` turn both maps into depth; the principal point aims
    /// the viewing rays (ray distance, height and noise profiles).
    pub calib: &'a Calibration,
}

/// Both views fogged, with the transmission each was fogged with.
pub struct FoggedPair {
    /// Fogged left view, the clean one's size and channels.
    pub left: Image,
    /// Fogged right view, the clean one's size and channels.
    pub right: Image,
    /// Transmission T (0–1) of each left-view pixel, row-major.
    pub t_left: Vec<f32>,
    /// Transmission T (0–1) of each right-view pixel, row-major.
    pub t_right: Vec<f32>,
    /// Whether the right view's depth came from a given or a warped map.
    pub right_source: RightDisparity,
}

fn size_err(what: &str, a: (usize, usize), b: (usize, usize)) -> FogError {
    FogError::InvalidParameter(format!(
        "size mismatch: left image is {}x{} but {what} is {}x{}",
        a.0, a.1, b.0, b.1
    ))
}

/// Transmission of one view, smoothed by the guided filter on its clean image if asked.
pub fn view_transmission(
    clean: &Image,
    disp: &DisparityMap,
    geo: &ViewGeometry,
    params: &FogParams,
    opts: &FogOptions,
    salt: u64,
) -> Vec<f32> {
    let z = depth_map(disp, geo, opts.sky);
    let t = transmission(&z, geo, params.beta, opts, salt);
    match opts.guided {
        None => t,
        Some((r, eps)) => {
            let (w, h) = (clean.width, clean.height);
            let g = if clean.channels == 3 {
                imgproc::guided_filter_color(&clean.data, &t, w, h, r, eps)
            } else {
                imgproc::guided_filter_gray(&clean.data, &t, w, h, r, eps)
            };
            g.into_iter().map(|v| v.clamp(0.0, 1.0)).collect()
        }
    }
}

/// Fogs one view: the fused single-pass kernel for the default protocol, the general path
/// (depth, transmission, optional guided filter, blend) for everything else.
pub fn fog_view(
    clean: &Image,
    disp: &DisparityMap,
    geo: &ViewGeometry,
    params: &FogParams,
    opts: &FogOptions,
    salt: u64,
) -> (Image, Vec<f32>) {
    if opts.one_pass() {
        return fog_view_homogeneous(
            clean,
            disp,
            geo,
            params.beta,
            params.airlight,
            opts.sky,
            opts.distance,
        );
    }
    let t = view_transmission(clean, disp, geo, params, opts, salt);
    (apply_fog(clean, &t, params.airlight, opts.linear), t)
}

/// Checks the pair's sizes and gives the right view's disparity (the given one, or the left
/// one forward-warped).
fn right_disparity<'a>(
    size: (usize, usize),
    right_size: (usize, usize),
    dl: &'a DisparityMap,
    dr: Option<&'a DisparityMap>,
) -> Result<(std::borrow::Cow<'a, DisparityMap>, RightDisparity)> {
    if right_size != size {
        return Err(size_err("the right image", size, right_size));
    }
    if (dl.width, dl.height) != size {
        return Err(size_err("the left disparity", size, (dl.width, dl.height)));
    }
    Ok(match dr {
        Some(d) => {
            if (d.width, d.height) != size {
                return Err(size_err("the right disparity", size, (d.width, d.height)));
            }
            (std::borrow::Cow::Borrowed(d), RightDisparity::Given)
        }
        None => (
            std::borrow::Cow::Owned(warp_left_to_right(dl)),
            RightDisparity::Warped,
        ),
    })
}

/// Fogs both views. `salt` seeds the heterogeneous fog field (shared by both views).
pub fn fog_pair(
    input: &PairInput,
    params: &FogParams,
    opts: &FogOptions,
    salt: u64,
) -> Result<FoggedPair> {
    params.validate()?;
    input.calib.validate()?;
    let (l, r) = (input.left, input.right);
    let size = (l.width, l.height);
    let (dr, right_source) =
        right_disparity(size, (r.width, r.height), input.disp_left, input.disp_right)?;
    let dl = input.disp_left;
    let gl = ViewGeometry::left(input.calib, size.0, size.1);
    let gr = ViewGeometry::right(input.calib, size.0, size.1);
    let ((left, t_left), (right, t_right)) = rayon::join(
        || fog_view(l, dl, &gl, params, opts, salt),
        || fog_view(r, &dr, &gr, params, opts, salt),
    );
    Ok(FoggedPair {
        left,
        right,
        t_left,
        t_right,
        right_source,
    })
}

/// An 8-bit pair fogged.
pub struct FoggedPair8 {
    /// Fogged left view, interleaved 8-bit rows with the input's channels.
    pub left: Vec<u8>,
    /// Fogged right view, interleaved 8-bit rows with the input's channels.
    pub right: Vec<u8>,
    /// Transmission T (0–1) of each left-view pixel, row-major.
    pub t_left: Vec<f32>,
    /// Transmission T (0–1) of each right-view pixel, row-major.
    pub t_right: Vec<f32>,
    /// Whether the right view's depth came from a given or a warped map.
    pub right_source: RightDisparity,
}

/// 8-bit views (interleaved rows, `channels` 1 or 3, the disparity maps' size) fogged straight
/// to 8-bit: the bytes [`fog_pair`] and the PNG writers' `quantize8` give, without the float
/// images, when the one-pass kernel serves `opts` ([`FogOptions::one_pass`]); `None` when it
/// does not (the caller takes the float path).
#[allow(clippy::too_many_arguments)]
pub fn fog_pair_u8(
    left: &[u8],
    right: &[u8],
    channels: usize,
    disp_left: &DisparityMap,
    disp_right: Option<&DisparityMap>,
    calib: &Calibration,
    params: &FogParams,
    opts: &FogOptions,
) -> Result<Option<FoggedPair8>> {
    if !opts.one_pass() {
        return Ok(None);
    }
    params.validate()?;
    calib.validate()?;
    let size = (disp_left.width, disp_left.height);
    let n = size.0 * size.1 * channels;
    if !(channels == 1 || channels == 3) || left.len() != n || right.len() != n {
        return Err(FogError::InvalidParameter(format!(
            "8-bit views of {} and {} values for a {}x{} disparity map with {channels} channel(s)",
            left.len(),
            right.len(),
            size.0,
            size.1
        )));
    }
    let (dr, right_source) = right_disparity(size, size, disp_left, disp_right)?;
    let gl = ViewGeometry::left(calib, size.0, size.1);
    let gr = ViewGeometry::right(calib, size.0, size.1);
    let view = |src: &[u8], d: &DisparityMap, g: &ViewGeometry| {
        fog_view_homogeneous_u8(
            src,
            channels,
            d,
            g,
            params.beta,
            params.airlight,
            opts.sky,
            opts.distance,
        )
    };
    let ((left, t_left), (right, t_right)) =
        rayon::join(|| view(left, disp_left, &gl), || view(right, &dr, &gr));
    Ok(Some(FoggedPair8 {
        left,
        right,
        t_left,
        t_right,
        right_source,
    }))
}
