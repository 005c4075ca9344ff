//! Float images in [0, 1] read from and written to PNG (8/16-bit), JPEG and WebP.
//!
//! Pixels are kept interleaved, row-major, one `f32` per channel. Grey inputs stay one-channel
//! and 16-bit inputs remember their depth, so fogging a dataset writes files of the same kind
//! as it read. Alpha is dropped (SceneFlow's sample ships RGBA with alpha 255 everywhere).

use crate::atomic::write_atomic;
use crate::error::{IoError, Result};
use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use image::{DynamicImage, ExtendedColorType, ImageEncoder};
use std::path::Path;

/// Sample depth of the file an image came from (and is written back as, for PNG).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum BitDepth {
    /// 8 bits per sample: 8-bit PNG, JPEG, WebP.
    Eight,
    /// 16-bit PNG (grey or RGB, with or without alpha).
    Sixteen,
}

/// A float image: `channels` is 1 (grey) or 3 (RGB), values nominally in [0, 1].
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Number of columns, in pixels.
    pub width: usize,
    /// Number of rows, in pixels.
    pub height: usize,
    /// 1 (grey) or 3 (RGB).
    pub channels: usize,
    /// Depth a PNG is written back at; 8 for images made in memory.
    pub bit_depth: BitDepth,
    /// Interleaved, row-major, `width * height * channels` values.
    pub data: Vec<f32>,
}

/// ITU-R BT.601 luma weights, the ones OpenCV's `cvtColor(…, RGB2GRAY)` uses.
pub const LUMA: [f32; 3] = [0.299, 0.587, 0.114];

impl Image {
    /// A black image.
    pub fn new(width: usize, height: usize, channels: usize) -> Self {
        assert!(channels == 1 || channels == 3, "channels must be 1 or 3");
        Image {
            width,
            height,
            channels,
            bit_depth: BitDepth::Eight,
            data: vec![0.0; width * height * channels],
        }
    }

    /// An 8-bit image of interleaved row-major `data`; panics unless it holds
    /// `width * height * channels` values and `channels` is 1 or 3.
    pub fn from_vec(width: usize, height: usize, channels: usize, data: Vec<f32>) -> Self {
        assert_eq!(data.len(), width * height * channels);
        assert!(channels == 1 || channels == 3, "channels must be 1 or 3");
        Image {
            width,
            height,
            channels,
            bit_depth: BitDepth::Eight,
            data,
        }
    }

    /// An empty image with the same size, channels and depth (no pixel data).
    pub fn clone_meta(&self) -> Image {
        Image {
            width: self.width,
            height: self.height,
            channels: self.channels,
            bit_depth: self.bit_depth,
            data: Vec::new(),
        }
    }

    /// `width * height`, whatever the channel count.
    pub fn len_pixels(&self) -> usize {
        self.width * self.height
    }

    /// Row `y` as a slice of `width * channels` values.
    pub fn row(&self, y: usize) -> &[f32] {
        let n = self.width * self.channels;
        &self.data[y * n..(y + 1) * n]
    }

    /// Channel `c` of pixel (x, y).
    pub fn at(&self, x: usize, y: usize, c: usize) -> f32 {
        self.data[(y * self.width + x) * self.channels + c]
    }

    /// The luma of every pixel (a copy for grey images).
    pub fn to_gray(&self) -> Vec<f32> {
        if self.channels == 1 {
            return self.data.clone();
        }
        self.data
            .chunks_exact(3)
            .map(|p| LUMA[0] * p[0] + LUMA[1] * p[1] + LUMA[2] * p[2])
            .collect()
    }

    /// The picture as 8-bit RGB bytes, interleaved ([`quantize8`]; grey is replicated), as an
    /// 8-bit encoder or an 8-bit algorithm takes it.
    pub fn to_rgb8(&self) -> Vec<u8> {
        if self.channels == 3 {
            return self.data.iter().map(|&v| quantize8(v)).collect();
        }
        self.data.iter().flat_map(|&v| [quantize8(v); 3]).collect()
    }

    /// An RGB image from 8-bit interleaved bytes (`v / 255`, as the decoders convert).
    pub fn from_rgb8(width: usize, height: usize, rgb: &[u8]) -> Image {
        Image::from_vec(
            width,
            height,
            3,
            rgb.iter().map(|&v| f32::from(v) / 255.0).collect(),
        )
    }

    /// The same picture with three channels (grey is replicated).
    pub fn to_rgb(&self) -> Image {
        if self.channels == 3 {
            return self.clone();
        }
        let data = self.data.iter().flat_map(|&v| [v, v, v]).collect();
        Image {
            width: self.width,
            height: self.height,
            channels: 3,
            bit_depth: self.bit_depth,
            data,
        }
    }
}

