//! Fog parameters fitted from real foggy images: per image, the extinction coefficient β and
//! the airlight A of the scattering model `I = J·T + A·(1 − T)`, `T = exp(−β·z)`, from the foggy
//! image and its depth, with the clean image of the same scene when one was recorded
//! (PixelAccurateDepth has both), with a confidence; over a dataset, a manifest of the fitted
//! values and their distribution, which `fogsynth` can draw new fog from (`fitted:FILE`).
//!
//! It renders no fog (that is `fogsynth`) and removes none (that is `dehaze`); depth comes
//! from the data.

#![warn(missing_docs)]

pub mod dataset;
mod envelope;
pub(crate) mod error;
pub mod estimate;

pub use dataset::{CleanSource, Row, fit_dataset, manifest_csv, summary_json};
pub use error::{FitError, Result};
pub use estimate::{Fit, FitOptions, Method, Observation, fit};
