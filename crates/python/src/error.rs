//! Library errors as Python exceptions carrying the library's message: a missing file is
//! `FileNotFoundError`, another I/O failure `OSError`, everything else (bad values, bad files,
//! unknown names) `ValueError`.

use pyo3::PyErr;
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyValueError};

/// The exception for a library error, chosen from the first I/O error among its sources; the
/// message is the chain of causes (each once: many errors already quote their source).
pub fn to_py(e: &(dyn std::error::Error + 'static)) -> PyErr {
    let msg = stereo_io::error::with_causes(e);
    let mut cur: Option<&(dyn std::error::Error + 'static)> = Some(e);
    while let Some(err) = cur {
        if let Some(io) = err.downcast_ref::<std::io::Error>() {
            return match io.kind() {
                std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(msg),
                _ => PyOSError::new_err(msg),
            };
        }
        cur = err.source();
    }
    PyValueError::new_err(msg)
}

/// `?` for library results: `.map_err(py_err)`.
pub fn py_err<E: std::error::Error + 'static>(e: E) -> PyErr {
    to_py(&e)
}
