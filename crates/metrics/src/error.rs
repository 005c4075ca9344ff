//! Errors of scoring: what is missing or mismatched, and for which sample and file.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum MetricsError {
    #[error(transparent)]
    Io(#[from] stereo_io::IoError),
    /// `known` lists the protocols' names (the error does not reach into the protocols).
    #[error("unknown protocol {name:?}; known: {}", known.join(", "))]
    UnknownProtocol {
        name: String,
        known: &'static [&'static str],
    },
    #[error(
        "sample {id}: no prediction found (looked for {looked}); pass --allow-missing to skip it"
    )]
    MissingPrediction { id: String, looked: String },
    #[error("sample {id}: prediction {path} is {pw}x{ph} but the ground truth is {gw}x{gh}")]
    WrongSize {
        id: String,
        path: PathBuf,
        pw: usize,
        ph: usize,
        gw: usize,
        gh: usize,
    },
    #[error("sample {id}: protocol {protocol} needs {what}")]
    Needs {
        id: String,
        protocol: String,
        what: String,
    },
    #[error(
        "sample {id}: more than one prediction ({paths}); remove all but one, or name the file"
    )]
    AmbiguousPrediction { id: String, paths: String },
    /// A fog estimate whose map is not the size of the fog it is scored against.
    #[error("{what}: the estimate is {ew}x{eh} but the truth is {tw}x{th}")]
    EstimateSize {
        what: String,
        ew: usize,
        eh: usize,
        tw: usize,
        th: usize,
    },
    #[error("nothing to evaluate: {0}")]
    Empty(String),
}

pub type Result<T, E = MetricsError> = std::result::Result<T, E>;
