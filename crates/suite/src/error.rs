//! What can stop a benchmark run (a failed model or sample does not: it is reported in the tables).

use std::path::PathBuf;

/// Why a run stopped, or why one prediction, score or figure failed (then kept as text in its
/// cell, or in the report for a figure).
#[derive(Debug, thiserror::Error)]
pub enum SuiteError {
    /// A benchmark config file that cannot be read.
    #[error("cannot read benchmark config {path}: {source}")]
    ReadConfig {
        /// The config file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// A benchmark config whose text is not TOML or has keys it does not take.
    #[error("benchmark config {path}: {source}")]
    ConfigSyntax {
        /// The config file, or the name given for a config's text.
        path: PathBuf,
        /// The TOML parser's error.
        #[source]
        source: toml::de::Error,
    },
    /// A benchmark config that breaks one of its rules (the problem says where).
    #[error("benchmark config {path}: {source}")]
    ConfigCheck {
        /// The config file, or the name given for a config's text.
        path: PathBuf,
        /// The rule broken.
        #[source]
        source: ConfigProblem,
    },
    /// A dataset that cannot be generated, opened, split, densified or given its protocol, or
    /// that has no samples.
    #[error("dataset {name}: {reason}")]
    Dataset {
        /// The dataset's config name.
        name: String,
        /// What went wrong, in words.
        reason: String,
    },
    /// A fog condition whose cache key cannot be made for a dataset (a fitted preset's file
    /// that cannot be read, a spec that does not serialise).
    #[error("fog condition {condition} on dataset {dataset}: {reason}")]
    Fog {
        /// The dataset's config name.
        dataset: String,
        /// The condition's name.
        condition: String,
        /// What went wrong, in words.
        reason: String,
    },
    /// Fogging a condition failed in fogsynth (its cause kept).
    #[error("fog condition {condition} on dataset {dataset}: {source}")]
    Fogging {
        /// The dataset's config name.
        dataset: String,
        /// The condition's name.
        condition: String,
        /// fogsynth's error.
        #[source]
        source: Box<fogsynth::FogError>,
    },
    /// Densifying a dataset's depth failed in fogsynth (its cause kept).
    #[error("dataset {name}: depth {method}: {source}")]
    Densify {
        /// The dataset's config name.
        name: String,
        /// The dataset's `depth` setting.
        method: String,
        /// fogsynth's error.
        #[source]
        source: Box<fogsynth::FogError>,
    },
    /// A model whose training failed, or whose weights a shard run finds missing.
    #[error("training model {model}: {reason}")]
    Train {
        /// The model's row label (with its seed, for a seed run).
        model: String,
        /// What went wrong, in words.
        reason: String,
    },
    /// A sample, image or disparity that could not be read or written.
    #[error(transparent)]
    Io(#[from] stereo_io::IoError),
    /// A results folder that cannot be made, or a cached prediction that cannot be read to copy
    /// it there.
    #[error("cannot write {path}: {reason}")]
    Write {
        /// The results folder, or the cached prediction file being copied.
        path: PathBuf,
        /// The operating system's error, in words.
        reason: String,
    },
    /// A qualitative grid's sample that is not in its dataset.
    #[error("{dataset} has no sample {id:?}")]
    NoSample {
        /// The dataset's config name.
        dataset: String,
        /// The sample id asked for.
        id: String,
    },
    /// A qualitative grid's sample without ground truth to compare with.
    #[error("sample {id} has no ground truth")]
    NoGroundTruth {
        /// The sample's id.
        id: String,
    },
    /// A qualitative grid's fog condition that was not run on its dataset.
    #[error("condition not run on this dataset")]
    ConditionNotRun,
    /// A figure that cannot be drawn.
    #[error(transparent)]
    Figure(#[from] figures::FigureError),
    /// An input image whose bytes cannot be read to hash them.
    #[error("cannot read {}: {source}", path.display())]
    ReadInput {
        /// The image file.
        path: PathBuf,
        /// The operating system's error.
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
        /// The disparity's (width, height) in pixels.
        got: (usize, usize),
        /// The left image's (width, height) in pixels.
        pair: (usize, usize),
    },
    /// A fog-estimating model that returned without one of its estimates (`what`: `fog
    /// estimate`, `transmission`, `airlight`).
    #[error("the model returned no {what}")]
    NoEstimate {
        /// The estimate missing.
        what: &'static str,
    },
    /// A sample of a fog-estimate cell that its condition's fog manifest does not list.
    #[error("sample {id}: not in the fog manifest")]
    NotInManifest {
        /// The sample's id.
        id: String,
    },
    /// A fog manifest row without the airlight an estimate is scored against.
    #[error("sample {id}: no airlight in the fog manifest")]
    NoAirlight {
        /// The sample's id.
        id: String,
    },
    /// A fog manifest that cannot be read.
    #[error(transparent)]
    FogManifest(#[from] fogsynth::FogError),
    /// A dehazed image or fog estimate that the metrics crate cannot score
    /// against its truth.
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
    EmptyName {
        /// The entry's kind.
        what: &'static str,
    },
    /// Two entries of one kind with one name.
    #[error("two {what}s are named {name:?}")]
    Duplicate {
        /// The entries' kind (`dataset`, `condition`, `model`).
        what: &'static str,
        /// The shared name.
        name: String,
    },
    /// An entry (`kind` `dataset`, `sweep` or `model`, and its name) that breaks a rule.
    #[error("{kind} {name}: {rule}")]
    Entry {
        /// The entry's kind.
        kind: &'static str,
        /// The entry's name (a model's label).
        name: String,
        /// The rule, in words.
        rule: String,
    },
    /// A key naming an entry that does not exist (`tables.ablation`, `figures.condition`).
    #[error("{key}: unknown {what} {name:?}")]
    Unknown {
        /// The key that names it.
        key: &'static str,
        /// The kind of entry it should name (`model`, `condition`).
        what: &'static str,
        /// The name given.
        name: String,
    },
    /// A `figures.qualitative` entry that is not `DATASET/SAMPLE_ID` of a known dataset.
    #[error("figures.qualitative: {0:?} must be DATASET/SAMPLE_ID with a known dataset")]
    Qualitative(String),
}

/// The crate's result, failing with [`SuiteError`].
pub type Result<T> = std::result::Result<T, SuiteError>;
