//! Disparity maps with explicit validity, and every file encoding researchers exchange them in.
//!
//! Internally an invalid pixel is NaN. On disk each format keeps its own convention:
//!
//! | format | extension | invalid | notes |
//! |---|---|---|---|
//! | PFM | `.pfm` | `+inf` (Middlebury) | NaN in a PFM is rejected: it is ambiguous |
//! | KITTI | `.png` | `0` | uint16, `d = v / 256`, written `max(round(d·256), 1)` |
//! | Middlebury 2006 | `.png` with `mb2006:S` | `0` | uint8, `d = v / S` |
//! | NumPy | `.npy` | NaN | float32 (read also f64/u8/u16) |
//! | OpenEXR | `.exr` | NaN | float32 channel `Z` |

use crate::atomic::write_bytes_atomic;
use crate::error::{IoError, Result};
use crate::formats::{exr_disp, npy, pfm};
use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use image::{ExtendedColorType, ImageEncoder};
use std::path::Path;

/// A dense disparity map in pixels (positive: `left(x) = right(x − d)`), NaN where invalid.
#[derive(Clone, Debug, PartialEq)]
pub struct DisparityMap {
    /// Number of columns, in pixels.
    pub width: usize,
    /// Number of rows, in pixels.
    pub height: usize,
    /// Row-major, `width * height` values.
    pub data: Vec<f32>,
}

impl DisparityMap {
    /// A map with every pixel invalid (NaN).
    pub fn new_invalid(width: usize, height: usize) -> Self {
        DisparityMap {
            width,
            height,
            data: vec![f32::NAN; width * height],
        }
    }

    /// Wraps row-major `data`; panics unless it holds `width * height` values.
    pub fn from_vec(width: usize, height: usize, data: Vec<f32>) -> Self {
        assert_eq!(data.len(), width * height);
        DisparityMap {
            width,
            height,
            data,
        }
    }

    /// Disparity at column `x`, row `y` (NaN if invalid).
    pub fn at(&self, x: usize, y: usize) -> f32 {
        self.data[y * self.width + x]
    }

    /// Row `y`, `width` values.
    pub fn row(&self, y: usize) -> &[f32] {
        &self.data[y * self.width..(y + 1) * self.width]
    }

    /// Fails when no pixel is valid: a ground truth like that scores 0 % error over 0 pixels,
    /// fogs to white and densifies to nothing, so every consumer refuses it by name.
    pub fn ensure_any_valid(&self, path: &Path) -> Result<()> {
        if self.data.iter().any(|v| v.is_finite()) {
            return Ok(());
        }
        Err(IoError::NoValidPixels {
            path: path.to_path_buf(),
            width: self.width,
            height: self.height,
        })
    }

    /// Fraction of finite pixels.
    pub fn valid_fraction(&self) -> f64 {
        if self.data.is_empty() {
            return 0.0;
        }
        self.data.iter().filter(|v| v.is_finite()).count() as f64 / self.data.len() as f64
    }

    /// Smallest and largest finite value, or `None` if nothing is valid.
    pub fn range(&self) -> Option<(f32, f32)> {
        self.data
            .iter()
            .filter(|v| v.is_finite())
            .fold(None, |acc, &v| match acc {
                None => Some((v, v)),
                Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
            })
    }
}

/// How a disparity file is encoded. Chosen from the extension unless named explicitly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DispFormat {
    /// Single-channel float PFM (`Pf`), `+inf` invalid.
    Pfm,
    /// KITTI uint16 PNG, `d = v / 256`, 0 invalid.
    KittiPng,
    /// uint16 PNG with another scale, `d = v / scale`, 0 invalid (DrivingStereo's full-size
    /// maps: 128).
    Png16 {
        /// Stored units per pixel of disparity, positive.
        scale: f32,
    },
    /// Middlebury 2006 uint8 PNG, `d = v / scale`, 0 invalid.
    Middlebury2006 {
        /// Stored units per pixel of disparity; the layout uses the size factor (1 full, 2 half,
        /// 3 third size).
        scale: f32,
    },
    /// NumPy `.npy`, float32 written (float64, uint8, uint16 read too), NaN invalid.
    Npy,
    /// OpenEXR float32, written as channel `Z` (read from `Z`, `Y`, `R`, `disparity` or the only
    /// channel); NaN or ±inf invalid.
    Exr,
}

