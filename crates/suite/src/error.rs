//! What can stop a benchmark run (a failed model or sample does not: it is reported in the tables).

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum SuiteError {
    #[error("cannot read benchmark config {path}: {source}")]
    ReadConfig {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("benchmark config {path}: {reason}")]
    Config { path: PathBuf, reason: String },
    #[error("dataset {name}: {reason}")]
    Dataset { name: String, reason: String },
    #[error("fog condition {condition} on dataset {dataset}: {reason}")]
    Fog {
        dataset: String,
        condition: String,
        reason: String,
    },
    #[error("shard {i}/{n}: needs 1 ≤ I ≤ N")]
    Shard { i: usize, n: usize },
    #[error("training model {model}: {reason}")]
    Train { model: String, reason: String },
    #[error(transparent)]
    Io(#[from] stereo_io::IoError),
    #[error("cannot write {path}: {reason}")]
    Write { path: PathBuf, reason: String },
}

pub type Result<T> = std::result::Result<T, SuiteError>;
