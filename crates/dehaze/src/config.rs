//! The two networks' configurations and their presets: `aod-net` (fixed: 1,761 parameters),
//! `ffa-net` (the official 3 groups × 19 blocks × 64 channels), `ffa-tiny` (for CPUs and tests).

use netcore::ConfigError;
use serde::{Deserialize, Serialize};

/// FFA-Net's shape. The official code asserts 3 groups; its `__main__` and README use 19 blocks,
/// `net/option.py` defaults to 20.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FfaConfig {
    /// Groups of basic blocks whose outputs the fusion attention weighs (3, the only valid count).
    #[serde(default = "default_groups")]
    pub groups: usize,
    /// Basic blocks in each group (19).
    #[serde(default = "default_blocks")]
    pub blocks: usize,
    /// Channels of every block (64).
    #[serde(default = "default_dim")]
    pub dim: usize,
    /// Normalise the input with the official data pipeline's mean and std (the global residual
    /// then adds the normalised input, as the code does).
    #[serde(default = "default_true")]
    pub normalize_input: bool,
}

fn default_groups() -> usize {
    3
}
fn default_blocks() -> usize {
    19
}
fn default_dim() -> usize {
    64
}
fn default_true() -> bool {
    true
}

/// The official pipeline's `Normalize(mean, std)` of the hazy input.
pub const FFA_MEAN: [f32; 3] = [0.64, 0.6, 0.58];
/// The std of that normalisation, per RGB channel (see [`FFA_MEAN`]).
pub const FFA_STD: [f32; 3] = [0.14, 0.15, 0.152];

/// Which dehazer.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "network", rename_all = "kebab-case")]
pub enum DehazeConfig {
    /// AOD-Net, which has no options (`network = "aod-net"`).
    AodNet,
    /// FFA-Net of the given shape (`network = "ffa-net"`).
    FfaNet(FfaConfig),
}

/// The names [`DehazeConfig::preset`] knows.
pub const PRESETS: [&str; 3] = ["aod-net", "ffa-net", "ffa-tiny"];

impl DehazeConfig {
    /// The configuration a [`PRESETS`] name stands for; `None` for any other name.
    pub fn preset(name: &str) -> Option<Self> {
        let ffa = |blocks, dim| {
            DehazeConfig::FfaNet(FfaConfig {
                groups: 3,
                blocks,
                dim,
                normalize_input: true,
            })
        };
        Some(match name {
            "aod-net" => DehazeConfig::AodNet,
            "ffa-net" => ffa(19, 64),
            // For CPUs: two blocks a group, 16 channels (attention bottlenecks of 2 and 1).
            "ffa-tiny" => ffa(2, 16),
            _ => return None,
        })
    }

    /// Bounds that keep a hostile file from asking for an absurd network.
    pub fn validate(&self) -> Result<(), ConfigError> {
        match self {
            DehazeConfig::AodNet => Ok(()),
            DehazeConfig::FfaNet(f) => {
                if f.groups != 3 {
                    return Err(ConfigError::value(
                        "ffa groups",
                        f.groups,
                        "the official FFA-Net fuses exactly 3",
                    ));
                }
                if !(1..=64).contains(&f.blocks) {
                    return Err(ConfigError::value("ffa blocks", f.blocks, "1 to 64"));
                }
                if !(16..=512).contains(&f.dim) || f.dim % 16 != 0 {
                    return Err(ConfigError::value(
                        "ffa dim",
                        f.dim,
                        "a multiple of 16 from 16 to 512 (the fusion attention divides it by 16)",
                    ));
                }
                Ok(())
            }
        }
    }

    /// The `network` key this configuration is trained under: `aod-net` or `ffa-net`.
    pub fn name(&self) -> &'static str {
        match self {
            DehazeConfig::AodNet => "aod-net",
            DehazeConfig::FfaNet(_) => "ffa-net",
        }
    }
}
