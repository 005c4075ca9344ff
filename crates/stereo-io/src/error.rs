//! The one error type of this crate: every variant names the file and what is wrong with it.

use std::path::PathBuf;

/// What went wrong while reading or writing stereo data, and where.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    #[error("{path}: cannot open: {source}")]
    Open {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: cannot write: {source}")]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: not a readable image ({reason})")]
    Image { path: PathBuf, reason: String },
    /// An image the decoder rejects (its format, its data).
    #[error("{path}: not a readable image ({source})")]
    ImageDecode {
        path: PathBuf,
        #[source]
        source: image::ImageError,
    },
    #[error("{path}: bad PFM file: {reason}")]
    Pfm { path: PathBuf, reason: String },
    #[error("{path}: bad .npy file: {reason}")]
    Npy { path: PathBuf, reason: String },
    #[error("{path}: bad OpenEXR file: {reason}")]
    Exr { path: PathBuf, reason: String },
    /// An OpenEXR file the decoder rejects.
    #[error("{path}: bad OpenEXR file: {source}")]
    ExrDecode {
        path: PathBuf,
        #[source]
        source: exr::error::Error,
    },
    #[error("{path}: bad disparity map: {reason}")]
    Disparity { path: PathBuf, reason: String },
    #[error("{path}: unknown file format (extension {ext:?}); name one explicitly")]
    UnknownFormat { path: PathBuf, ext: String },
    #[error("{path}: bad fog estimate: {reason}")]
    FogEstimate { path: PathBuf, reason: String },
    #[error("{path}: bad calibration: {reason}")]
    Calibration { path: PathBuf, reason: String },
    #[error("{what}: size mismatch: {a_name} is {a_w}x{a_h} but {b_name} is {b_w}x{b_h}")]
    SizeMismatch {
        what: String,
        a_name: String,
        a_w: usize,
        a_h: usize,
        b_name: String,
        b_w: usize,
        b_h: usize,
    },
    #[error("{root}: {reason}")]
    Dataset { root: PathBuf, reason: String },
    #[error("{path}: refusing to overwrite an input file")]
    WouldOverwriteInput { path: PathBuf },
    #[error("{path}: {reason}")]
    Invalid { path: PathBuf, reason: String },
    /// Ground truth without a single valid pixel: scoring, fog and densification would all
    /// silently produce nothing from it.
    #[error("{path}: ground truth has no valid pixel ({width}x{height}, all invalid)")]
    NoValidPixels {
        path: PathBuf,
        width: usize,
        height: usize,
    },
}

/// A name or text form (a command-line flag, a config value) that does not parse.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ParseError {
    #[error("unknown layout {got:?}; known: {known}")]
    UnknownLayout { got: String, known: String },
    #[error("unknown disparity format {0:?} (pfm, kitti, png16:SCALE, mb2006:SCALE, npy, exr)")]
    UnknownDispFormat(String),
    /// `png16:S` whose scale is not a positive number (the text given).
    #[error("png16 scale must be a positive number, got {0:?}")]
    Png16Scale(String),
    /// `mb2006:S` whose scale is not a number (the text given).
    #[error("bad Middlebury 2006 scale {0:?}")]
    Mb2006ScaleSyntax(String),
    /// `mb2006:S` whose scale is not positive.
    #[error("Middlebury 2006 scale must be positive, got {0}")]
    Mb2006Scale(f32),
}

pub type Result<T, E = IoError> = std::result::Result<T, E>;

/// An error's message followed by its causes (`a: b: c`), each once: many errors already quote
/// their source in their own message. For callers that keep errors as text.
pub fn with_causes(e: &(dyn std::error::Error + 'static)) -> String {
    let mut msg = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        let text = s.to_string();
        if !msg.contains(&text) {
            msg.push_str(": ");
            msg.push_str(&text);
        }
        source = s.source();
    }
    msg
}

impl IoError {
    pub(crate) fn open(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        IoError::Open {
            path: path.into(),
            source,
        }
    }
    pub(crate) fn write(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        IoError::Write {
            path: path.into(),
            source,
        }
    }
}
