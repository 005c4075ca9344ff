//! What can go wrong while fogging, naming the sample and file where there is one.

use std::path::PathBuf;
use stereo_io::IoError;

#[derive(Debug, thiserror::Error)]
pub enum FogError {
    #[error(transparent)]
    Io(#[from] IoError),
    #[error("{0}")]
    InvalidParameter(String),
    /// An option's text that does not parse (a fog condition's `sky`, `distance`, range, …).
    #[error(transparent)]
    Parse(#[from] ParseError),
    /// A `fitted:FILE` preset whose file cannot be read.
    #[error("fitted fog {}: {source}", path.display())]
    FittedRead {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A `fitted:FILE` preset whose file is not a usable fit-fog manifest.
    #[error("fitted fog {}: {reason}", path.display())]
    Fitted { path: PathBuf, reason: String },
    /// A row of a `fitted:FILE` manifest that is not valid fog.
    #[error("fitted fog {}: line {line}: {source}", path.display())]
    FittedRow {
        path: PathBuf,
        line: u64,
        #[source]
        source: Box<FogError>,
    },
    #[error("sample {sample}: {reason}")]
    Sample { sample: String, reason: String },
    #[error("{0}")]
    Model(#[from] matcher::MatchError),
}

/// A text form of a fog option (a command-line flag, a fog condition's field) that does not
/// parse; the message says what the text should be.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ParseError {
    /// A name that is none of the known ones (`known` lists them).
    #[error("unknown {what} {got:?} ({known})")]
    Unknown {
        what: String,
        got: String,
        known: String,
    },
    /// Text not of the form the option takes.
    #[error("{0}")]
    Syntax(String),
    /// A well-formed value outside the range the option allows.
    #[error("{0}")]
    OutOfRange(String),
}

pub type Result<T, E = FogError> = std::result::Result<T, E>;
