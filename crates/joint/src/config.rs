//! The joint networks' configurations and presets: `sdnet` and `ssmdnet` (the widths of the
//! first author's DSSMD re-implementations) and their `-tiny` versions (for CPUs and tests).

use netcore::norm::NormKind;
use serde::{Deserialize, Serialize};

/// SDNet's shape, and SSMDNet's (the same encoders, decoders and airlight head; its fusion
/// block has the 1/8 width and its U-Net the widths below 1/8). The code's widths are 32 (stem, 1/2), 64 (1/4), 128 (1/8), 256 (1/16),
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
    Ssmdnet(SdNetConfig),
}

/// The names [`JointConfig::preset`] knows.
pub const PRESETS: [&str; 4] = ["sdnet", "sdnet-tiny", "ssmdnet", "ssmdnet-tiny"];

/// Inputs are padded to a multiple of this (six stride-2 stages in both networks).
pub const SDNET_MULTIPLE: usize = 64;

impl JointConfig {
    pub fn preset(name: &str) -> Option<Self> {
        let code = SdNetConfig {
            widths: [32, 64, 128, 256, 256, 512],
            redirect: 32,
            max_disp: 192,
            norm: NormKind::Batch,
            airlight: [64, 48, 32, 16],
        };
        // For CPUs: a quarter of the widths (the airlight head a half).
        let tiny = SdNetConfig {
            widths: [8, 16, 32, 64, 64, 128],
            redirect: 8,
            airlight: [32, 24, 16, 8],
            ..code.clone()
        };
        Some(match name {
            "sdnet" => JointConfig::Sdnet(code),
            "sdnet-tiny" => JointConfig::Sdnet(tiny),
            "ssmdnet" => JointConfig::Ssmdnet(code),
            "ssmdnet-tiny" => JointConfig::Ssmdnet(tiny),
            _ => return None,
        })
    }

    /// The shape either network is built from.
    pub fn shape(&self) -> &SdNetConfig {
        match self {
            JointConfig::Sdnet(c) | JointConfig::Ssmdnet(c) => c,
        }
    }

    /// The `network` name of training configs and registry specs.
    pub fn name(&self) -> &'static str {
        match self {
            JointConfig::Sdnet(_) => "sdnet",
            JointConfig::Ssmdnet(_) => "ssmdnet",
        }
    }

    /// The multiple every input side is padded to.
    pub fn multiple(&self) -> usize {
        SDNET_MULTIPLE
    }

    /// Bounds that keep a hostile file from asking for an absurd network.
    pub fn validate(&self) -> Result<(), String> {
        let (c, n) = (self.shape(), self.name());
        if let Some(w) = c.widths.iter().find(|w| !(2..=2048).contains(*w)) {
            return Err(format!("{n} widths: {w} is outside 2…2048"));
        }
        if c.widths[0] % 2 != 0 {
            return Err(format!(
                "{n} widths[0] = {}: even (the full-resolution decoder stage has half of it)",
                c.widths[0]
            ));
        }
        if matches!(self, JointConfig::Ssmdnet(_)) && c.widths[2] < 8 {
            return Err(format!(
                "{n} widths[2] = {}: at least 8 (the fusion's attention divides it by 8)",
                c.widths[2]
            ));
        }
        if !(1..=2048).contains(&c.redirect) {
            return Err(format!("{n} redirect = {}: 1…2048", c.redirect));
        }
        if !(8..=1024).contains(&c.max_disp) || c.max_disp % 8 != 0 {
            return Err(format!(
                "{n} max_disp = {}: a multiple of 8 from 8 to 1024",
                c.max_disp
            ));
        }
        if let Some(w) = c.airlight.iter().find(|w| !(1..=1024).contains(*w)) {
            return Err(format!("{n} airlight widths: {w} is outside 1…1024"));
        }
        if c.norm == NormKind::Group && c.widths.iter().any(|w| w % 8 != 0) {
            return Err(format!(
                "{n} norm = group needs widths that are multiples of 8"
            ));
        }
        Ok(())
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
            assert!(j.contains(&format!("\"network\":\"{}\"", c.name())), "{j}");
            assert_eq!(serde_json::from_str::<JointConfig>(&j).unwrap(), c);
        }
        let mut c = JointConfig::preset("sdnet").unwrap().shape().clone();
        c.max_disp = 100;
        assert!(
            JointConfig::Sdnet(c)
                .validate()
                .unwrap_err()
                .contains("multiple of 8")
        );
    }
}
