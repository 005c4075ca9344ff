//! What can stop a benchmark run (a failed model or sample does not: it is reported in the tables).

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum SuiteError {
    #[error("cannot read benchmark config {path}: {source}")]
    ReadConfig {
        path: PathBuf,
        source: std::io::Error,
    },
    /// A benchmark config whose text is not TOML or has keys it does not take.
    #[error("benchmark config {path}: {source}")]
    ConfigSyntax {
        path: PathBuf,
        #[source]
        source: toml::de::Error,
    },
    /// A benchmark config that breaks one of its rules (the problem says where).
    #[error("benchmark config {path}: {source}")]
    ConfigCheck {
        path: PathBuf,
        #[source]
        source: ConfigProblem,
    },
    #[error("dataset {name}: {reason}")]
    Dataset { name: String, reason: String },
    #[error("fog condition {condition} on dataset {dataset}: {reason}")]
    Fog {
        dataset: String,
        condition: String,
        reason: String,
    },
    /// Fogging a condition failed in fogsynth (its cause kept).
    #[error("fog condition {condition} on dataset {dataset}: {source}")]
    Fogging {
        dataset: String,
        condition: String,
        #[source]
        source: Box<fogsynth::FogError>,
    },
    /// Densifying a dataset's depth failed in fogsynth (its cause kept).
    #[error("dataset {name}: depth {method}: {source}")]
    Densify {
        name: String,
        method: String,
        #[source]
        source: Box<fogsynth::FogError>,
    },
    #[error("shard {i}/{n}: needs 1 ≤ I ≤ N")]
    Shard { i: usize, n: usize },
    #[error("training model {model}: {reason}")]
    Train { model: String, reason: String },
    #[error(transparent)]
    Io(#[from] stereo_io::IoError),
    #[error("cannot write {path}: {reason}")]
    Write { path: PathBuf, reason: String },
    /// A qualitative grid's sample that is not in its dataset.
    #[error("{dataset} has no sample {id:?}")]
    NoSample { dataset: String, id: String },
    /// A qualitative grid's sample without ground truth to compare with.
    #[error("sample {id} has no ground truth")]
    NoGroundTruth { id: String },
    /// A qualitative grid's fog condition that was not run on its dataset.
    #[error("condition not run on this dataset")]
    ConditionNotRun,
    #[error(transparent)]
    Figure(#[from] figures::FigureError),
    /// An input image whose bytes cannot be read to hash them.
    #[error("cannot read {}: {source}", path.display())]
    ReadInput {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A model that did not build: its error as the tables show it.
    #[error("{0}")]
    ModelNotBuilt(String),
    /// A sample whose fog was not rendered: the fog stage's reason, as its report shows it.
    #[error("fog: {0}")]
    FogFailed(String),
    /// A model that could not predict a pair.
    #[error(transparent)]
    Match(#[from] matcher::MatchError),
    /// A disparity that is not the size of the pair it was predicted from.
    #[error("returned {}x{} for a {}x{} pair", got.0, got.1, pair.0, pair.1)]
    WrongSize {
        got: (usize, usize),
        pair: (usize, usize),
    },
    /// A fog-estimating model that returned without one of its estimates (`what`: `fog
    /// estimate`, `transmission`, `airlight`).
    #[error("the model returned no {what}")]
    NoEstimate { what: &'static str },
    /// A sample of a fog-estimate cell that its condition's fog manifest does not list.
    #[error("sample {id}: not in the fog manifest")]
    NotInManifest { id: String },
    /// A fog manifest row without the airlight an estimate is scored against.
    #[error("sample {id}: no airlight in the fog manifest")]
    NoAirlight { id: String },
    /// A fog manifest that cannot be read.
    #[error(transparent)]
    FogManifest(#[from] fogsynth::FogError),
    #[error(transparent)]
    Metrics(#[from] metrics::MetricsError),
    /// A dehazing stage that could not dehaze an image.
    #[error(transparent)]
    Dehaze(#[from] models::DehazeError),
}

/// What is wrong with a benchmark config's contents: the entry at fault and the rule it breaks.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ConfigProblem {
    /// A section every config needs (`[[dataset]]`, `[[model]]`, `[[condition]] or [[sweep]]`).
    #[error("no {0}")]
    Missing(&'static str),
    /// An entry (`dataset`, `condition`, `model`) with an empty name.
    #[error("a {what} has an empty name")]
    EmptyName { what: &'static str },
    /// Two entries of one kind with one name.
    #[error("two {what}s are named {name:?}")]
    Duplicate { what: &'static str, name: String },
    /// An entry (`kind` `dataset`, `sweep` or `model`, and its name) that breaks a rule.
    #[error("{kind} {name}: {rule}")]
    Entry {
        kind: &'static str,
        name: String,
        rule: String,
    },
    /// A key naming an entry that does not exist (`tables.ablation`, `figures.condition`).
    #[error("{key}: unknown {what} {name:?}")]
    Unknown {
        key: &'static str,
        what: &'static str,
        name: String,
    },
    /// A `figures.qualitative` entry that is not `DATASET/SAMPLE_ID` of a known dataset.
    #[error("figures.qualitative: {0:?} must be DATASET/SAMPLE_ID with a known dataset")]
    Qualitative(String),
}

pub type Result<T> = std::result::Result<T, SuiteError>;
