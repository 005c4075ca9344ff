//! The one error type of this crate: every variant names the file and what is wrong with it.

use std::path::PathBuf;

/// What went wrong while reading or writing stereo data, and where.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// A file that cannot be opened or read (missing, no permission).
    #[error("{path}: cannot open: {source}")]
    Open {
        /// The file being read.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A file or folder that cannot be created, written, renamed or removed.
    #[error("{path}: cannot write: {source}")]
    Write {
        /// The file or folder being written.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// An image refused before decoding: unrecognised format, or a header announcing more
    /// pixels than the file can hold.
    #[error("{path}: not a readable image ({reason})")]
    Image {
        /// The image file.
        path: PathBuf,
        /// What is wrong, for the message.
        reason: String,
    },
    /// An image the decoder rejects (its format, its data).
    #[error("{path}: not a readable image ({source})")]
    ImageDecode {
        /// The image file.
        path: PathBuf,
        /// The decoder's error.
        #[source]
        source: image::ImageError,
    },
    /// A malformed PFM file (header, size, data length).
    #[error("{path}: bad PFM file: {reason}")]
    Pfm {
        /// The PFM file.
        path: PathBuf,
        /// What is wrong, for the message.
        reason: String,
    },
    /// A malformed or unsupported NumPy `.npy` / `.npz` file (magic, header, dtype, shape).
    #[error("{path}: bad .npy file: {reason}")]
    Npy {
        /// The `.npy` or `.npz` file.
        path: PathBuf,
        /// What is wrong, for the message.
        reason: String,
    },
    /// An OpenEXR file refused here: no usable channel, or headers announcing more pixels than
    /// the file can hold.
    #[error("{path}: bad OpenEXR file: {reason}")]
    Exr {
        /// The EXR file.
        path: PathBuf,
        /// What is wrong, for the message.
        reason: String,
    },
    /// An OpenEXR file the decoder rejects.
    #[error("{path}: bad OpenEXR file: {source}")]
    ExrDecode {
        /// The EXR file.
        path: PathBuf,
        /// The decoder's error.
        #[source]
        source: exr::error::Error,
    },
    /// A file that decodes but is not a disparity map of its format (wrong channel count or bit
    /// depth, NaN in a PFM).
    #[error("{path}: bad disparity map: {reason}")]
    Disparity {
        /// The disparity file.
        path: PathBuf,
        /// What is wrong, for the message.
        reason: String,
    },
    /// An extension that implies no image or disparity format.
    #[error("{path}: unknown file format (extension {ext:?}); name one explicitly")]
    UnknownFormat {
        /// The file whose format was to be guessed.
        path: PathBuf,
        /// Its extension, lower-cased; empty when it has none.
        ext: String,
    },
    /// A malformed airlight file of a model's fog estimates.
    #[error("{path}: bad fog estimate: {reason}")]
    FogEstimate {
        /// The airlight `.json` file.
        path: PathBuf,
        /// What is wrong, for the message.
        reason: String,
    },
    /// A calibration that cannot be parsed, is out of range, or is missing for a sample.
    #[error("{path}: bad calibration: {reason}")]
    Calibration {
        /// The calibration file, the calibration's `source` text, or the sample's left image
        /// when it has no calibration.
        path: PathBuf,
        /// What is wrong, for the message.
        reason: String,
    },
    /// Two rasters of one sample that should have the same size and do not (sizes in pixels).
    #[error("{what}: size mismatch: {a_name} is {a_w}x{a_h} but {b_name} is {b_w}x{b_h}")]
    SizeMismatch {
        /// The sample id (or other context) both belong to.
        what: String,
        /// What the first raster is (`left image`, a file path).
        a_name: String,
        /// First raster's width.
        a_w: usize,
        /// First raster's height.
        a_h: usize,
        /// What the second raster is.
        b_name: String,
        /// Second raster's width.
        b_w: usize,
        /// Second raster's height.
        b_h: usize,
    },
    /// A dataset root that cannot be enumerated (not a folder, no layout found, duplicate ids, an
    /// unknown pass), or a split that does not parse or selects nothing.
    #[error("{root}: {reason}")]
    Dataset {
        /// The dataset's root folder.
        root: PathBuf,
        /// What is wrong, for the message.
        reason: String,
    },
    /// An output path that resolves to one of the command's input files.
    #[error("{path}: refusing to overwrite an input file")]
    WouldOverwriteInput {
        /// The output path as given.
        path: PathBuf,
    },
    /// A buffer larger than the memory this process can still get (`memory::ensure_fits`).
    #[error("{path}: {reason}")]
    Invalid {
        /// What made the request: a file, or a label such as `left`.
        path: PathBuf,
        /// What is wrong, for the message.
        reason: String,
    },
    /// Ground truth without a single valid pixel: scoring, fog and densification would all
    /// silently produce nothing from it.
    #[error("{path}: ground truth has no valid pixel ({width}x{height}, all invalid)")]
    NoValidPixels {
        /// The ground-truth file: a disparity map, a depth `.npz`, or a densified map.
        path: PathBuf,
        /// Map width in pixels.
        width: usize,
        /// Map height in pixels.
        height: usize,
    },
}

/// A name or text form (a command-line flag, a config value) that does not parse.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ParseError {
    /// A layout name that is none of [`crate::LayoutKind`]'s.
    #[error("unknown layout {got:?}; known: {known}")]
    UnknownLayout {
        /// The text given.
        got: String,
        /// Every layout name, comma-separated.
        known: String,
    },
    /// A disparity format name that is none of `pfm`, `kitti` (or `png`), `png16:S`, `mb2006:S`,
    /// `npy`, `exr` (the text given).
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

/// Results of this crate; the error defaults to [`IoError`].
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