impl DispFormat {
    /// The format an extension implies (`.png` means KITTI's uint16 encoding).
    pub fn from_path(path: &Path) -> Result<Self> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        match ext.as_str() {
            "pfm" => Ok(DispFormat::Pfm),
            "png" => Ok(DispFormat::KittiPng),
            "npy" => Ok(DispFormat::Npy),
            "exr" => Ok(DispFormat::Exr),
            _ => Err(IoError::UnknownFormat {
                path: path.to_path_buf(),
                ext,
            }),
        }
    }

    /// Parses a format name: `pfm`, `kitti`, `png16:S`, `mb2006:S`, `npy`, `exr`.
    pub fn parse(s: &str) -> std::result::Result<Self, crate::error::ParseError> {
        use crate::error::ParseError;
        match s {
            "pfm" => Ok(DispFormat::Pfm),
            "kitti" | "png" => Ok(DispFormat::KittiPng),
            "npy" => Ok(DispFormat::Npy),
            "exr" => Ok(DispFormat::Exr),
            _ => {
                if let Some(scale) = s.strip_prefix("png16:") {
                    return match scale.parse::<f32>() {
                        Ok(v) if v > 0.0 && v.is_finite() => Ok(DispFormat::Png16 { scale: v }),
                        _ => Err(ParseError::Png16Scale(scale.to_string())),
                    };
                }
                if let Some(scale) = s.strip_prefix("mb2006:") {
                    let scale: f32 = scale
                        .parse()
                        .map_err(|_| ParseError::Mb2006ScaleSyntax(scale.to_string()))?;
                    if scale > 0.0 && scale.is_finite() {
                        return Ok(DispFormat::Middlebury2006 { scale });
                    }
                    return Err(ParseError::Mb2006Scale(scale));
                }
                Err(ParseError::UnknownDispFormat(s.to_string()))
            }
        }
    }

    /// The extension files of this format carry.
    pub fn extension(self) -> &'static str {
        match self {
            DispFormat::Pfm => "pfm",
            DispFormat::KittiPng | DispFormat::Png16 { .. } | DispFormat::Middlebury2006 { .. } => {
                "png"
            }
            DispFormat::Npy => "npy",
            DispFormat::Exr => "exr",
        }
    }
}

