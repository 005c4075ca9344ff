//! The joint networks' configurations and presets: `sdnet` and `ssmdnet` (the widths of the
//! first author's DSSMD re-implementations), `foggystereo` (widths of our choosing: its code is
//! unpublished) and their `-tiny` versions (for CPUs and tests).

use netcore::ConfigError;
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

/// How FoggyStereo renders the defogged image of a disparity candidate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Render {
    /// `ln|I − L∞| + β·Z` (= `ln|J − L∞|` at the true depth): bounded, the losses' form.
    Log,
    /// `(I − L∞·(1 − T)) / T` with `T = e^(−β·Z)`: the image itself, which grows as `e^(β·Z)`
    /// (keep `max_optical_depth` near 3 with it).
    Linear,
}

/// FoggyStereo's shape. Its paper gives the boxes (a warped-feature cost volume, a scattering
/// head, a fog volume of per-candidate renders, both aggregated in 3-D, fused by their variance
/// along disparity) but not the backbone or any width: every field here is our choice
/// (docs/joint.md lists them).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FoggyStereoConfig {
    /// Widths of the feature trunk's residual blocks at 1/2 and 1/4.
    pub features: [usize; 2],
    /// Channels of each view's 1/4 features in the cost volume (it concatenates the two).
    pub unary: usize,
    /// Channels of the cost and fog volumes (their hourglasses run at twice this below 1/4).
    pub volume: usize,
    /// Widths of the scattering head's six convolutions (strides 2, 1, 2, 1, 2, 1).
    pub scattering: [usize; 6],
    /// Largest disparity: `max_disp / 4` candidates at 1/4 (192 → 48), a multiple of 32 so the
    /// hourglass can halve them three times.
    pub max_disp: usize,
    /// How the fog volume renders each candidate (the presets: `log`).
    pub render: Render,
    /// Optical depths `β·Z` above this are clamped (candidates near zero disparity are at
    /// infinite depth).
    pub max_optical_depth: f32,
    /// `β·f·b` (pixels: `β·Z = β·f·b / d`) is this times a softplus, so that its typical values
    /// (the first author's SceneFlow fog: 2…32 px) are reached from a unit-scale activation.
    pub beta_scale: f32,
    /// Normalisation of the trunk, the scattering head and the 3-D convolutions.
    pub norm: NormKind,
}

/// Which joint network.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "network", rename_all = "kebab-case")]
pub enum JointConfig {
    /// SDNet: both encoders to 1/64, decoded to disparity and to transmission.
    Sdnet(SdNetConfig),
    /// SSMDNet: SDNet's fields; its encoders stop at 1/8, where they are fused.
    Ssmdnet(SdNetConfig),
    /// FoggyStereo: cost and fog volumes at 1/4.
    Foggystereo(FoggyStereoConfig),
}

/// The names [`JointConfig::preset`] knows.
pub const PRESETS: [&str; 6] = [
    "sdnet",
    "sdnet-tiny",
    "ssmdnet",
    "ssmdnet-tiny",
    "foggystereo",
    "foggystereo-tiny",
];

/// Inputs are padded to a multiple of this (six stride-2 stages in both networks).
pub const SDNET_MULTIPLE: usize = 64;

/// FoggyStereo's: 1/4 features, then three halvings in the hourglass.
pub const FOGGYSTEREO_MULTIPLE: usize = 32;

impl JointConfig {
    /// The configuration one of [`PRESETS`] names; `None` for any other name.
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
        // PSMNet-like widths (FoggyStereo compares itself with PSMNet); tiny: a quarter.
        let foggy = FoggyStereoConfig {
            features: [32, 64],
            unary: 32,
            volume: 32,
            scattering: [32, 32, 64, 64, 128, 128],
            max_disp: 192,
            render: Render::Log,
            max_optical_depth: 5.0,
            beta_scale: 10.0,
            norm: NormKind::Batch,
        };
        let foggy_tiny = FoggyStereoConfig {
            features: [16, 32],
            unary: 8,
            volume: 8,
            scattering: [8, 8, 16, 16, 32, 32],
            ..foggy.clone()
        };
        Some(match name {
            "sdnet" => JointConfig::Sdnet(code),
            "sdnet-tiny" => JointConfig::Sdnet(tiny),
            "ssmdnet" => JointConfig::Ssmdnet(code),
            "ssmdnet-tiny" => JointConfig::Ssmdnet(tiny),
            "foggystereo" => JointConfig::Foggystereo(foggy),
            "foggystereo-tiny" => JointConfig::Foggystereo(foggy_tiny),
            _ => return None,
        })
    }

    /// The `network` name of training configs and registry specs.
    pub fn name(&self) -> &'static str {
        match self {
            JointConfig::Sdnet(_) => "sdnet",
            JointConfig::Ssmdnet(_) => "ssmdnet",
            JointConfig::Foggystereo(_) => "foggystereo",
        }
    }

    /// The multiple every input side is padded to.
    pub fn multiple(&self) -> usize {
        match self {
            JointConfig::Foggystereo(_) => FOGGYSTEREO_MULTIPLE,
            _ => SDNET_MULTIPLE,
        }
    }

    /// The largest disparity the network can output.
    pub fn max_disp(&self) -> usize {
        match self {
            JointConfig::Sdnet(c) | JointConfig::Ssmdnet(c) => c.max_disp,
            JointConfig::Foggystereo(c) => c.max_disp,
        }
    }

    /// Bounds that keep a hostile file from asking for an absurd network.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let n = self.name();
        let c = match self {
            JointConfig::Sdnet(c) | JointConfig::Ssmdnet(c) => c,
            JointConfig::Foggystereo(c) => return validate_foggystereo(c),
        };
        let field = |f: &str| format!("{n} {f}");
        if let Some(w) = c.widths.iter().find(|w| !(2..=2048).contains(*w)) {
            return Err(ConfigError::invalid(
                field("widths"),
                format!("{n} widths: {w} is outside 2…2048"),
            ));
        }
        if c.widths[0] % 2 != 0 {
            return Err(ConfigError::value(
                field("widths[0]"),
                c.widths[0],
                "even (the full-resolution decoder stage has half of it)",
            ));
        }
        if matches!(self, JointConfig::Ssmdnet(_)) && c.widths[2] < 8 {
            return Err(ConfigError::value(
                field("widths[2]"),
                c.widths[2],
                "at least 8 (the fusion's attention divides it by 8)",
            ));
        }
        if !(1..=2048).contains(&c.redirect) {
            return Err(ConfigError::value(field("redirect"), c.redirect, "1…2048"));
        }
        if !(8..=1024).contains(&c.max_disp) || c.max_disp % 8 != 0 {
            return Err(ConfigError::value(
                field("max_disp"),
                c.max_disp,
                "a multiple of 8 from 8 to 1024",
            ));
        }
        if let Some(w) = c.airlight.iter().find(|w| !(1..=1024).contains(*w)) {
            return Err(ConfigError::invalid(
                field("airlight"),
                format!("{n} airlight widths: {w} is outside 1…1024"),
            ));
        }
        if c.norm == NormKind::Group && c.widths.iter().any(|w| w % 8 != 0) {
            return Err(ConfigError::invalid(
                field("norm"),
                format!("{n} norm = group needs widths that are multiples of 8"),
            ));
        }
        Ok(())
    }
}