/// 8-bit quantisation used by every writer: `round(clamp(v, 0, 1) * 255)`, halves away from zero.
#[inline]
pub fn quantize8(v: f32) -> u8 {
    round_half_up(v.clamp(0.0, 1.0) * 255.0) as u8
}

/// 16-bit quantisation: `round(clamp(v, 0, 1) * 65535)`.
#[inline]
pub fn quantize16(v: f32) -> u16 {
    round_half_up(v.clamp(0.0, 1.0) * 65535.0) as u16
}

/// `x.round()` for 0 ≤ x < 2²⁴ (and 0 for NaN), without the `roundf` call that baseline x86-64
/// makes for `f32::round`, so quantising loops vectorise. Exact: `x − trunc(x)` has no
/// rounding error in that range (Sterbenz), so comparing it with ½ is comparing x's fraction.
#[inline]
fn round_half_up(x: f32) -> u32 {
    // Through i32: SSE2 converts f32 to i32 in one instruction but has no unsigned form.
    let i = x as i32; // NaN casts to 0
    (if x - i as f32 >= 0.5 { i + 1 } else { i }) as u32
}

/// Reads a PNG, JPEG or WebP file (format from its content).
pub fn read_image(path: &Path) -> Result<Image> {
    let bytes = crate::bounded::read_file(path).map_err(|e| IoError::open(path, e))?;
    decode_image(path, &bytes)
}

/// Pixels an encoded byte may stand for: above what any real image reaches (deflate is at most
/// 1032:1, and a 1-bit PNG packs 8 pixels a byte; a flat JPEG block costs a few bits), far below
/// a crafted header's claim (775 bytes of JPEG announcing 16724×19012, which decoded to 20 GB of
/// float buffers).
const MAX_PIXELS_PER_BYTE: u64 = 8 * 1100;

/// Checks an encoded image's announced size against its length and the free memory (as
/// 32-bit floats, how fogbench holds images) before it is decoded.
pub(crate) fn check_announced_size(path: &Path, bytes: &[u8]) -> Result<()> {
    let Ok((w, h)) = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|_| ())
        .and_then(|r| r.into_dimensions().map_err(|_| ()))
    else {
        // The decoder itself will say what is wrong.
        return Ok(());
    };
    let pixels = u64::from(w) * u64::from(h);
    let limit = (bytes.len() as u64)
        .saturating_mul(MAX_PIXELS_PER_BYTE)
        .saturating_add(1 << 20);
    if pixels > limit {
        return Err(IoError::Image {
            path: path.to_path_buf(),
            reason: format!(
                "announces {w}x{h} pixels, more than {} bytes of image data can encode",
                bytes.len()
            ),
        });
    }
    crate::memory::ensure_fits(
        pixels.saturating_mul(3 * 4 * 2),
        &path.display().to_string(),
    )
}

/// Decodes an encoded image held in memory; `path` only names it in errors.
pub fn decode_image(path: &Path, bytes: &[u8]) -> Result<Image> {
    check_announced_size(path, bytes)?;
    let reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| IoError::ImageDecode {
            path: path.to_path_buf(),
            source: image::ImageError::IoError(e),
        })?;
    if reader.format().is_none() {
        return Err(IoError::Image {
            path: path.to_path_buf(),
            reason: "unrecognised image format".into(),
        });
    }
    // The JPEG decoder fills the rows of a stream cut short with grey and reports success;
    // a cut file is an error here, as a cut PNG already is.
    if reader.format() == Some(image::ImageFormat::Jpeg) && !jpeg_is_complete(bytes) {
        return Err(IoError::Image {
            path: path.to_path_buf(),
            reason: "truncated JPEG: the data ends before the end-of-image marker (FF D9)".into(),
        });
    }
    let img = reader.decode().map_err(|e| IoError::ImageDecode {
        path: path.to_path_buf(),
        source: e,
    })?;
    Ok(from_dynamic(img))
}