fn bad(path: &Path, reason: impl Into<String>) -> IoError {
    IoError::Disparity {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

/// Reads a disparity map; `format` overrides the extension.
pub fn read_disparity(path: &Path, format: Option<DispFormat>) -> Result<DisparityMap> {
    let format = match format {
        Some(f) => f,
        None => DispFormat::from_path(path)?,
    };
    match format {
        DispFormat::Pfm => {
            let p = pfm::read(path)?;
            if p.channels != 1 {
                // A colour `PF` file is an image or a flow field, not a disparity map; taking
                // one channel of it would score the wrong quantity without a word.
                return Err(bad(
                    path,
                    format!(
                        "a {}-channel PFM (`PF`) is not a disparity map; disparities are 1-channel `Pf` files",
                        p.channels
                    ),
                ));
            }
            let mut data = p.data;
            for (i, v) in data.iter_mut().enumerate() {
                if v.is_nan() {
                    return Err(bad(
                        path,
                        format!(
                            "NaN at x={}, y={}: PFM disparities mark invalid pixels with +inf",
                            i % p.width,
                            i / p.width
                        ),
                    ));
                }
                if v.is_infinite() {
                    *v = f32::NAN;
                }
            }
            Ok(DisparityMap::from_vec(p.width, p.height, data))
        }
        DispFormat::KittiPng | DispFormat::Png16 { .. } => {
            let scale = match format {
                DispFormat::Png16 { scale } => scale,
                _ => 256.0,
            };
            let (w, h, vals, bits) = read_png_u16(path)?;
            if bits != 16 {
                return Err(bad(
                    path,
                    format!(
                        "uint16 disparity PNGs are 16-bit (value/{scale}), this one is {bits}-bit; \
                         an 8-bit map would be read {scale} times too small (give its format explicitly \
                         if it is a Middlebury 2006 map)"
                    ),
                ));
            }
            let data = vals
                .into_iter()
                .map(|v| {
                    if v == 0 {
                        f32::NAN
                    } else {
                        f32::from(v) / scale
                    }
                })
                .collect();
            Ok(DisparityMap::from_vec(w, h, data))
        }
        DispFormat::Middlebury2006 { scale } => {
            let (w, h, vals, _) = read_png_u16(path)?;
            let data = vals
                .into_iter()
                .map(|v| {
                    if v == 0 {
                        f32::NAN
                    } else {
                        f32::from(v) / scale
                    }
                })
                .collect();
            Ok(DisparityMap::from_vec(w, h, data))
        }
        DispFormat::Npy => {
            let n = npy::read(path)?;
            Ok(DisparityMap::from_vec(
                n.width,
                n.height,
                finite_or_nan(n.data),
            ))
        }
        DispFormat::Exr => {
            let (w, h, d) = exr_disp::read_exr(path)?;
            Ok(DisparityMap::from_vec(w, h, finite_or_nan(d)))
        }
    }
}

fn finite_or_nan(mut d: Vec<f32>) -> Vec<f32> {
    d.iter_mut()
        .filter(|v| v.is_infinite())
        .for_each(|v| *v = f32::NAN);
    d
}

/// Reads a single-channel PNG as raw integer samples (8- or 16-bit), with its bit depth.
fn read_png_u16(path: &Path) -> Result<(usize, usize, Vec<u16>, u8)> {
    let bytes = crate::bounded::read_file(path).map_err(|e| IoError::open(path, e))?;
    crate::image::check_announced_size(path, &bytes)?;
    let img =
        image::load_from_memory_with_format(&bytes, image::ImageFormat::Png).map_err(|e| {
            IoError::ImageDecode {
                path: path.to_path_buf(),
                source: e,
            }
        })?;
    let (w, h) = (img.width() as usize, img.height() as usize);
    let (vals, bits) = match img {
        image::DynamicImage::ImageLuma16(b) => (b.into_raw(), 16),
        image::DynamicImage::ImageLuma8(b) => {
            (b.into_raw().into_iter().map(u16::from).collect(), 8)
        }
        other => {
            return Err(bad(
                path,
                format!(
                    "disparity PNG must be single-channel, found {:?}",
                    other.color()
                ),
            ));
        }
    };
    Ok((w, h, vals, bits))
}

/// Integer PNG formats cannot hold every disparity: a value past the largest code would be
/// written saturated and still read back as valid, so it is refused instead.
fn check_png_range(
    map: &DisparityMap,
    scale: f32,
    max_code: f32,
    what: &str,
) -> std::io::Result<()> {
    let limit = max_code / scale;
    match map
        .data
        .iter()
        .position(|&d| d.is_finite() && (d * scale).round() > max_code)
    {
        None => Ok(()),
        Some(i) => Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "disparity {} at x={}, y={} exceeds what a {what} holds ({limit:.3} px); write PFM, .npy or EXR instead",
                map.data[i],
                i % map.width.max(1),
                i / map.width.max(1)
            ),
        )),
    }
}

