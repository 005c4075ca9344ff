//! Errors of the speed experiments: what failed, with the error that caused it as the source.

use std::path::PathBuf;
use std::process::ExitStatus;

type Cause = Box<dyn std::error::Error + Send + Sync>;

/// Why an experiment, or one measurement of it, failed.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// A sample, image or disparity that could not be read or written.
    #[error(transparent)]
    Io(#[from] stereo_io::IoError),
    /// Fog that could not be synthesised, or GT that could not be densified for it (speed sgm's
    /// foggy inputs, speed synth).
    #[error(transparent)]
    Fog(#[from] fogsynth::FogError),
    /// A model that could not produce a disparity.
    #[error(transparent)]
    Match(#[from] matcher::MatchError),
    /// A model spec that does not build.
    #[error(transparent)]
    Models(#[from] models::ModelsError),
    /// A protocol that does not parse, or a frame it cannot read or score.
    #[error(transparent)]
    Metrics(#[from] metrics::MetricsError),
    /// The training loop of a measured step failed.
    #[error(transparent)]
    Device(#[from] train::TrainError),
    /// The burn device of a network (`cpu`) could not be opened.
    #[error(transparent)]
    DeviceName(#[from] cfdnet::device::DeviceError),
    /// A tensor could not be read back to the host.
    #[error("reading a tensor back")]
    Tensor(#[source] burn::tensor::DataError),
    /// A file or folder of the experiment (copies, scratch output) could not be made.
    #[error("{}", path.display())]
    File {
        /// The folder being made, the source of a failed copy, or speed synth's scratch folder.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// No temporary folder could be made.
    #[error("cannot make a temporary folder")]
    Scratch(#[source] std::io::Error),
    /// The thread pool of a throughput measurement could not be built.
    #[error("cannot start {threads} worker threads")]
    Threads {
        /// The pool size asked for.
        threads: usize,
        /// Rayon's error.
        #[source]
        source: rayon::ThreadPoolBuildError,
    },
    /// A program (Python, the measuring fogbench process) could not be started.
    #[error("cannot start {program}")]
    Spawn {
        /// The executable, as the command names it.
        program: String,
        /// The operating system's error (often: not found).
        #[source]
        source: std::io::Error,
    },
    /// A reference script (numpy, OpenCV, PyTorch) exited with an error; `stderr` is the end
    /// of what it printed there.
    #[error("{} failed ({status}): {stderr}", script.display())]
    ScriptFailed {
        /// The script under `benches/`, or the fogbench binary timed as a whole process.
        script: PathBuf,
        /// Its exit status.
        status: ExitStatus,
        /// Its last three lines on standard error, joined with ` / `.
        stderr: String,
    },
    /// The process measuring one configuration (the command's hidden child mode) exited with an
    /// error; `stderr` is the end of what it printed there.
    #[error("the measuring process failed ({status}): {stderr}")]
    ChildFailed {
        /// Its exit status.
        status: ExitStatus,
        /// Its last three lines on standard error, joined with ` / `.
        stderr: String,
    },
    /// A reference script or measuring process printed something that is not what it should
    /// (no `key=value`, no JSON line, a bad number); `text` is what it printed.
    #[error("{what}: cannot read {text:?}")]
    Unparsed {
        /// Who printed it: the script's path, or the measuring process.
        what: String,
        /// Its whole standard output.
        text: String,
        /// The JSON or number parser's error; none when the line or key is missing.
        #[source]
        source: Option<Cause>,
    },
    /// A network preset name that does not exist (`kind`: dehaze, joint, cfdnet).
    #[error("unknown {kind} preset {preset:?}; known: {}", known.join(", "))]
    UnknownPreset {
        /// Which network family's presets were searched.
        kind: &'static str,
        /// The name asked for.
        preset: String,
        /// The family's preset names.
        known: Vec<&'static str>,
    },
    /// A network configuration that cannot be run (its own validation's reason).
    #[error("{network}: {reason}")]
    Config {
        /// The preset's name.
        network: String,
        /// Why, in words.
        reason: String,
    },
    /// An input size the network cannot take.
    #[error("size {h}x{w}: {network} needs multiples of {multiple}")]
    Size {
        /// The CFDNet preset, or the joint architecture's name (`sdnet`, `foggystereo`, …).
        network: String,
        /// Height asked for, in pixels.
        h: usize,
        /// Width asked for, in pixels.
        w: usize,
        /// What both sides must be a multiple of, in pixels.
        multiple: usize,
    },
    /// A network configuration its network cannot build (its own validation's error).
    #[error("{network}: {source}")]
    InvalidConfig {
        /// The dehaze preset (speed dehaze), or the architecture's name (`ffa-net`, `sdnet`, …).
        network: String,
        /// The configuration's validation error (dehazer or joint network).
        #[source]
        source: dehaze::ConfigError,
    },
    /// A joint network's training setup that cannot be used (its `[loss]` table).
    #[error("{network}: {source}")]
    Joint {
        /// The architecture's name (`sdnet`, `ssmdnet`, `foggystereo`).
        network: String,
        /// Why the default (empty) `[loss]` table was refused.
        #[source]
        source: Box<joint::JointError>,
    },
    /// A training step whose loss could not be computed (the network's own error).
    #[error("{network}: training step: {source}")]
    Loss {
        /// The architecture's name (`sdnet`, `ssmdnet`, `foggystereo`).
        network: String,
        /// The loss computation's error.
        #[source]
        source: Box<joint::JointError>,
    },
    /// A phase name in a child specification that is neither `inference` nor `train-step`.
    #[error("phase {0:?}: inference or train-step")]
    UnknownPhase(String),
    /// The child mode's specification (`LEFT,RIGHT,MAX_DISP`, `PRESET/PHASE`) does not parse.
    #[error("child specification {spec:?}: expected {expected}")]
    ChildSpec {
        /// The specification as given.
        spec: String,
        /// Its expected shape, for the message.
        expected: &'static str,
    },
    /// A sample folder without samples.
    #[error("{}: no samples", root.display())]
    NoSamples {
        /// The dataset's root folder.
        root: PathBuf,
    },
    /// A sample without the ground truth an experiment needs.
    #[error("sample {sample} has no left disparity")]
    NoGroundTruth {
        /// The sample's id.
        sample: String,
    },
    /// A protocol's aggregate without the metric a table reports.
    #[error("{protocol} has no metric {key}")]
    MissingMetric {
        /// The protocol's name.
        protocol: &'static str,
        /// The metric's key in the aggregate (`d1`, `bad3_all`).
        key: &'static str,
    },
    /// The weights the PyTorch run loads are not known (the model spec names no file).
    #[error("no weights for the PyTorch run: the model spec names no file")]
    NoPytorchWeights,
    /// One configuration of a table failed (`what` says which).
    #[error("{what}")]
    Measuring {
        /// The configuration, in words.
        what: String,
        /// Why it failed.
        #[source]
        source: Box<BenchError>,
    },
}

impl BenchError {
    /// `File` for an io error on `path`.
    pub fn file(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> BenchError {
        let path = path.into();
        move |source| BenchError::File { path, source }
    }

    /// The message with its causes, each once (`a: b: c`), for a table cell.
    pub fn with_causes(&self) -> String {
        stereo_io::error::with_causes(self)
    }
}

/// The crate's result, failing with [`BenchError`] by default.
pub type Result<T, E = BenchError> = std::result::Result<T, E>;