/// Whether a JPEG stream reaches its end-of-image marker after its first scan. Marker segments
/// are walked up to the first start-of-scan (so that an EXIF thumbnail's own EOI does not
/// count); inside entropy-coded data a 0xFF byte is always followed by 0x00 or a restart
/// marker, so an `FF D9` after the scan header can only be the real end. Bytes after it (camera
/// trailers) are allowed.
fn jpeg_is_complete(b: &[u8]) -> bool {
    if b.len() < 4 || b[0] != 0xFF || b[1] != 0xD8 {
        return false;
    }
    let mut i = 2;
    loop {
        // Fill bytes (0xFF) may precede a marker.
        while i < b.len() && b[i] == 0xFF {
            i += 1;
        }
        let Some(&m) = b.get(i) else { return false };
        i += 1;
        match m {
            0xD9 => return false, // an image that ends before any scan
            0x01 | 0xD0..=0xD7 => continue,
            _ => {}
        }
        let Some(len) = b
            .get(i..i + 2)
            .map(|l| usize::from(u16::from_be_bytes([l[0], l[1]])))
        else {
            return false;
        };
        i += len;
        if m == 0xDA {
            break;
        }
        if i > b.len() {
            return false;
        }
    }
    b.get(i..)
        .is_some_and(|rest| rest.windows(2).any(|w| w == [0xFF, 0xD9]))
}

fn from_dynamic(img: DynamicImage) -> Image {
    let (w, h) = (img.width() as usize, img.height() as usize);
    // Division (not multiplication by a reciprocal) so that `v / 255` is exactly the float a
    // reference implementation computes; the 8-bit case goes through a table.
    let lut: [f32; 256] = std::array::from_fn(|i| i as f32 / 255.0);
    let s8 = |v: u8| lut[v as usize];
    let s16 = |v: u16| f32::from(v) / 65535.0;
    let (channels, bit_depth, data): (usize, BitDepth, Vec<f32>) = match img {
        DynamicImage::ImageLuma8(b) => (
            1,
            BitDepth::Eight,
            b.as_raw().iter().map(|&v| s8(v)).collect(),
        ),
        DynamicImage::ImageLumaA8(b) => {
            (1, BitDepth::Eight, b.pixels().map(|p| s8(p.0[0])).collect())
        }
        DynamicImage::ImageLuma16(b) => (1, BitDepth::Sixteen, b.iter().map(|&v| s16(v)).collect()),
        DynamicImage::ImageLumaA16(b) => (
            1,
            BitDepth::Sixteen,
            b.pixels().map(|p| s16(p.0[0])).collect(),
        ),
        DynamicImage::ImageRgb8(b) => (
            3,
            BitDepth::Eight,
            b.as_raw().iter().map(|&v| s8(v)).collect(),
        ),
        DynamicImage::ImageRgba8(b) => {
            let raw = b.into_raw();
            let mut v = Vec::with_capacity(w * h * 3);
            for p in raw.chunks_exact(4) {
                v.extend_from_slice(&[s8(p[0]), s8(p[1]), s8(p[2])]);
            }
            (3, BitDepth::Eight, v)
        }
        DynamicImage::ImageRgb16(b) => (3, BitDepth::Sixteen, b.iter().map(|&v| s16(v)).collect()),
        DynamicImage::ImageRgba16(b) => (
            3,
            BitDepth::Sixteen,
            b.pixels()
                .flat_map(|p| [p.0[0], p.0[1], p.0[2]])
                .map(s16)
                .collect(),
        ),
        other => (3, BitDepth::Eight, other.to_rgb32f().into_raw()),
    };
    Image {
        width: w,
        height: h,
        channels,
        bit_depth,
        data,
    }
}

/// The encodings an image can be written in, chosen from the file extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    /// `.png`, 8- or 16-bit as the image's `bit_depth` says.
    Png,
    /// `.jpg` / `.jpeg`, 8-bit, quality 95.
    Jpeg,
    /// `.webp`, 8-bit lossless (grey written as RGB).
    WebpLossless,
}

impl ImageFormat {
    /// The format an extension names (case-insensitive); any other is an error.
    pub fn from_path(path: &Path) -> Result<Self> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        match ext.as_str() {
            "png" => Ok(ImageFormat::Png),
            "jpg" | "jpeg" => Ok(ImageFormat::Jpeg),
            "webp" => Ok(ImageFormat::WebpLossless),
            _ => Err(IoError::UnknownFormat {
                path: path.to_path_buf(),
                ext,
            }),
        }
    }
}