/// Encodes `map` in `format` in memory.
pub fn encode_disparity(map: &DisparityMap, format: DispFormat) -> std::io::Result<Vec<u8>> {
    let err = std::io::Error::other;
    let (w, h) = (map.width as u32, map.height as u32);
    Ok(match format {
        DispFormat::Pfm => {
            let d: Vec<f32> = map
                .data
                .iter()
                .map(|&v| if v.is_finite() { v } else { f32::INFINITY })
                .collect();
            pfm::encode_gray(map.width, map.height, &d)
        }
        DispFormat::KittiPng | DispFormat::Png16 { .. } => {
            let scale = match format {
                DispFormat::Png16 { scale } => scale,
                _ => 256.0,
            };
            let what = match format {
                DispFormat::Png16 { .. } => "uint16 disparity PNG",
                _ => "KITTI uint16 PNG",
            };
            check_png_range(map, scale, 65535.0, what)?;
            let vals: Vec<u8> = map
                .data
                .iter()
                .map(|&d| {
                    if d.is_finite() && d >= 0.0 {
                        (d * scale).round().clamp(1.0, 65535.0) as u16
                    } else {
                        0
                    }
                })
                .flat_map(u16::to_ne_bytes)
                .collect();
            let mut out = Vec::new();
            PngEncoder::new_with_quality(&mut out, CompressionType::Fast, FilterType::Adaptive)
                .write_image(&vals, w, h, ExtendedColorType::L16)
                .map_err(err)?;
            out
        }
        DispFormat::Middlebury2006 { scale } => {
            check_png_range(map, scale, 255.0, "Middlebury 2006 8-bit PNG")?;
            let vals: Vec<u8> = map
                .data
                .iter()
                .map(|&d| {
                    if d.is_finite() && d >= 0.0 {
                        (d * scale).round().clamp(1.0, 255.0) as u8
                    } else {
                        0
                    }
                })
                .collect();
            let mut out = Vec::new();
            PngEncoder::new_with_quality(&mut out, CompressionType::Fast, FilterType::Adaptive)
                .write_image(&vals, w, h, ExtendedColorType::L8)
                .map_err(err)?;
            out
        }
        DispFormat::Npy => npy::encode_f32(map.width, map.height, &map.data),
        DispFormat::Exr => unreachable!("EXR is written through exr_disp::encode"),
    })
}

/// Writes `map` atomically; `format` overrides the extension.
pub fn write_disparity(path: &Path, map: &DisparityMap, format: Option<DispFormat>) -> Result<()> {
    let format = match format {
        Some(f) => f,
        None => DispFormat::from_path(path)?,
    };
    write_disparity_bytes(path, map, format).map(|_| ())
}

