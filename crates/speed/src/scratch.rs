//! Scratch files of the experiments: temporary folders and copies of the samples.

use crate::error::{BenchError, Result};
use std::path::Path;

/// A fresh temporary folder (removed when dropped).
pub fn tempdir() -> Result<tempfile::TempDir> {
    tempfile::tempdir().map_err(BenchError::Scratch)
}

/// Copies `from` to `to`, making `to`'s folder.
pub fn copy(from: &Path, to: &Path) -> Result<()> {
    if let Some(dir) = to.parent() {
        std::fs::create_dir_all(dir).map_err(BenchError::file(dir))?;
    }
    std::fs::copy(from, to).map_err(BenchError::file(from))?;
    Ok(())
}

/// The first sample of `ds`.
pub fn first(ds: &stereo_io::Dataset) -> Result<&stereo_io::Sample> {
    ds.samples.first().ok_or_else(|| BenchError::NoSamples {
        root: ds.root.clone(),
    })
}
