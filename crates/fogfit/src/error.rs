use std::path::PathBuf;

/// Why an image or a dataset could not be fitted.
#[derive(Debug, thiserror::Error)]
pub enum FitError {
    /// The inputs cannot be fitted (sizes, too few pixels, no contrast).
    #[error("{0}")]
    Input(String),
    /// A sample of a dataset: what went wrong with it.
    #[error("sample {id}: {reason}")]
    Sample {
        /// The sample's id in its dataset.
        id: String,
        /// What is wrong with it (no depth, mismatched sizes, …).
        reason: String,
    },
    /// A sample of a dataset that could not be fitted (the fit's error says why).
    #[error("sample {id}: {source}")]
    SampleFit {
        /// The sample's id in its dataset.
        id: String,
        /// The fit's error.
        #[source]
        source: Box<FitError>,
    },
    /// Reading a sample failed.
    #[error(transparent)]
    Io(#[from] stereo_io::IoError),
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    File {
        /// The file.
        path: PathBuf,
        /// The filesystem error.
        #[source]
        source: std::io::Error,
    },
}

/// A result whose error is a [`FitError`].
pub type Result<T> = std::result::Result<T, FitError>;
