//! Fog options shared by `fog` and `synth`. They fill a [`FogSpec`], so the flags follow the
//! rules and messages of the configs' `[fog]` tables.

use clap::Args;
use fogsynth::FogSpec;
use fogsynth::params::parse_airlight;

#[derive(Args, Debug, Clone)]
pub struct FogOptArgs {
    /// Invalid disparity (NaN, ≤ 0, inf): infinite (T = 0, pixel = airlight), clamp:D (the first
    /// author's rule, D = 0.1 px), or nearest (depth of the nearest valid pixel).
    #[arg(long, value_name = "POLICY")]
    pub sky: Option<String>,
    /// Blend in linear light: decode sRGB before, encode after (off: the first author's protocol).
    #[arg(long)]
    pub linear: bool,
    /// Path length: planar depth (default) or ray (Euclidean length of the viewing ray).
    #[arg(long, value_name = "planar|ray")]
    pub distance: Option<String>,
    /// Guided filter of the transmission on the clean image, radius and eps (Foggy Cityscapes:
    /// 20,1e-3, i.e. a 41-pixel window).
    #[arg(long, value_name = "R,EPS")]
    pub guided: Option<String>,
    /// Heterogeneous fog: height:scale=H[,camera_height=h][,pitch=DEG] (β decays with height
    /// above the ground, integrated exactly; the data's camera height when not given) or
    /// noise:scale=S[,amp=A][,octaves=N][,step=S] (3-D noise modulating β, midpoint rule with
    /// the given step).
    #[arg(long, value_name = "PROFILE")]
    pub beta_profile: Option<String>,
}

impl FogOptArgs {
    /// `spec` with these options set.
    pub fn apply(&self, spec: FogSpec) -> FogSpec {
        FogSpec {
            sky: self.sky.clone(),
            linear: self.linear,
            distance: self.distance.clone(),
            guided: self.guided.clone(),
            beta_profile: self.beta_profile.clone(),
            ..spec
        }
    }
}

/// Parses the airlight argument for clap.
pub fn airlight(s: &str) -> Result<[f32; 3], fogsynth::ParseError> {
    parse_airlight(s)
}
