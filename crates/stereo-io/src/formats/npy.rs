//! NumPy `.npy` arrays (format versions 1–3): 2-D, or 3-D with a singleton axis, of
//! float32/float64/uint8/uint16, either byte order, C or Fortran order. Written as `<f4`, v1.0.

use crate::error::{IoError, Result};
use std::path::Path;

/// A 2-D array read as an image-sized map: shape (H, W), (1, H, W) or (H, W, 1).
#[derive(Debug)]
pub struct Npy {
    /// Number of columns (W).
    pub width: usize,
    /// Number of rows (H).
    pub height: usize,
    /// Row-major, `width * height` values converted to f32.
    pub data: Vec<f32>,
}

fn bad(path: &Path, reason: impl Into<String>) -> IoError {
    IoError::Npy {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

/// The value of `'key':` in a NumPy header dictionary, as raw text.
fn dict_value<'a>(header: &'a str, key: &str) -> Option<&'a str> {
    let k = header.find(&format!("'{key}'"))?;
    let rest = header[k + key.len() + 2..]
        .trim_start()
        .strip_prefix(':')?
        .trim_start();
    if rest.starts_with('(') {
        rest.find(')').map(|e| &rest[..=e])
    } else if let Some(r) = rest.strip_prefix('\'') {
        r.find('\'').map(|e| &r[..e])
    } else {
        let e = rest.find([',', '}']).unwrap_or(rest.len());
        Some(rest[..e].trim())
    }
}

/// An array of any rank, row-major (C order) whatever the file's order.
#[derive(Debug)]
pub struct NpyArray {
    /// Length of each axis, outermost first, as in NumPy.
    pub shape: Vec<usize>,
    /// Every value (the product of `shape`), converted to f32.
    pub data: Vec<f32>,
}

/// Decodes an array of any rank.
pub fn decode_array(path: &Path, bytes: &[u8]) -> Result<NpyArray> {
    decode_checked(path, bytes, |_| Ok(()))
}

/// Decodes, letting `check` refuse the shape before the body is read.
fn decode_checked(
    path: &Path,
    bytes: &[u8],
    check: impl Fn(&[usize]) -> Result<()>,
) -> Result<NpyArray> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(bad(path, "missing \\x93NUMPY magic"));
    }
    let major = bytes[6];
    let (hlen, start) = match major {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 => {
            if bytes.len() < 12 {
                return Err(bad(path, "truncated header"));
            }
            (
                u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
                12,
            )
        }
        v => return Err(bad(path, format!("unsupported format version {v}"))),
    };
    let header = bytes
        .get(start..start + hlen)
        .ok_or_else(|| bad(path, "truncated header"))?;
    let header = std::str::from_utf8(header).map_err(|_| bad(path, "header is not text"))?;
    let descr = dict_value(header, "descr").ok_or_else(|| bad(path, "header has no 'descr'"))?;
    let fortran = match dict_value(header, "fortran_order") {
        Some("False") => false,
        Some("True") => true,
        _ => return Err(bad(path, "header has no valid 'fortran_order'")),
    };
    let shape_s = dict_value(header, "shape").ok_or_else(|| bad(path, "header has no 'shape'"))?;
    let dims: Vec<usize> = shape_s
        .trim_matches(|c| c == '(' || c == ')')
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(str::parse::<usize>)
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| bad(path, format!("bad shape {shape_s}")))?;
    check(&dims)?;
    let n: usize = dims.iter().product();
    let body = &bytes[start + hlen..];
    let little = !descr.starts_with('>');
    let kind = descr.trim_start_matches(['<', '>', '|', '=']);
    let size = match kind {
        "f4" => 4,
        "f8" => 8,
        "u1" => 1,
        "u2" => 2,
        other => return Err(bad(path, format!("unsupported dtype {other:?}"))),
    };
    let need = n
        .checked_mul(size)
        .ok_or_else(|| bad(path, format!("shape {shape_s} overflows")))?;
    if body.len() != need {
        return Err(bad(
            path,
            format!(
                "shape {shape_s} needs {need} data bytes, file has {}",
                body.len()
            ),
        ));
    }
    let vals: Vec<f32> = body
        .chunks_exact(size)
        .map(|c| match (kind, little) {
            ("f4", true) => f32::from_le_bytes([c[0], c[1], c[2], c[3]]),
            ("f4", false) => f32::from_be_bytes([c[0], c[1], c[2], c[3]]),
            ("f8", le) => {
                let a = [c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]];
                (if le {
                    f64::from_le_bytes(a)
                } else {
                    f64::from_be_bytes(a)
                }) as f32
            }
            ("u1", _) => f32::from(c[0]),
            (_, true) => f32::from(u16::from_le_bytes([c[0], c[1]])),
            (_, false) => f32::from(u16::from_be_bytes([c[0], c[1]])),
        })
        .collect();
    let data = if fortran {
        // Fortran order: the first index varies fastest.
        let rank = dims.len();
        let mut d = vec![0f32; n];
        let mut idx = vec![0usize; rank];
        for &v in &vals {
            let mut off = 0;
            for k in 0..rank {
                off = off * dims[k] + idx[k];
            }
            d[off] = v;
            for k in 0..rank {
                idx[k] += 1;
                if idx[k] < dims[k] {
                    break;
                }
                idx[k] = 0;
            }
        }
        d
    } else {
        vals
    };
    Ok(NpyArray { shape: dims, data })
}

