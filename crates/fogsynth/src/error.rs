//! What can go wrong while fogging, naming the sample and file where there is one.

use std::path::PathBuf;
use stereo_io::IoError;

/// Any failure of this crate; see [`ParseError`] for option text that does not parse.
#[derive(Debug, thiserror::Error)]
pub enum FogError {
    /// Reading or writing an image, disparity, calibration, manifest or journal.
    #[error(transparent)]
    Io(#[from] IoError),
    /// A setting or setup that cannot be fogged (bad β or airlight, output inside the dataset,
    /// size mismatch, unreadable manifest row, …); the message names the file where there is one.
    #[error("{0}")]
    InvalidParameter(String),
    /// An option's text that does not parse (a fog condition's `sky`, `distance`, range, …).
    #[error(transparent)]
    Parse(#[from] ParseError),
    /// A `fitted:FILE` preset whose file cannot be read.
    #[error("fitted fog {}: {source}", path.display())]
    FittedRead {
        /// `FILE` as given after `fitted:`.
        path: PathBuf,
        /// Why the file could not be read.
        #[source]
        source: std::io::Error,
    },
    /// A `fitted:FILE` preset whose file is not a usable fit-fog manifest.
    #[error("fitted fog {}: {reason}", path.display())]
    Fitted {
        /// `FILE` as given after `fitted:`.
        path: PathBuf,
        /// Why: too large, a missing column, a field that is not a number, no `ok` row, or
        /// broken CSV (with its line).
        reason: String,
    },
    /// A row of a `fitted:FILE` manifest that is not valid fog.
    #[error("fitted fog {}: line {line}: {source}", path.display())]
    FittedRow {
        /// `FILE` as given after `fitted:`.
        path: PathBuf,
        /// The line the row starts on (1-based; a quoted field may span lines).
        line: u64,
        /// Why the row's β or airlight is not valid fog.
        #[source]
        source: Box<FogError>,
    },
    /// One sample of a dataset could not be densified or fogged.
    #[error("sample {sample}: {reason}")]
    Sample {
        /// The sample's id in its dataset.
        sample: String,
        /// What is wrong with it (missing ground truth or calibration, an output in the way, …).
        reason: String,
    },
    /// The stereo model densifying sparse disparity failed to predict.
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
        /// The kind of option (`sky policy`, `distance`, `fog preset`, …).
        what: String,
        /// The text given, which is none of `known`.
        got: String,
        /// The accepted names, for the message.
        known: String,
    },
    /// Text not of the form the option takes.
    #[error("{0}")]
    Syntax(String),
    /// A well-formed value outside the range the option allows.
    #[error("{0}")]
    OutOfRange(String),
}

/// This crate's results, failing with [`FogError`] unless said otherwise.
pub type Result<T, E = FogError> = std::result::Result<T, E>;
