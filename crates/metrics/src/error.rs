//! Errors of scoring: what is missing or mismatched, and for which sample and file.

use std::path::PathBuf;

/// Why a sample could not be scored or a report made.
#[derive(Debug, thiserror::Error)]
pub enum MetricsError {
    /// Reading a prediction, ground truth or calibration failed; the source names the file.
    #[error(transparent)]
    Io(#[from] stereo_io::IoError),
    /// A protocol name (or its parameter) that no protocol has. `known` lists the protocols'
    /// names (the error does not reach into the protocols).
    #[error("unknown protocol {name:?}; known: {}", known.join(", "))]
    UnknownProtocol {
        /// The name as given.
        name: String,
        /// [`crate::Protocol::NAMES`]: the names that parse without a parameter.
        known: &'static [&'static str],
    },
    /// No prediction file for a sample, and missing ones are not allowed.
    #[error(
        "sample {id}: no prediction found (looked for {looked}); pass --allow-missing to skip it"
    )]
    MissingPrediction {
        /// The sample without a prediction.
        id: String,
        /// The paths looked for, as a pattern (`DIR/<id>.{pfm,png,…}`).
        looked: String,
    },
    /// A prediction whose size is not its ground truth's.
    #[error("sample {id}: prediction {path} is {pw}x{ph} but the ground truth is {gw}x{gh}")]
    WrongSize {
        /// The sample.
        id: String,
        /// The prediction's file; just `prediction` when [`crate::Protocol::score`] finds the
        /// mismatch in memory.
        path: PathBuf,
        /// Prediction width, pixels.
        pw: usize,
        /// Prediction height, pixels.
        ph: usize,
        /// Ground-truth width, pixels.
        gw: usize,
        /// Ground-truth height, pixels.
        gh: usize,
    },
    /// A protocol that needs data the sample lacks (ground-truth disparity, a calibration,
    /// metric depth).
    #[error("sample {id}: protocol {protocol} needs {what}")]
    Needs {
        /// The sample.
        id: String,
        /// The protocol's name; `any` for what every protocol needs (ground-truth disparity).
        protocol: String,
        /// What is missing, in words.
        what: String,
    },
    /// Several files could be a sample's prediction.
    #[error(
        "sample {id}: more than one prediction ({paths}); remove all but one, or name the file"
    )]
    AmbiguousPrediction {
        /// The sample.
        id: String,
        /// The candidate files, comma-separated.
        paths: String,
    },
    /// A fog estimate whose map is not the size of the fog it is scored against.
    #[error("{what}: the estimate is {ew}x{eh} but the truth is {tw}x{th}")]
    EstimateSize {
        /// The caller's name for the pair (the suite passes `sample ID`).
        what: String,
        /// Estimate width, pixels.
        ew: usize,
        /// Estimate height, pixels.
        eh: usize,
        /// Truth width, pixels.
        tw: usize,
        /// Truth height, pixels.
        th: usize,
    },
    /// A colour map name that is none of `kitti`, `turbo`, `magma`, `jet`.
    #[error("unknown colour map {0:?} (kitti, turbo, magma, jet)")]
    UnknownColormap(String),
    /// Nothing to score: no sample, every prediction missing, no valid pixel left, or images
    /// that image quality cannot compare (sizes differ, empty, under 11×11 for SSIM).
    #[error("nothing to evaluate: {0}")]
    Empty(String),
    /// A ground-truth folder holding no file in any prediction format.
    #[error("{}: no ground-truth files ({})", .0.display(), crate::load::PRED_EXTS.join(", "))]
    NoGroundTruth(PathBuf),
}

/// This crate's results, failing with [`MetricsError`].
pub type Result<T, E = MetricsError> = std::result::Result<T, E>;