fn validate_foggystereo(c: &FoggyStereoConfig) -> Result<(), ConfigError> {
    let n = "foggystereo";
    let field = |f: &str| format!("{n} {f}");
    // The 3-D layers hold 27·(2·volume)² weights each: a few hundred channels is already beyond
    // any accelerator's memory for the volumes, so a file asking for more is refused before any
    // allocation.
    let widths = c.features.iter().chain(&c.scattering);
    if let Some(w) = widths.into_iter().find(|w| !(1..=1024).contains(*w)) {
        return Err(ConfigError::invalid(
            field("widths"),
            format!("{n} widths: {w} is outside 1…1024"),
        ));
    }
    if let Some(w) = [c.unary, c.volume].iter().find(|w| !(1..=256).contains(*w)) {
        return Err(ConfigError::invalid(
            field("unary / volume"),
            format!("{n} unary / volume width {w}: outside 1…256"),
        ));
    }
    if c.render == Render::Linear && c.max_optical_depth > 5.0 {
        return Err(ConfigError::invalid(
            field("max_optical_depth"),
            format!(
                "{n} max_optical_depth = {} with render = \"linear\": at most 5 (the render grows as e^(β·Z))",
                c.max_optical_depth
            ),
        ));
    }
    if c.scattering[5] < 2 {
        return Err(ConfigError::value(
            field("scattering[5]"),
            c.scattering[5],
            "at least 2 (each branch has half of it)",
        ));
    }
    if !(32..=1024).contains(&c.max_disp) || !c.max_disp.is_multiple_of(32) {
        return Err(ConfigError::value(
            field("max_disp"),
            c.max_disp,
            "a multiple of 32 from 32 to 1024",
        ));
    }
    if !(c.max_optical_depth > 0.0 && c.max_optical_depth <= 20.0) {
        return Err(ConfigError::value(
            field("max_optical_depth"),
            c.max_optical_depth,
            "in (0, 20]",
        ));
    }
    if !(c.beta_scale > 0.0 && c.beta_scale <= 1000.0) {
        return Err(ConfigError::value(
            field("beta_scale"),
            c.beta_scale,
            "in (0, 1000]",
        ));
    }
    if c.norm == NormKind::Group
        && [c.features[0], c.features[1], c.volume, 2 * c.volume]
            .iter()
            .chain(&c.scattering)
            .any(|w| w % 8 != 0)
    {
        return Err(ConfigError::invalid(
            field("norm"),
            format!("{n} norm = group needs widths that are multiples of 8"),
        ));
    }
    Ok(())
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
        let JointConfig::Sdnet(mut c) = JointConfig::preset("sdnet").unwrap() else {
            unreachable!()
        };
        c.max_disp = 100;
        assert!(
            JointConfig::Sdnet(c)
                .validate()
                .unwrap_err()
                .to_string()
                .contains("multiple of 8")
        );
        let JointConfig::Foggystereo(mut f) = JointConfig::preset("foggystereo").unwrap() else {
            unreachable!()
        };
        f.max_disp = 200;
        let e = JointConfig::Foggystereo(f.clone())
            .validate()
            .unwrap_err()
            .to_string();
        assert!(e.contains("multiple of 32"), "{e}");
        f.max_disp = 192;
        f.volume = 1000;
        let e = JointConfig::Foggystereo(f)
            .validate()
            .unwrap_err()
            .to_string();
        assert!(e.contains("1000"), "{e}");
    }
}
