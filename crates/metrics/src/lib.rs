//! Disparity and depth metrics, each under the exact protocol of the devkit or script it comes
//! from, so that a number from fogbench means what the same number means in a paper.
//!
//! Protocols (`sceneflow`, `dssmd`, `kitti2015`, `kitti2012`, `middlebury`, `eth3d`,
//! `raft-stereo`, `pixelaccurate`, `drivingstereo` and variants) fix the masks, the treatment of invalid
//! predictions, the thresholds and the aggregation (pooled over pixels, averaged per image, or
//! per distance bin). Samples are scored independently (in parallel) into small accumulators and
//! then aggregated, so a 200-frame folder never sits in memory. The crate also draws the KITTI
//! devkit's disparity and error colour maps, scores dehazed images against clean ones (PSNR,
//! SSIM as scikit-image computes them) and fog estimates against the rendered fog
//! (transmission MAE and RMSE, airlight error).
//!
//! Each protocol's samples carry a typed partial (pixel counts, the KITTI devkit's
//! accumulators, DSSMD's sums) that merges into the aggregate, and each protocol declares the
//! metrics it reports as [`MetricInfo`] (label, unit, percent or fraction, which direction is
//! better), which reports carry to the tables, figures and Python API that show them.
//!
//! It does not run models or fog; it reads predictions and ground truth and scores them.
#![warn(missing_docs)]

pub mod depth;
pub mod error;
pub mod fog;
pub mod info;
pub mod load;
pub mod pixel;
pub mod protocols;
pub mod quality;
pub mod report;
pub mod robustness;
pub mod sample;
pub mod viz;

pub use error::{MetricsError, Result};
pub use info::{Better, MetricInfo, Unit};
pub use protocols::{Accumulator, Protocol, evaluate};
pub use report::EvalReport;
pub use sample::EvalSample;
