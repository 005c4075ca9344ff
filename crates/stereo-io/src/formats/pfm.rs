//! Portable Float Map: `Pf` (1 channel) or `PF` (3 channels), size line, scale line whose sign
//! gives the byte order (negative = little-endian), then rows stored bottom-to-top.
//!
//! Header lines may carry trailing spaces (SceneFlow writes `Pf `, `960 540 `).

use crate::error::{IoError, Result};
use std::path::Path;

/// Raw PFM content: rows top-to-bottom, interleaved channels, values as stored.
#[derive(Debug)]
pub struct Pfm {
    /// Number of columns, in pixels.
    pub width: usize,
    /// Number of rows, in pixels.
    pub height: usize,
    /// 1 (`Pf`) or 3 (`PF`).
    pub channels: usize,
    /// `width * height * channels` values.
    pub data: Vec<f32>,
}

fn bad(path: &Path, reason: impl Into<String>) -> IoError {
    IoError::Pfm {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

/// Splits off one header line (up to and including `\n`), trimmed of surrounding spaces.
fn header_line<'a>(path: &Path, bytes: &'a [u8], pos: &mut usize, what: &str) -> Result<&'a str> {
    let rest = &bytes[*pos..];
    let end = rest
        .iter()
        .take(256)
        .position(|&b| b == b'\n')
        .ok_or_else(|| bad(path, format!("header ends before the {what} line")))?;
    *pos += end + 1;
    std::str::from_utf8(&rest[..end])
        .map(|s| s.trim_matches(|c: char| c == ' ' || c == '\r' || c == '\t'))
        .map_err(|_| bad(path, format!("{what} line is not text")))
}

/// Decodes PFM bytes (`path` only names errors).
pub(crate) fn decode(path: &Path, bytes: &[u8]) -> Result<Pfm> {
    let mut pos = 0;
    let magic = header_line(path, bytes, &mut pos, "magic")?;
    let channels = match magic {
        "Pf" => 1,
        "PF" => 3,
        other => {
            return Err(bad(
                path,
                format!("magic is {other:?}, expected \"Pf\" or \"PF\""),
            ));
        }
    };
    let dims = header_line(path, bytes, &mut pos, "size")?;
    let mut it = dims.split_whitespace();
    let parse_dim = |s: Option<&str>, what: &str| -> Result<usize> {
        s.and_then(|s| s.parse::<usize>().ok())
            .filter(|&v| v > 0)
            .ok_or_else(|| bad(path, format!("size line {dims:?} has no valid {what}")))
    };
    let width = parse_dim(it.next(), "width")?;
    let height = parse_dim(it.next(), "height")?;
    if it.next().is_some() {
        return Err(bad(path, format!("size line {dims:?} has extra fields")));
    }
    let scale_s = header_line(path, bytes, &mut pos, "scale")?;
    let scale: f32 = scale_s
        .parse()
        .map_err(|_| bad(path, format!("scale {scale_s:?} is not a number")))?;
    if scale == 0.0 || !scale.is_finite() {
        return Err(bad(
            path,
            format!("scale {scale_s:?} must be a non-zero finite number"),
        ));
    }
    let little = scale < 0.0;
    let n = width
        .checked_mul(height)
        .and_then(|v| v.checked_mul(channels))
        .ok_or_else(|| bad(path, "size overflows"))?;
    let body = &bytes[pos..];
    let need = n
        .checked_mul(4)
        .ok_or_else(|| bad(path, "size overflows"))?;
    if body.len() != need {
        return Err(bad(
            path,
            format!(
                "{width}x{height}x{channels} needs {need} data bytes, file has {}",
                body.len()
            ),
        ));
    }
    let row = width * channels;
    let mut data = vec![0f32; n];
    for (y_file, chunk) in body.chunks_exact(row * 4).enumerate() {
        let y = height - 1 - y_file;
        let dst = &mut data[y * row..(y + 1) * row];
        for (d, b) in dst.iter_mut().zip(chunk.chunks_exact(4)) {
            let b = [b[0], b[1], b[2], b[3]];
            *d = if little {
                f32::from_le_bytes(b)
            } else {
                f32::from_be_bytes(b)
            };
        }
    }
    Ok(Pfm {
        width,
        height,
        channels,
        data,
    })
}

/// Reads a PFM file of either channel count; infinities are kept as stored.
pub fn read(path: &Path) -> Result<Pfm> {
    let bytes = crate::bounded::read_file(path).map_err(|e| IoError::open(path, e))?;
    decode(path, &bytes)
}

/// Little-endian single-channel PFM (`Pf`, scale −1), rows bottom-to-top.
pub fn encode_gray(width: usize, height: usize, data: &[f32]) -> Vec<u8> {
    assert_eq!(data.len(), width * height);
    let header = format!("Pf\n{width} {height}\n-1.0\n");
    let mut out = Vec::with_capacity(header.len() + data.len() * 4);
    out.extend_from_slice(header.as_bytes());
    for y in (0..height).rev() {
        for &v in &data[y * width..(y + 1) * width] {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_whose_byte_count_overflows_are_refused() {
        // Found by fuzzing (fuzz/regressions/pfm): width x height fits a usize, x 4 bytes
        // does not, and the unchecked product wrapped (a panic with overflow checks).
        for header in [
            "Pf\n988448976298894 8896\n-1\n",
            "Pf\n4 3333333333333333332\n-1\n",
        ] {
            let mut b = header.as_bytes().to_vec();
            b.extend_from_slice(&[0; 8]);
            let e = decode(Path::new("x.pfm"), &b).unwrap_err().to_string();
            assert!(e.contains("x.pfm") && e.contains("overflows"), "{e}");
        }
    }

    #[test]
    fn decodes_big_endian_and_trailing_spaces_bottom_up() {
        // 2x2, big-endian (positive scale); file row 0 is the bottom image row.
        let mut b = b"Pf \n2 2 \n1.0\n".to_vec();
        for v in [1f32, 2.0, 3.0, 4.0] {
            b.extend_from_slice(&v.to_be_bytes());
        }
        let p = decode(Path::new("x.pfm"), &b).unwrap();
        assert_eq!((p.width, p.height, p.channels), (2, 2, 1));
        assert_eq!(p.data, vec![3.0, 4.0, 1.0, 2.0]);
    }

    #[test]
    fn rejects_bad_headers_and_byte_counts() {
        let p = Path::new("bad.pfm");
        for (bytes, needle) in [
            (b"P5\n2 2\n-1\n".to_vec(), "magic"),
            (b"Pf\n2\n-1\n".to_vec(), "height"),
            (b"Pf\n2 2\nabc\n".to_vec(), "scale"),
            (b"Pf\n2 2\n0\n".to_vec(), "non-zero"),
            (
                b"Pf\n2 2\n-1\n\0\0\0\0".to_vec(),
                "needs 16 data bytes, file has 4",
            ),
            (b"Pf".to_vec(), "magic line"),
        ] {
            let e = decode(p, &bytes).expect_err("must fail").to_string();
            assert!(e.contains(needle) && e.contains("bad.pfm"), "{e}");
        }
    }

    #[test]
    fn encode_then_decode_is_identity() {
        let data = vec![0.5, f32::INFINITY, -2.0, 1e-8, 7.25, 3.0];
        let bytes = encode_gray(3, 2, &data);
        let p = decode(Path::new("r.pfm"), &bytes).unwrap();
        assert_eq!(p.data, data);
    }
}
