//! Reads of small files given by path (configs, manifests, lists, calibration), bounded.
//!
//! `std::fs::read` of `/dev/zero` grows without end, and opening a FIFO blocks until someone
//! writes to it. Every config-like file is therefore checked to be a regular file before it is
//! opened, and read no further than a cap: a path that is neither is an error naming it.

use std::io::Read;
use std::path::Path;

/// The cap for a config-like file: a TOML config, a split or parameter list, a calibration.
pub const CONFIG_CAP: u64 = 64 << 20;

/// Opens `path` for reading if it is a regular file. Checked before opening: `open` itself
/// blocks on a FIFO with no writer, and a device never ends.
pub fn open_regular(path: &Path) -> std::io::Result<(std::fs::File, std::fs::Metadata)> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "not a regular file (a device, a FIFO or a folder cannot be read as one)",
        ));
    }
    Ok((std::fs::File::open(path)?, meta))
}

/// Reads `path` whole if it is a regular file of at most `cap` bytes. The error is an
/// `std::io::Error` so that every caller keeps its own error type naming the file.
pub fn read_bounded(path: &Path, cap: u64) -> std::io::Result<Vec<u8>> {
    let (file, meta) = open_regular(path)?;
    let too_big = || {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("larger than {cap} bytes, the most such a file may hold"),
        )
    };
    if meta.len() > cap {
        return Err(too_big());
    }
    let mut bytes = Vec::with_capacity(usize::try_from(meta.len()).unwrap_or(0));
    // One byte past the cap tells a file that grew since the check from one that fits.
    file.take(cap + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > cap {
        return Err(too_big());
    }
    Ok(bytes)
}

/// The cap for a data file (an image, a disparity map, weights): only the regular-file check
/// matters there, since a regular file's length is known before it is read.
pub const DATA_CAP: u64 = 1 << 40;

/// Reads a data file given by path: a regular file (not a device or a FIFO), whole.
pub fn read_file(path: &Path) -> std::io::Result<Vec<u8>> {
    read_bounded(path, DATA_CAP)
}

/// [`read_bounded`] as UTF-8 text.
pub fn read_text_bounded(path: &Path, cap: u64) -> std::io::Result<String> {
    String::from_utf8(read_bounded(path, cap)?)
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_fifos_folders_and_large_files_are_refused() {
        if Path::new("/dev/zero").exists() {
            let e = read_bounded(Path::new("/dev/zero"), 1024).unwrap_err();
            assert!(e.to_string().contains("not a regular file"), "{e}");
        }
        let d = tempfile::tempdir().unwrap();
        assert!(read_bounded(d.path(), 1024).is_err());
        let p = d.path().join("a.toml");
        std::fs::write(&p, b"x = 1\n").unwrap();
        assert_eq!(read_text_bounded(&p, 1024).unwrap(), "x = 1\n");
        let e = read_bounded(&p, 3).unwrap_err();
        assert!(e.to_string().contains("larger than 3 bytes"), "{e}");
    }
}