/// Writes `map` in `format` and returns the bytes written (for hashing).
pub fn write_disparity_bytes(
    path: &Path,
    map: &DisparityMap,
    format: DispFormat,
) -> Result<Vec<u8>> {
    let bytes = if format == DispFormat::Exr {
        exr_disp::encode(path, map.width, map.height, &map.data)?
    } else {
        encode_disparity(map, format).map_err(|e| IoError::write(path, e))?
    };
    write_bytes_atomic(path, &bytes)?;
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> DisparityMap {
        DisparityMap::from_vec(
            4,
            3,
            vec![
                0.0,
                1.5,
                2.25,
                f32::NAN,
                100.0,
                255.99,
                0.00390625,
                7.0,
                f32::NAN,
                33.3,
                12.0,
                64.5,
            ],
        )
    }

    fn same(a: &DisparityMap, b: &DisparityMap, tol: f32) {
        assert_eq!((a.width, a.height), (b.width, b.height));
        for (x, y) in a.data.iter().zip(&b.data) {
            assert_eq!(x.is_nan(), y.is_nan(), "{x} vs {y}");
            if x.is_finite() {
                assert!((x - y).abs() <= tol, "{x} vs {y}");
            }
        }
    }

    #[test]
    fn every_format_round_trips() {
        let dir = tempfile::tempdir().unwrap();
        let m = sample();
        for (name, tol) in [("a.pfm", 0.0), ("a.npy", 0.0), ("a.exr", 0.0)] {
            let p = dir.path().join(name);
            write_disparity(&p, &m, None).unwrap();
            same(&read_disparity(&p, None).unwrap(), &m, tol);
        }
        // KITTI: quantised to 1/256, zero disparity becomes the smallest valid code.
        let p = dir.path().join("k.png");
        write_disparity(&p, &m, None).unwrap();
        let k = read_disparity(&p, None).unwrap();
        assert_eq!(k.data[0], 1.0 / 256.0);
        same(
            &DisparityMap::from_vec(4, 3, k.data[1..].iter().copied().chain([0.0]).collect()),
            &DisparityMap::from_vec(4, 3, m.data[1..].iter().copied().chain([0.0]).collect()),
            0.5 / 256.0,
        );
        // Middlebury 2006 with scale 2: half-pixel steps; values above 127.5 px do not fit
        // and are refused (saturated, they would read back as valid wrong disparities).
        let f = DispFormat::parse("mb2006:2").unwrap();
        let p = dir.path().join("m.png");
        let e = write_disparity(&p, &m, Some(f)).unwrap_err().to_string();
        assert!(e.contains("m.png") && e.contains("255.99"), "{e}");
        assert!(!p.exists());
        let fits = DisparityMap::from_vec(
            4,
            3,
            m.data
                .iter()
                .map(|&v| if v > 127.5 { 127.5 } else { v })
                .collect(),
        );
        write_disparity(&p, &fits, Some(f)).unwrap();
        let mb = read_disparity(&p, Some(f)).unwrap();
        assert_eq!(mb.data[1], 1.5);
        assert_eq!(mb.data[4], 100.0);
        assert_eq!(mb.data[5], 127.5);
        assert!(mb.data[3].is_nan());
        // KITTI's range ends at 65535/256 px.
        let over = DisparityMap::from_vec(1, 1, vec![256.0]);
        let e = write_disparity(&dir.path().join("o.png"), &over, None).unwrap_err();
        assert!(e.to_string().contains("255.996"), "{e}");
    }

    #[test]
    fn nan_in_pfm_is_rejected_but_inf_is_invalid() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("n.pfm");
        std::fs::write(&p, pfm::encode_gray(2, 1, &[1.0, f32::NAN])).unwrap();
        let e = read_disparity(&p, None).unwrap_err().to_string();
        assert!(e.contains("n.pfm") && e.contains("x=1, y=0"), "{e}");
        std::fs::write(&p, pfm::encode_gray(2, 1, &[1.0, f32::INFINITY])).unwrap();
        let d = read_disparity(&p, None).unwrap();
        assert!(d.data[1].is_nan());
        assert_eq!(d.valid_fraction(), 0.5);
        assert_eq!(d.range(), Some((1.0, 1.0)));
    }

    #[test]
    fn png16_keeps_its_own_scale() {
        // DrivingStereo's full-size maps: v = 128·d. Read as KITTI's ÷ 256 they would halve.
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("full.png");
        let m = DisparityMap::from_vec(3, 1, vec![10.5, f32::NAN, 400.0]);
        let f = DispFormat::Png16 { scale: 128.0 };
        write_disparity(&p, &m, Some(f)).unwrap();
        same(&read_disparity(&p, Some(f)).unwrap(), &m, 1.0 / 256.0);
        let k = read_disparity(&p, Some(DispFormat::KittiPng)).unwrap();
        assert_eq!(k.data[0], 10.5 / 2.0);
        // 400 px fits at ÷ 128 (≤ 511.99) but not at ÷ 256.
        let e = write_disparity(&p, &m, Some(DispFormat::KittiPng)).unwrap_err();
        assert!(e.to_string().contains("KITTI"), "{e}");
        assert_eq!(DispFormat::parse("png16:128"), Ok(f));
        assert!(DispFormat::parse("png16:0").is_err());
    }

    #[test]
    fn format_names_parse() {
        assert_eq!(DispFormat::parse("kitti"), Ok(DispFormat::KittiPng));
        assert!(DispFormat::parse("mb2006:0").is_err());
        assert!(DispFormat::parse("tiff").is_err());
        assert!(DispFormat::from_path(Path::new("x.tif")).is_err());
    }
}
