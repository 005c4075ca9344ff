//! Zip entries (`.npz` arrays, PyTorch `.pth` members) read whole without trusting them: a
//! few kilobytes of deflate can claim, or inflate to, gigabytes.

use std::io::{Error, ErrorKind, Read};

/// Deflate expands at most 1032:1; more is not a real archive, only an allocation bomb.
const MAX_RATIO: u64 = 1100;

/// Reads one entry whose central directory declares `declared` bytes, stored in `compressed`
/// bytes, of an archive file `archive_len` bytes long. Both sizes come from the file itself, so
/// the compressed size counts only up to the archive's real length: the declared size must be
/// one those bytes can inflate to and the process can allocate, and no byte past it is read (an
/// entry that inflates further is an error).
pub fn read_entry(
    entry: impl Read,
    declared: u64,
    compressed: u64,
    archive_len: u64,
) -> std::io::Result<Vec<u8>> {
    let bomb = |why: String| Error::new(ErrorKind::InvalidData, why);
    let compressed = compressed.min(archive_len);
    if declared > compressed.saturating_mul(MAX_RATIO).saturating_add(4096) {
        return Err(bomb(format!(
            "declares {declared} bytes from {compressed} compressed ones (a decompression bomb)"
        )));
    }
    crate::memory::ensure_fits(declared, "a zip entry")
        .map_err(|e| Error::new(ErrorKind::InvalidData, e))?;
    let mut out = Vec::with_capacity(declared as usize);
    entry.take(declared + 1).read_to_end(&mut out)?;
    if out.len() as u64 != declared {
        return Err(bomb(format!(
            "inflates to {}{} bytes, but declares {declared}",
            if out.len() as u64 > declared {
                "more than "
            } else {
                ""
            },
            out.len().min(declared as usize)
        )));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn declared_sizes_are_checked_both_ways() {
        let data = vec![7u8; 100];
        assert_eq!(read_entry(&data[..], 100, 100, 200).unwrap(), data);
        // Longer or shorter than declared.
        let e = read_entry(&data[..], 50, 50, 200).unwrap_err().to_string();
        assert!(e.contains("more than"), "{e}");
        let e = read_entry(&data[..], 120, 120, 200)
            .unwrap_err()
            .to_string();
        assert!(e.contains("declares 120"), "{e}");
        // A claim no compressed size can back.
        let e = read_entry(&data[..], 1 << 40, 10, 200)
            .unwrap_err()
            .to_string();
        assert!(e.contains("decompression bomb"), "{e}");
        // A compressed size past the archive's end does not back one either (found by fuzzing:
        // 1041 bytes declaring 3.2 GB "compressed in" 1 GB).
        let e = read_entry(&data[..], 3_271_569_920, 1_056_965_059, 1041).unwrap_err();
        assert!(e.to_string().contains("decompression bomb"), "{e}");
    }
}
