//! The joint networks' configurations and presets: `sdnet` (the widths of the first author's
//! DSSMD re-implementation) and `sdnet-tiny` (for CPUs and tests).

use netcore::norm::NormKind;
use serde::{Deserialize, Serialize};

/// SDNet's shape. The code's widths are 32 (stem, 1/2), 64 (1/4), 128 (1/8), 256 (1/16),
/// 256 (1/32), 512 (1/64), a 32-channel redirection of the left 1/8 features beside the
/// correlation, and an airlight head of 64, 48, 32, 16 channels.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SdNetConfig {
    /// Encoder widths at 1/2, 1/4, 1/8, 1/16, 1/32 and 1/64.
    pub widths: [usize; 6],
    /// Channels of the left 1/8 features concatenated with the correlation.
    pub redirect: usize,
    /// Largest disparity: the 1/8 correlation spans `max_disp / 8` candidates (192 → 24).
    pub max_disp: usize,
    /// Normalisation of the residual blocks and the airlight head (the code: batch).
    pub norm: NormKind,
    /// Widths of the airlight head's four stride-2 convolutions.
    pub airlight: [usize; 4],
}

/// Which joint network.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "network", rename_all = "kebab-case")]
pub enum JointConfig {
    Sdnet(SdNetConfig),
}

/// The names [`JointConfig::preset`] knows.
pub const PRESETS: [&str; 2] = ["sdnet", "sdnet-tiny"];

/// Inputs are padded to a multiple of this (six stride-2 stages).
pub const SDNET_MULTIPLE: usize = 64;

impl JointConfig {
    pub fn preset(name: &str) -> Option<Self> {
        Some(match name {
            "sdnet" => JointConfig::Sdnet(SdNetConfig {
                widths: [32, 64, 128, 256, 256, 512],
                redirect: 32,
                max_disp: 192,
                norm: NormKind::Batch,
                airlight: [64, 48, 32, 16],
            }),
            // For CPUs: a quarter of the widths (the airlight head a half).
            "sdnet-tiny" => JointConfig::Sdnet(SdNetConfig {
                widths: [8, 16, 32, 64, 64, 128],
                redirect: 8,
                max_disp: 192,
                norm: NormKind::Batch,
                airlight: [32, 24, 16, 8],
            }),
            _ => return None,
        })
    }

    /// The `network` name of training configs and registry specs.
    pub fn name(&self) -> &'static str {
        match self {
            JointConfig::Sdnet(_) => "sdnet",
        }
    }

    /// The multiple every input side is padded to.
    pub fn multiple(&self) -> usize {
        match self {
            JointConfig::Sdnet(_) => SDNET_MULTIPLE,
        }
    }

    /// Bounds that keep a hostile file from asking for an absurd network.
    pub fn validate(&self) -> Result<(), String> {
        match self {
            JointConfig::Sdnet(c) => {
                if let Some(w) = c.widths.iter().find(|w| !(2..=2048).contains(*w)) {
                    return Err(format!("sdnet widths: {w} is outside 2…2048"));
                }
                if c.widths[0] % 2 != 0 {
                    return Err(format!(
                        "sdnet widths[0] = {}: even (the full-resolution decoder stage has half of it)",
                        c.widths[0]
                    ));
                }
                if !(1..=2048).contains(&c.redirect) {
                    return Err(format!("sdnet redirect = {}: 1…2048", c.redirect));
                }
                if !(8..=1024).contains(&c.max_disp) || c.max_disp % 8 != 0 {
                    return Err(format!(
                        "sdnet max_disp = {}: a multiple of 8 from 8 to 1024",
                        c.max_disp
                    ));
                }
                if let Some(w) = c.airlight.iter().find(|w| !(1..=1024).contains(*w)) {
                    return Err(format!("sdnet airlight widths: {w} is outside 1…1024"));
                }
                if c.norm == NormKind::Group && c.widths.iter().any(|w| w % 8 != 0) {
                    return Err("sdnet norm = group needs widths that are multiples of 8".into());
                }
                Ok(())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_validate_and_round_trip_through_json() {
        for p in PRESETS {
            let c = JointConfig::preset(p).unwrap();
            c.validate().unwrap();
            let j = serde_json::to_string(&c).unwrap();
            assert!(j.contains("\"network\":\"sdnet\""), "{j}");
            assert_eq!(serde_json::from_str::<JointConfig>(&j).unwrap(), c);
        }
        let JointConfig::Sdnet(mut c) = JointConfig::preset("sdnet").unwrap();
        c.max_disp = 100;
        assert!(
            JointConfig::Sdnet(c)
                .validate()
                .unwrap_err()
                .contains("multiple of 8")
        );
    }
}
