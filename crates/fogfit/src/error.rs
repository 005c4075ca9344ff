use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum FitError {
    /// The inputs cannot be fitted (sizes, too few pixels, no contrast).
    #[error("{0}")]
    Input(String),
    /// A sample of a dataset: what went wrong with it.
    #[error("sample {id}: {reason}")]
    Sample { id: String, reason: String },
    /// A sample of a dataset that could not be fitted (the fit's error says why).
    #[error("sample {id}: {source}")]
    SampleFit {
        id: String,
        #[source]
        source: Box<FitError>,
    },
    #[error(transparent)]
    Io(#[from] stereo_io::IoError),
    #[error("{path}: {source}")]
    File {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

pub type Result<T> = std::result::Result<T, FitError>;
