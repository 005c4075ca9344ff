//! Single-channel float32 OpenEXR maps (channel `Z`, else `Y`, `R` or the only channel).

use crate::error::{IoError, Result};
use exr::prelude::*;
use std::path::Path;

fn decode_err(path: &Path, source: exr::error::Error) -> IoError {
    IoError::ExrDecode {
        path: path.to_path_buf(),
        source,
    }
}

fn bad(path: &Path, reason: impl Into<String>) -> IoError {
    IoError::Exr {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

/// The most a compressed EXR block can expand: zlib's ratio is at most 1032:1, RLE's 64:1; a
/// header announcing more pixels than that cannot be a real file, only an allocation bomb.
const MAX_EXPANSION: u64 = 1100;

/// Checks the sizes the headers announce against the file's length and the free memory before
/// the decoder allocates them (a 612-byte file asked for 27 GB when fuzzed).
fn check_sizes(path: &Path) -> Result<()> {
    // A regular file, checked before the decoder opens it (a FIFO would block it).
    let file_len = crate::bounded::open_regular(path)
        .map_err(|e| IoError::open(path, e))?
        .1
        .len();
    let meta = exr::meta::MetaData::read_from_file(path, false).map_err(|e| decode_err(path, e))?;
    let mut total: u64 = 0;
    for h in &meta.headers {
        let (w, hh) = (h.layer_size.width() as u64, h.layer_size.height() as u64);
        let bytes = w
            .checked_mul(hh)
            .and_then(|p| p.checked_mul(h.channels.list.len() as u64))
            .and_then(|v| v.checked_mul(4))
            .ok_or_else(|| bad(path, format!("layer size {w}x{hh} overflows")))?;
        total = total.saturating_add(bytes);
    }
    let limit = file_len
        .saturating_mul(MAX_EXPANSION)
        .saturating_add(16 << 20);
    if total > limit {
        return Err(bad(
            path,
            format!(
                "headers announce {} of pixels, more than a {file_len}-byte file can hold",
                crate::memory::human(total)
            ),
        ));
    }
    crate::memory::ensure_fits(total.saturating_mul(2), &path.display().to_string())
}

/// Width, height and row-major samples of the map's channel (`Z`, `Y`, `R`, `disparity`, or
/// the only one), as stored.
pub(crate) fn read_exr(path: &Path) -> Result<(usize, usize, Vec<f32>)> {
    check_sizes(path)?;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| decode_err(path, e))?;
    let layer = image.layer_data;
    let size = layer.size;
    let list = &layer.channel_data.list;
    let pick = ["Z", "Y", "R", "disparity"]
        .iter()
        .find_map(|want| list.iter().find(|c| c.name.to_string() == *want))
        .or(if list.len() == 1 { list.first() } else { None })
        .ok_or_else(|| {
            let names: Vec<String> = list.iter().map(|c| c.name.to_string()).collect();
            bad(path, format!("no Z/Y/R channel among {names:?}"))
        })?;
    let data: Vec<f32> = pick.sample_data.values_as_f32().collect();
    Ok((size.width(), size.height(), data))
}

/// Writes a single-channel `Z` map of row-major `data` atomically.
pub fn write(path: &Path, width: usize, height: usize, data: &[f32]) -> Result<()> {
    crate::atomic::write_bytes_atomic(path, &encode(path, width, height, data)?)
}

/// The EXR bytes of a single-channel `Z` image (`path` only names errors).
pub fn encode(path: &Path, width: usize, height: usize, data: &[f32]) -> Result<Vec<u8>> {
    let channel = AnyChannel::new("Z", FlatSamples::F32(data.to_vec()));
    let layer = Layer::new(
        (width, height),
        LayerAttributes::default(),
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(smallvec::smallvec![channel]),
    );
    let img = exr::image::Image::from_layer(layer);
    let mut buf = std::io::Cursor::new(Vec::new());
    img.write()
        .to_buffered(&mut buf)
        .map_err(|e| decode_err(path, e))?;
    Ok(buf.into_inner())
}
