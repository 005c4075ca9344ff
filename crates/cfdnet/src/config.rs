//! Network configuration and its presets: `raft-stereo` (the official defaults), `cfdnet` (the
//! "simplified RAFT-Stereo" this crate trains) and `tiny` (for CPUs and tests).

use burn::config::Config;
use netcore::ConfigError;
pub use netcore::norm::NormKind;
use serde::{Deserialize, Serialize};

/// Which attentive feature converter follows the matching encoder.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ConverterKind {
    /// No converter: plain RAFT-Stereo.
    None,
    /// The paper's: PA = σ(Conv3×3(F)), CA = σ(Conv1×1(avgpool F)), F̃ = F + (F + Conv F)·PA·CA.
    Paper,
    /// FFA-Net's attention: 1×1 bottlenecks with reduction 8, channel attention before pixel
    /// attention.
    Ffa,
}

/// Everything that shapes the network. `hidden_dims` lists the GRU widths **finest level
/// first** (level 0 runs at 1/2^n_downsample); RAFT-Stereo's `--hidden_dims` lists them
/// coarsest first, which only matters when they differ.
#[derive(Config, Debug, PartialEq)]
pub struct RaftStereoConfig {
    /// Hidden-state channels of each GRU level; entries past `n_gru_layers` are unused.
    #[config(default = "vec![128, 128, 128]")]
    pub hidden_dims: Vec<usize>,
    /// GRU levels (1–3), each at half the resolution of the one before.
    #[config(default = 3)]
    pub n_gru_layers: usize,
    /// The disparity field lives at 1/2^n_downsample of the input.
    #[config(default = 2)]
    pub n_downsample: usize,
    /// Levels of the correlation pyramid, each halving the right view's width (at most 8).
    #[config(default = 4)]
    pub corr_levels: usize,
    /// Taps either side of the current match at every level, in that level's pixels (2r + 1
    /// taps, r at most 32).
    #[config(default = 4)]
    pub corr_radius: usize,
    /// Normalisation in the context encoder, and in the whole trunk with a shared backbone.
    #[config(default = "NormKind::Batch")]
    pub context_norm: NormKind,
    /// Normalisation in the matching-feature encoder; unused with a shared backbone.
    #[config(default = "NormKind::Instance")]
    pub feature_norm: NormKind,
    /// One trunk for context and matching features (the realtime model).
    #[config(default = false)]
    pub shared_backbone: bool,
    /// Update the coarse GRUs extra times per iteration.
    #[config(default = false)]
    pub slow_fast_gru: bool,
    /// Widths of the encoder stages: stem and layer1, layer2, layer3 (and the context levels).
    #[config(default = "vec![64, 96, 128]")]
    pub encoder_dims: Vec<usize>,
    /// Channels of the matching features that feed the correlation volume.
    #[config(default = 256)]
    pub feature_dim: usize,
    /// Output width of the motion encoder (its inner convs use half of it).
    #[config(default = 128)]
    pub motion_dim: usize,
    /// Hidden width of the flow and mask heads.
    #[config(default = 256)]
    pub head_dim: usize,
    /// Refinement iterations at inference.
    #[config(default = 12)]
    pub iters: usize,
    /// The attentive converter on the matching features (`none`: plain RAFT-Stereo).
    #[config(default = "ConverterKind::None")]
    pub converter: ConverterKind,
    /// Channel reduction of the FFA converter's attention bottlenecks (the paper's converter has
    /// none: its channel attention is full width).
    #[config(default = 8)]
    pub converter_reduction: usize,
}

/// The names [`RaftStereoConfig::preset`] knows.
pub const PRESETS: [&str; 5] = ["raft-stereo", "realtime", "cfdnet", "tiny", "small"];

impl RaftStereoConfig {
    /// A named configuration (see docs/cfdnet.md for the reasons behind each).
    pub fn preset(name: &str) -> Option<Self> {
        let base = RaftStereoConfig::new();
        Some(match name {
            "raft-stereo" => base,
            // The official realtime model: shared backbone, 1/8 resolution, two GRU levels,
            // slow-fast updates, 7 iterations.
            "realtime" => base
                .with_shared_backbone(true)
                .with_n_downsample(3)
                .with_n_gru_layers(2)
                .with_slow_fast_gru(true)
                .with_iters(7),
            // The "simplified RAFT-Stereo" of the paper, which does not define it: two GRU
            // levels instead of three, the paper's N = 12 iterations, the converter on the
            // matching features. Everything else as RAFT-Stereo.
            "cfdnet" => base
                .with_n_gru_layers(2)
                .with_converter(ConverterKind::Paper),
            // For CPUs: 1/8 resolution, narrow layers, a small correlation window.
            "tiny" => base
                .with_hidden_dims(vec![48, 48])
                .with_n_gru_layers(2)
                .with_n_downsample(3)
                .with_corr_levels(3)
                .with_corr_radius(3)
                .with_context_norm(NormKind::Instance)
                .with_encoder_dims(vec![16, 24, 48])
                .with_feature_dim(64)
                .with_motion_dim(48)
                .with_head_dim(64)
                .with_iters(8)
                .with_converter(ConverterKind::Paper),
            // For CPUs, where `tiny`'s 1/8 field is too coarse for bad-3: `tiny`'s widths at
            // RAFT-Stereo's 1/4 resolution, with four correlation levels so that the coarsest
            // still reaches ±96 px.
            "small" => RaftStereoConfig::preset("tiny")?
                .with_n_downsample(2)
                .with_corr_levels(4),
            _ => return None,
        })
    }