/// Decodes a `.npy` map of shape (H, W), (1, H, W) or (H, W, 1) (`path` only names errors).
pub(crate) fn decode(path: &Path, bytes: &[u8]) -> Result<Npy> {
    let two_d = |d: &[usize]| {
        let ok = d.len() == 2 || (d.len() == 3 && (d[0] == 1 || d[2] == 1));
        if ok {
            Ok(())
        } else {
            Err(bad(
                path,
                format!("shape {d:?} is not a 2-D map (H, W), (1, H, W) or (H, W, 1)"),
            ))
        }
    };
    let a = decode_checked(path, bytes, two_d)?;
    let d = &a.shape;
    let (height, width) = match d.len() {
        2 => (d[0], d[1]),
        3 if d[0] == 1 => (d[1], d[2]),
        3 if d[2] == 1 => (d[0], d[1]),
        _ => {
            return Err(bad(
                path,
                format!("shape {d:?} is not a 2-D map (H, W), (1, H, W) or (H, W, 1)"),
            ));
        }
    };
    Ok(Npy {
        width,
        height,
        data: a.data,
    })
}

/// Reads a `.npy` map file, shaped as [`decode`] takes.
pub(crate) fn read(path: &Path) -> Result<Npy> {
    let bytes = crate::bounded::read_file(path).map_err(|e| IoError::open(path, e))?;
    decode(path, &bytes)
}

/// Encodes a `<f4` C-order (H, W) array, format 1.0, header padded to 64 bytes as NumPy does.
pub fn encode_f32(width: usize, height: usize, data: &[f32]) -> Vec<u8> {
    assert_eq!(data.len(), width * height);
    let mut dict =
        format!("{{'descr': '<f4', 'fortran_order': False, 'shape': ({height}, {width}), }}");
    let total = 10 + dict.len() + 1;
    let pad = (64 - total % 64) % 64;
    dict.push_str(&" ".repeat(pad));
    dict.push('\n');
    let mut out = Vec::with_capacity(10 + dict.len() + data.len() * 4);
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(dict.len() as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    for &v in data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

/// Reads 2-D array `name` (e.g. `arr_0`) from a NumPy `.npz` archive (stored or deflated).
pub fn read_npz(path: &Path, name: &str) -> Result<Npy> {
    decode(path, &npz_entry(path, name)?)
}

/// Reads array `name` of any rank from a `.npz` archive.
pub fn read_npz_array(path: &Path, name: &str) -> Result<NpyArray> {
    decode_array(path, &npz_entry(path, name)?)
}

fn npz_entry(path: &Path, name: &str) -> Result<Vec<u8>> {
    let (file, _) = crate::bounded::open_regular(path).map_err(|e| IoError::open(path, e))?;
    let len = file.metadata().map_err(|e| IoError::open(path, e))?.len();
    let mut zip =
        zip::ZipArchive::new(file).map_err(|e| bad(path, format!("not a .npz archive: {e}")))?;
    let entry = format!("{name}.npy");
    let mut f = zip
        .by_name(&entry)
        .map_err(|_| bad(path, format!("archive has no array {entry:?}")))?;
    let (declared, compressed) = (f.size(), f.compressed_size());
    super::archive::read_entry(&mut f, declared, compressed, len)
        .map_err(|e| bad(path, format!("cannot inflate {entry}: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_is_aligned_and_round_trips() {
        let data = vec![1.0, f32::NAN, 3.5, -4.0, 0.0, 6.0];
        let b = encode_f32(3, 2, &data);
        let hlen = u16::from_le_bytes([b[8], b[9]]) as usize;
        assert_eq!((10 + hlen) % 64, 0);
        assert_eq!(b[10 + hlen - 1], b'\n');
        let n = decode(Path::new("a.npy"), &b).unwrap();
        assert_eq!((n.width, n.height), (3, 2));
        assert!(n.data[1].is_nan());
        assert_eq!(n.data[2], 3.5);
    }

    #[test]
    fn reads_fortran_order_big_endian_f8() {
        let header = "{'descr': '>f8', 'fortran_order': True, 'shape': (2, 3), }";
        let mut b = b"\x93NUMPY\x01\x00".to_vec();
        b.extend_from_slice(&(header.len() as u16).to_le_bytes());
        b.extend_from_slice(header.as_bytes());
        // Column-major storage of [[0,1,2],[3,4,5]].
        for v in [0f64, 3.0, 1.0, 4.0, 2.0, 5.0] {
            b.extend_from_slice(&v.to_be_bytes());
        }
        let n = decode(Path::new("f.npy"), &b).unwrap();
        assert_eq!(n.data, vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
    }

    #[test]
    fn rejects_wrong_rank_and_short_bodies() {
        let mut b = encode_f32(2, 2, &[0.0; 4]);
        b.truncate(b.len() - 1);
        assert!(
            decode(Path::new("s.npy"), &b)
                .unwrap_err()
                .to_string()
                .contains("needs 16")
        );
        let header = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2, 2), }";
        let mut b = b"\x93NUMPY\x01\x00".to_vec();
        b.extend_from_slice(&(header.len() as u16).to_le_bytes());
        b.extend_from_slice(header.as_bytes());
        assert!(
            decode(Path::new("r.npy"), &b)
                .unwrap_err()
                .to_string()
                .contains("not a 2-D")
        );
    }
}