/// Encodes `img` in memory: PNG keeps 16-bit depth, JPEG (quality 95) and WebP (lossless) are 8-bit.
pub fn encode_image(img: &Image, format: ImageFormat) -> std::io::Result<Vec<u8>> {
    let mut out = Vec::with_capacity(img.data.len());
    let (w, h) = (img.width as u32, img.height as u32);
    let err = std::io::Error::other;
    match format {
        ImageFormat::Png if img.bit_depth == BitDepth::Sixteen => {
            // The png encoder takes native-endian u16 samples as bytes.
            let native: Vec<u8> = img
                .data
                .iter()
                .flat_map(|&v| quantize16(v).to_ne_bytes())
                .collect();
            let ct = if img.channels == 1 {
                ExtendedColorType::L16
            } else {
                ExtendedColorType::Rgb16
            };
            PngEncoder::new_with_quality(&mut out, CompressionType::Fast, FilterType::Adaptive)
                .write_image(&native, w, h, ct)
                .map_err(err)?;
        }
        _ => {
            let bytes: Vec<u8> = img.data.iter().map(|&v| quantize8(v)).collect();
            let ct = if img.channels == 1 {
                ExtendedColorType::L8
            } else {
                ExtendedColorType::Rgb8
            };
            match format {
                ImageFormat::Png => PngEncoder::new_with_quality(
                    &mut out,
                    CompressionType::Fast,
                    FilterType::Adaptive,
                )
                .write_image(&bytes, w, h, ct)
                .map_err(err)?,
                ImageFormat::Jpeg => {
                    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 95)
                        .write_image(&bytes, w, h, ct)
                        .map_err(err)?;
                }
                ImageFormat::WebpLossless => {
                    let rgb;
                    let (buf, ct) = if img.channels == 1 {
                        // The WebP encoder takes RGB(A) only.
                        rgb = bytes.iter().flat_map(|&v| [v, v, v]).collect::<Vec<u8>>();
                        (&rgb[..], ExtendedColorType::Rgb8)
                    } else {
                        (&bytes[..], ct)
                    };
                    image::codecs::webp::WebPEncoder::new_lossless(&mut out)
                        .write_image(buf, w, h, ct)
                        .map_err(err)?;
                }
            }
        }
    }
    Ok(out)
}

/// Writes `img` atomically in the format its extension names.
pub fn write_image(path: &Path, img: &Image) -> Result<()> {
    let format = ImageFormat::from_path(path)?;
    let bytes = encode_image(img, format).map_err(|e| IoError::write(path, e))?;
    crate::atomic::write_bytes_atomic(path, &bytes)
}

/// Reads an 8-bit mask or label image as raw grey bytes (for noc/occ masks and `obj_map`).
/// Low-bit-depth PNGs are expanded to 0..255 by the decoder (a 1-bit 1 reads as 255).
pub fn read_gray8(path: &Path) -> Result<(usize, usize, Vec<u8>)> {
    let bytes = crate::bounded::read_file(path).map_err(|e| IoError::open(path, e))?;
    check_announced_size(path, &bytes)?;
    let img = image::load_from_memory(&bytes).map_err(|e| IoError::ImageDecode {
        path: path.to_path_buf(),
        source: e,
    })?;
    let g = img.to_luma8();
    Ok((g.width() as usize, g.height() as usize, g.into_raw()))
}