    /// The factor between the input and the disparity field.
    pub fn factor(&self) -> usize {
        1 << self.n_downsample
    }

    /// Correlation channels the motion encoder sees.
    pub fn corr_planes(&self) -> usize {
        self.corr_levels * (2 * self.corr_radius + 1)
    }

    /// Checks the combinations the network cannot build.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !(1..=3).contains(&self.n_gru_layers) {
            return Err(ConfigError::value(
                "n_gru_layers",
                self.n_gru_layers,
                "1, 2 or 3",
            ));
        }
        if self.hidden_dims.len() < self.n_gru_layers {
            return Err(ConfigError::invalid(
                "hidden_dims",
                format!(
                    "hidden_dims has {} entries but n_gru_layers = {}",
                    self.hidden_dims.len(),
                    self.n_gru_layers
                ),
            ));
        }
        if !(1..=3).contains(&self.n_downsample) {
            return Err(ConfigError::value(
                "n_downsample",
                self.n_downsample,
                "1, 2 or 3",
            ));
        }
        if self.encoder_dims.len() != 3 || self.encoder_dims.contains(&0) {
            return Err(ConfigError::invalid(
                "encoder_dims",
                "encoder_dims needs three positive widths",
            ));
        }
        if self.corr_levels == 0 {
            return Err(ConfigError::invalid(
                "corr_levels",
                "corr_levels must be at least 1",
            ));
        }
        if self.motion_dim < 4 || !self.motion_dim.is_multiple_of(2) {
            return Err(ConfigError::value(
                "motion_dim",
                self.motion_dim,
                "an even width ≥ 4",
            ));
        }
        let groups_ok = |c: usize| c.is_multiple_of(8);
        for (name, norm) in [
            ("context_norm", self.context_norm),
            ("feature_norm", self.feature_norm),
        ] {
            if norm == NormKind::Group && !self.encoder_dims.iter().all(|&c| groups_ok(c)) {
                return Err(ConfigError::invalid(
                    name,
                    format!("{name} = group needs encoder_dims divisible by 8"),
                ));
            }
        }
        if self.converter != ConverterKind::None
            && (self.converter_reduction == 0 || self.feature_dim < self.converter_reduction)
        {
            return Err(ConfigError::invalid(
                "converter_reduction",
                format!(
                    "converter_reduction = {} must be in 1..=feature_dim",
                    self.converter_reduction
                ),
            ));
        }
        if self.iters == 0 {
            return Err(ConfigError::invalid("iters", "iters must be at least 1"));
        }
        // A configuration read from a file must not make the network's allocation unbounded:
        // RAFT-Stereo's widest layer has 256 channels, its deepest search 4 levels × radius 4.
        let widths = self.hidden_dims.iter().chain(&self.encoder_dims).chain([
            &self.feature_dim,
            &self.motion_dim,
            &self.head_dim,
        ]);
        if let Some(w) = widths.max().filter(|&&w| w > MAX_WIDTH) {
            return Err(ConfigError::invalid(
                "widths",
                format!("a layer width of {w} exceeds {MAX_WIDTH}"),
            ));
        }
        if self.hidden_dims.len() > 3 || self.corr_levels > 8 || self.corr_radius > 32 {
            return Err(ConfigError::invalid(
                "hidden_dims, corr_levels, corr_radius",
                format!(
                    "{} hidden_dims, corr_levels = {}, corr_radius = {}: at most 3, 8 and 32",
                    self.hidden_dims.len(),
                    self.corr_levels,
                    self.corr_radius
                ),
            ));
        }
        if self.iters > 1000 {
            return Err(ConfigError::value("iters", self.iters, "at most 1000"));
        }
        Ok(())
    }
}

/// The widest layer a configuration may ask for (16× RAFT-Stereo's widest).
pub const MAX_WIDTH: usize = 4096;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_validate_and_differ_where_documented() {
        for p in PRESETS {
            let c = RaftStereoConfig::preset(p).unwrap();
            c.validate().unwrap_or_else(|e| panic!("{p}: {e}"));
        }
        let raft = RaftStereoConfig::preset("raft-stereo").unwrap();
        assert_eq!(
            (
                raft.n_gru_layers,
                raft.n_downsample,
                raft.corr_planes(),
                raft.factor()
            ),
            (3, 2, 36, 4)
        );
        assert_eq!(raft.converter, ConverterKind::None);
        let tiny = RaftStereoConfig::preset("tiny").unwrap();
        assert_eq!((tiny.factor(), tiny.corr_planes()), (8, 21));
        let small = RaftStereoConfig::preset("small").unwrap();
        assert_eq!((small.factor(), small.corr_planes()), (4, 28));
        assert!(RaftStereoConfig::preset("huge").is_none());
        assert!(raft.clone().with_n_gru_layers(4).validate().is_err());
        assert!(raft.clone().with_hidden_dims(vec![128]).validate().is_err());
        assert!(raft.with_motion_dim(7).validate().is_err());
    }
}
