//! Classical stereo models that need no training: semi-global matching (Hirschmüller 2008) with
//! census or AD-census costs, block matching, and the dark-channel-prior dehazer (He et al.
//! 2009) that turns any matcher into a dehaze-then-match pipeline.
//!
//! Every model implements [`matcher::Matcher`]; the registry that names them lives in the
//! `models` crate. Nothing here reads files or knows datasets.

#![warn(missing_docs)]

pub mod bm;
pub mod census;
pub mod dcp;
pub mod gray;
pub mod postproc;
pub mod sgm;

pub use bm::{BlockMatching, BmParams};
pub use dcp::{DcpParams, Dehazed, Dehazer};
pub use sgm::{Sgm, SgmParams};
