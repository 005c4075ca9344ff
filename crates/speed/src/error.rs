//! Errors of the speed experiments: what failed, with the error that caused it as the source.

use std::path::PathBuf;
use std::process::ExitStatus;

type Cause = Box<dyn std::error::Error + Send + Sync>;

#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// A sample, image or disparity that could not be read or written.
    #[error(transparent)]
    Io(#[from] stereo_io::IoError),
    #[error(transparent)]
    Fog(#[from] fogsynth::FogError),
    /// A model that could not produce a disparity.
    #[error(transparent)]
    Match(#[from] matcher::MatchError),
    /// A model spec that does not build.
    #[error(transparent)]
    Models(#[from] models::ModelsError),
    #[error(transparent)]
    Metrics(#[from] metrics::MetricsError),
    /// The burn device of a network (`cpu`) could not be opened.
    #[error(transparent)]
    Device(#[from] train::TrainError),
    /// A tensor could not be read back to the host.
    #[error("reading a tensor back")]
    Tensor(#[source] burn::tensor::DataError),
    /// A file or folder of the experiment (copies, scratch output) could not be made.
    #[error("{}", path.display())]
    File {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// No temporary folder could be made.
    #[error("cannot make a temporary folder")]
    Scratch(#[source] std::io::Error),
    #[error("cannot start {threads} worker threads")]
    Threads {
        threads: usize,
        #[source]
        source: rayon::ThreadPoolBuildError,
    },
    /// A program (Python, the measuring fogbench process) could not be started.
    #[error("cannot start {program}")]
    Spawn {
        program: String,
        #[source]
        source: std::io::Error,
    },
    /// A reference script (numpy, OpenCV, PyTorch) exited with an error; `stderr` is the end
    /// of what it printed there.
    #[error("{} failed ({status}): {stderr}", script.display())]
    ScriptFailed {
        script: PathBuf,
        status: ExitStatus,
        stderr: String,
    },
    /// The process measuring one configuration (the command's hidden child mode) exited with an
    /// error; `stderr` is the end of what it printed there.
    #[error("the measuring process failed ({status}): {stderr}")]
    ChildFailed { status: ExitStatus, stderr: String },
    /// A reference script or measuring process printed something that is not what it should
    /// (no `key=value`, no JSON line, a bad number); `text` is what it printed.
    #[error("{what}: cannot read {text:?}")]
    Unparsed {
        what: String,
        text: String,
        #[source]
        source: Option<Cause>,
    },
    /// A network preset name that does not exist (`kind`: dehaze, joint, cfdnet).
    #[error("unknown {kind} preset {preset:?}; known: {}", known.join(", "))]
    UnknownPreset {
        kind: &'static str,
        preset: String,
        known: Vec<&'static str>,
    },
    /// A network configuration that cannot be run (its own validation's reason).
    #[error("{network}: {reason}")]
    Config { network: String, reason: String },
    /// An input size the network cannot take.
    #[error("size {h}x{w}: {network} needs multiples of {multiple}")]
    Size {
        network: String,
        h: usize,
        w: usize,
        multiple: usize,
    },
    /// A network configuration its network cannot build (its own validation's error).
    #[error("{network}: {source}")]
    InvalidConfig {
        network: String,
        #[source]
        source: dehaze::ConfigError,
    },
    /// A joint network's training setup that cannot be used (its `[loss]` table).
    #[error("{network}: {source}")]
    Joint {
        network: String,
        #[source]
        source: Box<joint::JointError>,
    },
    /// A training step whose loss could not be computed (the network's own error).
    #[error("{network}: training step: {source}")]
    Loss {
        network: String,
        #[source]
        source: Box<joint::JointError>,
    },
    #[error("phase {0:?}: inference or train-step")]
    UnknownPhase(String),
    /// The child mode's specification (`LEFT,RIGHT,MAX_DISP`, `PRESET/PHASE`) does not parse.
    #[error("child specification {spec:?}: expected {expected}")]
    ChildSpec {
        spec: String,
        expected: &'static str,
    },
    /// A sample folder without samples.
    #[error("{}: no samples", root.display())]
    NoSamples { root: PathBuf },
    /// A sample without the ground truth an experiment needs.
    #[error("sample {sample} has no left disparity")]
    NoGroundTruth { sample: String },
    /// A protocol's aggregate without the metric a table reports.
    #[error("{protocol} has no metric {key}")]
    MissingMetric {
        protocol: &'static str,
        key: &'static str,
    },
    /// The weights the PyTorch run loads are not known (the model spec names no file).
    #[error("no weights for the PyTorch run: the model spec names no file")]
    NoPytorchWeights,
    /// One configuration of a table failed (`what` says which).
    #[error("{what}")]
    Measuring {
        what: String,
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

pub type Result<T, E = BenchError> = std::result::Result<T, E>;
