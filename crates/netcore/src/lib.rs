//! What fogbench's networks share below their architectures: the convolution every network
//! uses, with its training path for narrow layers ([`conv`]) and burn's side of the Winograd
//! kernels, forward and backward ([`winograd`]), FFA-Net's feature attention and
//! basic block (FFA-Net's and SSMDNet's, [`attention`]), the normalisation layers
//! ([`norm`]), images in and out of a network ([`image`]), module paths as burn's visitors walk
//! them ([`paths`]), the weight-file container every network's files use ([`record`]: a magic,
//! JSON metadata, weights by path, the optimizer state, a SHA-256 trailer), one family of such
//! files holding a trained network with the metadata all of them record ([`family`]), and the
//! restricted reader of PyTorch `.pth` state dicts ([`pth`]), and time per layer kind while
//! profiling ([`profile`]), and the burn device a name such as `cpu` or `wgpu:1` means, for
//! inference and training alike ([`device`]). It holds no block that only one
//! network uses and interprets no network's configuration: each network crate owns its own.
#![warn(missing_docs)]

pub mod attention;
pub mod conv;
pub mod device;
pub mod family;
pub mod image;
pub mod norm;
pub mod paths;
pub mod profile;
pub mod pth;
pub mod record;
pub mod winograd;

pub use family::ConfigError;
pub use paths::PathStack;
pub use record::{PickleError, RecordError};