/// Writes an 8-bit RGB picture (visualisations) atomically as PNG.
pub fn write_rgb8_png(path: &Path, width: usize, height: usize, rgb: &[u8]) -> Result<()> {
    assert_eq!(rgb.len(), width * height * 3);
    write_atomic(path, |w| {
        PngEncoder::new_with_quality(w, CompressionType::Default, FilterType::Adaptive)
            .write_image(rgb, width as u32, height as u32, ExtendedColorType::Rgb8)
            .map_err(std::io::Error::other)
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn quantisation_rounds_as_f32_round() {
        let reference8 = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
        let reference16 = |v: f32| (v.clamp(0.0, 1.0) * 65535.0).round() as u16;
        let mut values: Vec<f32> = vec![f32::NAN, -0.0, -1.0, 2.0, f32::INFINITY, 1.0];
        // Every value whose scaled form lies at or near a half: 16 ulps either side.
        for k in 0..=65535u32 {
            for scale in [255.0f32, 65535.0] {
                let half = (k as f32 + 0.5) / scale;
                let mut v = half;
                for _ in 0..16 {
                    v = f32::from_bits(v.to_bits() - 1);
                }
                for _ in 0..33 {
                    values.push(v);
                    v = f32::from_bits(v.to_bits() + 1);
                }
            }
        }
        // And a dense sweep of [0, 1].
        values.extend((0..=1_000_000).map(|i| i as f32 / 1_000_000.0));
        for v in values {
            assert_eq!(quantize8(v), reference8(v), "{v:e}");
            assert_eq!(quantize16(v), reference16(v), "{v:e}");
        }
    }

    use super::*;

    #[test]
    fn quantisation_rounds_half_away_from_zero_and_clamps() {
        assert_eq!(quantize8(0.5 / 255.0), 1);
        assert_eq!(quantize8(0.49 / 255.0), 0);
        assert_eq!(quantize8(254.5 / 255.0), 255);
        assert_eq!(quantize8(-3.0), 0);
        assert_eq!(quantize8(7.0), 255);
        assert_eq!(quantize8(f32::NAN), 0);
        assert_eq!(quantize16(1.0), 65535);
        assert_eq!(quantize16(0.5), 32768);
    }

    fn round_trip(img: &Image, name: &str) -> Image {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join(name);
        write_image(&p, img).unwrap();
        read_image(&p).unwrap()
    }

    #[test]
    fn png_8_and_16_bit_round_trip_exactly() {
        let mut img = Image::new(5, 3, 3);
        for (i, v) in img.data.iter_mut().enumerate() {
            *v = (i * 17 % 256) as f32 / 255.0;
        }
        assert_eq!(round_trip(&img, "a.png"), img);
        let mut g16 = Image::new(4, 2, 1);
        g16.bit_depth = BitDepth::Sixteen;
        for (i, v) in g16.data.iter_mut().enumerate() {
            *v = (i as f32 * 8191.0) / 65535.0;
        }
        let back = round_trip(&g16, "g16.png");
        assert_eq!(back.bit_depth, BitDepth::Sixteen);
        assert_eq!(back.channels, 1);
        for (a, b) in back.data.iter().zip(&g16.data) {
            assert_eq!(quantize16(*a), quantize16(*b));
        }
    }

    #[test]
    fn webp_is_lossless_and_jpeg_is_close() {
        let mut img = Image::new(16, 8, 3);
        for (i, v) in img.data.iter_mut().enumerate() {
            *v = ((i / 3) % 16) as f32 / 15.0;
        }
        assert_eq!(round_trip(&img, "a.webp"), img);
        let j = round_trip(&img, "a.jpg");
        let err = j
            .data
            .iter()
            .zip(&img.data)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f32::max);
        assert!(err < 0.2, "jpeg error {err}");
    }

    #[test]
    fn truncated_png_is_an_error_naming_the_file() {
        let mut img = Image::new(32, 32, 3);
        img.data
            .iter_mut()
            .enumerate()
            .for_each(|(i, v)| *v = (i % 7) as f32 / 7.0);
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.png");
        write_image(&p, &img).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        std::fs::write(&p, &bytes[..bytes.len() / 2]).unwrap();
        let e = read_image(&p).unwrap_err().to_string();
        assert!(e.contains("t.png"), "{e}");
        std::fs::write(&p, b"not an image at all").unwrap();
        assert!(read_image(&p).is_err());
    }

    #[test]
    fn truncated_jpeg_is_an_error_naming_the_file() {
        let img = Image::from_vec(
            64,
            48,
            3,
            (0..64 * 48 * 3).map(|i| (i % 251) as f32 / 255.0).collect(),
        );
        let bytes = encode_image(&img, ImageFormat::Jpeg).unwrap();
        assert!(jpeg_is_complete(&bytes));
        let p = Path::new("cut.jpg");
        assert!(decode_image(p, &bytes).is_ok());
        let mut trailer = bytes.clone();
        trailer.extend_from_slice(b"camera trailer");
        assert!(
            decode_image(p, &trailer).is_ok(),
            "bytes after EOI are allowed"
        );
        for keep in [bytes.len() - 2, bytes.len() * 2 / 3, bytes.len() / 2] {
            let e = decode_image(p, &bytes[..keep]).unwrap_err().to_string();
            assert!(e.contains("cut.jpg") && e.contains("truncated JPEG"), "{e}");
        }
    }

    #[test]
    fn rgb8_bytes_quantise_replicate_grey_and_come_back() {
        let grey = Image::from_vec(2, 1, 1, vec![0.0, 0.5]);
        assert_eq!(grey.to_rgb8(), vec![0, 0, 0, 128, 128, 128]);
        let back = Image::from_rgb8(2, 1, &grey.to_rgb8());
        assert_eq!((back.channels, back.data[3]), (3, 128.0 / 255.0));
    }

    #[test]
    fn gray_conversion_uses_bt601() {
        let img = Image::from_vec(1, 1, 3, vec![1.0, 0.0, 0.0]);
        assert!((img.to_gray()[0] - 0.299).abs() < 1e-7);
        assert_eq!(img.to_rgb().data, vec![1.0, 0.0, 0.0]);
        let g = Image::from_vec(1, 1, 1, vec![0.25]);
        assert_eq!(g.to_rgb().data, vec![0.25; 3]);
    }
}
