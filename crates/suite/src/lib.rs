//! Benchmark suites: `fogbench bench CONFIG.toml` and `fogbench demo`.
//!
//! A TOML config names datasets (on disk, or FlyingShapes generated on the spot), fog
//! conditions (clean, presets, fixed β or visibility, visibility sweeps), models by their
//! registry names (trained first where asked, once per training seed) and the figures wanted;
//! datasets recorded in real fog may state their visibility. The run fogs each dataset once per condition through
//! fogsynth, predicts with every model through a content-addressed cache (model identity ×
//! input bytes), scores with the dataset's devkit protocol through metrics, and writes tables in
//! the paper's shapes (markdown, LaTeX, CSV; seed groups as mean ± std), a per-sample CSV,
//! robustness curves (synthetic sweeps and real visibility), qualitative
//! grids, the dehazing quality (PSNR, SSIM) of models with a dehazing stage, the fog-estimate
//! errors (transmission, airlight) of models that estimate the fog, the robustness scores of
//! named fog severities (`[[severity]]`: CE, rCE, RR, AUVC and their means against a reference
//! model, `scores`) with an offline `leaderboard.html`, and a report with provenance. A failing model or sample is a table cell marked failed
//! with its reason, not an aborted run. A run can be split into shards that each fog and
//! predict a deterministic slice of the samples into a shared cache ([`predict_shard`]); a plain
//! run afterwards only scores.
//!
//! It does not implement models, fog or metrics; it wires the crates that do.
#![warn(missing_docs)]

pub mod config;
pub mod error;
pub mod fog;
pub mod fog_scores;
pub mod grid;
pub mod leaderboard;
pub mod output;
pub mod plot;
pub mod predict;
pub mod prepare;
pub mod quality;
pub mod run;
pub mod scores;
pub mod severity;
pub mod table_csv;
pub mod tables;

pub use config::BenchConfig;
pub use error::{Result, SuiteError};
pub use output::{Provenance, Written, write};
pub use run::{Cell, Hooks, Results, ShardReport, predict_shard, run};
