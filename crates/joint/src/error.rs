//! The crate's one error type: what went wrong and where.

use std::path::PathBuf;

/// Why a joint network cannot be configured, loaded, trained or run.
#[derive(Debug, thiserror::Error)]
pub enum JointError {
    /// A network configuration that cannot be built.
    #[error("config: {0}")]
    Config(String),
    /// A network configuration the network cannot build (the field at fault and why).
    #[error("config: {0}")]
    InvalidConfig(#[source] netcore::ConfigError),
    /// A `[loss]` table whose keys do not apply to the network's loss.
    #[error("loss: {0}")]
    LossKeys(#[source] toml::de::Error),
    /// A training crop the network's strides do not divide.
    #[error("augment.crop = [{}, {}]: {network} needs multiples of {multiple}", crop[0], crop[1])]
    Crop {
        /// `augment.crop`, `[height, width]` in pixels.
        crop: [usize; 2],
        /// The config's `network`.
        network: &'static str,
        /// [`JointConfig::multiple`](crate::JointConfig::multiple) of that network, pixels.
        multiple: usize,
    },
    /// A training config without the rendered fog the network learns from.
    #[error(
        "{network} learns transmission and airlight from fog rendered on the fly: add a [fog] table"
    )]
    NeedsFog {
        /// The config's `network`.
        network: &'static str,
    },
    /// A loss of one network asked of another network.
    #[error("the [loss] table is of another network")]
    LossOfAnotherNetwork,
    /// A network output without a disparity to score.
    #[error("the network gave no disparity")]
    NoDisparity,
    /// A training step of `network` whose loss cannot be computed.
    #[error("config: {network}: {source}")]
    Step {
        /// `sdnet`, `ssmdnet` or `foggystereo`.
        network: &'static str,
        /// Why: a loss of another network, or an output without a disparity.
        #[source]
        source: Box<JointError>,
    },
    /// A weight file that cannot be used.
    #[error("{}: {reason}", path.display())]
    Weights {
        /// The weight file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// A network that could not be written as ONNX (`weights` names the file it came from).
    #[error("{}: {source}", weights.display())]
    Export {
        /// The weights being exported.
        weights: std::path::PathBuf,
        /// What could not be written.
        #[source]
        source: onnx::OnnxError,
    },
    /// A weight file's container that cannot be read or written (the error names the file).
    #[error(transparent)]
    Record(#[from] netcore::RecordError),
    /// The shared training loop's failure (config, data, device).
    #[error(transparent)]
    Train(#[from] train::TrainError),
    /// A device name that gives no device (not built in, unknown, a bad index).
    #[error(transparent)]
    Device(#[from] netcore::device::DeviceError),
    /// An image pair the network cannot take.
    #[error("image {width}x{height}: {reason}")]
    Image {
        /// The left view's width, pixels.
        width: usize,
        /// The left view's height, pixels.
        height: usize,
        /// What is wrong: the right view's size, a side under 2 px, a missing or unreadable output.
        reason: String,
    },
}
