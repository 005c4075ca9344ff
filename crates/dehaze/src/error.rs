//! The crate's one error type: what went wrong and where.

use std::path::PathBuf;

/// Why a dehazer cannot be configured, loaded, trained or run.
#[derive(Debug, thiserror::Error)]
pub enum DehazeError {
    /// A network configuration that cannot be built.
    #[error("config: {0}")]
    Config(String),
    /// A network configuration the network cannot build (the field at fault and why).
    #[error("config: {0}")]
    InvalidConfig(#[source] netcore::ConfigError),
    /// An official `.pth` that is not FFA-Net's.
    #[error("{}: {source}", path.display())]
    Detect {
        /// The state dict's file.
        path: PathBuf,
        /// Why its keys are not FFA-Net's.
        #[source]
        source: DetectError,
    },
    /// A weight file that cannot be used.
    #[error("{}: {reason}", path.display())]
    Weights {
        /// The weight file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// A dehazer that could not be written as ONNX (`weights` names the file it came from).
    #[error("{}: {source}", weights.display())]
    Export {
        /// The weights being exported.
        weights: PathBuf,
        /// What could not be written.
        #[source]
        source: onnx::OnnxError,
    },
    /// A weight file's container that cannot be read or written.
    #[error(transparent)]
    Record(#[from] netcore::RecordError),
    /// The shared training loop's failure (config, data, device).
    #[error(transparent)]
    Train(#[from] train::TrainError),
    /// A device name that gives no device (not built in, unknown, a bad index).
    #[error(transparent)]
    Device(#[from] netcore::device::DeviceError),
    /// An image that cannot be read or written.
    #[error(transparent)]
    Io(#[from] stereo_io::IoError),
    /// PSNR or SSIM that cannot be computed (mismatched sizes).
    #[error(transparent)]
    Metrics(#[from] metrics::MetricsError),
    /// An image the network cannot take.
    #[error("image {width}x{height}: {reason}")]
    Image {
        /// Its width in pixels.
        width: usize,
        /// Its height in pixels.
        height: usize,
        /// Why the network cannot take it.
        reason: String,
    },
}

/// Why an official state dict's FFA-Net configuration cannot be read off its keys.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum DetectError {
    /// The keys every FFA-Net state dict has are missing.
    #[error("not an FFA-Net state dict (no pre.0.weight / g1.gp.N.conv1.weight)")]
    NotFfaNet,
}
