//! Fog parameters and rendering options, with the text forms the CLI and manifests use.
//!
//! Every option defaults to the first author's protocol (Magicboomliu/DSSMD): homogeneous fog on
//! planar depth, sRGB values blended as they are, no smoothing of the transmission.

use crate::error::{FogError, ParseError, Result};
use std::fmt;
use std::str::FromStr;

/// ln(20): the meteorological optical range V of fog with attenuation β is ln(20)/β ≈ 2.996/β.
pub const LN20: f64 = 2.995_732_273_553_991;

/// Attenuation coefficient (1/m) of fog with visibility `v` metres.
pub fn beta_from_visibility(v: f64) -> f64 {
    LN20 / v
}

/// Visibility (m) of fog with attenuation `beta` (infinite for β = 0).
pub fn visibility_from_beta(beta: f64) -> f64 {
    if beta > 0.0 {
        LN20 / beta
    } else {
        f64::INFINITY
    }
}

/// What invalid disparity (NaN, ≤ 0, ±inf) means for the depth used by the fog.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SkyPolicy {
    /// Infinitely far: T = 0, the pixel becomes airlight.
    Infinite,
    /// The first author's rule: invalid disparity becomes `D` px (D = 0.1 in DSSMD).
    Clamp(f32),
    /// Depth of the nearest valid pixel (exact Euclidean nearest).
    Nearest,
}

impl FromStr for SkyPolicy {
    type Err = ParseError;
    fn from_str(s: &str) -> std::result::Result<Self, ParseError> {
        match s {
            "infinite" => Ok(SkyPolicy::Infinite),
            "nearest" => Ok(SkyPolicy::Nearest),
            "clamp" => Ok(SkyPolicy::Clamp(0.1)),
            _ => match s.strip_prefix("clamp:").map(str::parse::<f32>) {
                Some(Ok(d)) if d > 0.0 && d.is_finite() => Ok(SkyPolicy::Clamp(d)),
                Some(_) => Err(ParseError::OutOfRange(format!(
                    "clamp:D needs a positive disparity D, got {s:?}"
                ))),
                None => Err(ParseError::Unknown {
                    what: "sky policy".into(),
                    got: s.to_string(),
                    known: "infinite, clamp:D, nearest".into(),
                }),
            },
        }
    }
}

impl fmt::Display for SkyPolicy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SkyPolicy::Infinite => f.write_str("infinite"),
            SkyPolicy::Clamp(d) => write!(f, "clamp:{d}"),
            SkyPolicy::Nearest => f.write_str("nearest"),
        }
    }
}

/// The path length the fog acts over.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Distance {
    /// Planar depth Z (the first author's protocol).
    Planar,
    /// Euclidean length of the viewing ray, `Z·√(f² + (u−cx)² + (v−cy)²)/f` (Foggy Cityscapes).
    Ray,
}

impl FromStr for Distance {
    type Err = ParseError;
    fn from_str(s: &str) -> std::result::Result<Self, ParseError> {
        match s {
            "planar" | "depth" => Ok(Distance::Planar),
            "ray" => Ok(Distance::Ray),
            _ => Err(ParseError::Unknown {
                what: "distance".into(),
                got: s.to_string(),
                known: "planar, ray".into(),
            }),
        }
    }
}

/// How β varies in space. β given on the command line is the value at the ground (height) or
/// the mean (noise).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BetaProfile {
    /// The same β everywhere (the first author's protocol).
    Homogeneous,
    /// β(h) = β·exp(−h/scale), h the height above the ground; integrated exactly along rays.
    Height {
        /// Scale height (scene units, metres): β falls by 1/e per `scale` of height.
        scale: f64,
        /// Camera height above the ground (scene units); NaN until taken from the data
        /// ([`FogSpec::plan_for`](crate::FogSpec::plan_for)).
        camera_height: f64,
        /// Camera pitch in degrees, positive looking down.
        pitch_deg: f64,
    },
    /// β(x) = β·max(0, 1 + amplitude·n(x/scale)), n a 3-D fractal value noise in [−1, 1] fixed in
    /// world coordinates; integrated by the midpoint rule with `step` (scene units).
    Noise {
        /// Feature size of the noise (scene units; default 10).
        scale: f64,
        /// Relative variation of β, 0–1 (`amp`, default 0.5).
        amplitude: f64,
        /// Octaves of the fractal noise, 1–8 (default 3).
        octaves: u32,
        /// Integration step along the ray (scene units, at least [`MIN_NOISE_STEP`]; default 0.5).
        step: f64,
    },
}

fn kv(s: &str) -> std::result::Result<Vec<(String, f64)>, ParseError> {
    s.split(',')
        .filter(|p| !p.trim().is_empty())
        .map(|p| {
            let (k, v) = p
                .split_once('=')
                .ok_or_else(|| ParseError::Syntax(format!("{p:?} is not key=value")))?;
            let v: f64 = v
                .trim()
                .parse()
                .map_err(|_| ParseError::Syntax(format!("{k}={v} is not a number")))?;
            Ok((k.trim().to_string(), v))
        })
        .collect()
}

impl FromStr for BetaProfile {
    type Err = ParseError;
    fn from_str(s: &str) -> std::result::Result<Self, ParseError> {
        if s == "homogeneous" {
            return Ok(BetaProfile::Homogeneous);
        }
        let (kind, rest) = s.split_once(':').unwrap_or((s, ""));
        let items = kv(rest)?;
        let get = |k: &str| items.iter().find(|(n, _)| n == k).map(|(_, v)| *v);
        let known: &[&str] = match kind {
            "height" => &["scale", "camera_height", "pitch"],
            "noise" => &["scale", "amp", "octaves", "step"],
            _ => {
                return Err(ParseError::Unknown {
                    what: "beta profile".into(),
                    got: s.to_string(),
                    known: "homogeneous, height:…, noise:…".into(),
                });
            }
        };
        if let Some((k, _)) = items.iter().find(|(k, _)| !known.contains(&k.as_str())) {
            return Err(ParseError::Unknown {
                what: format!("{kind} parameter"),
                got: k.clone(),
                known: format!("known: {}", known.join(", ")),
            });
        }
        let positive = |k: &str, v: f64| {
            if v > 0.0 && v.is_finite() {
                Ok(v)
            } else {
                Err(ParseError::OutOfRange(format!(
                    "{k} must be positive, got {v}"
                )))
            }
        };
        match kind {
            "height" => Ok(BetaProfile::Height {
                scale: positive(
                    "scale",
                    get("scale").ok_or_else(|| {
                        ParseError::Syntax("height: needs scale=H (metres)".into())
                    })?,
                )?,
                camera_height: get("camera_height")
                    .map(|v| positive("camera_height", v))
                    .transpose()?
                    .unwrap_or(f64::NAN),
                pitch_deg: {
                    let p = get("pitch").unwrap_or(0.0);
                    if !(-90.0..=90.0).contains(&p) {
                        return Err(ParseError::OutOfRange(format!(
                            "pitch must be in [-90, 90] degrees, got {p}"
                        )));
                    }
                    p
                },
            }),
            _ => {
                let amplitude = get("amp").unwrap_or(0.5);
                if !(0.0..=1.0).contains(&amplitude) {
                    return Err(ParseError::OutOfRange(format!(
                        "amp must be in [0, 1], got {amplitude}"
                    )));
                }
                let octaves = get("octaves").unwrap_or(3.0);
                if !(1.0..=8.0).contains(&octaves) || octaves.fract() != 0.0 {
                    return Err(ParseError::OutOfRange(format!(
                        "octaves must be an integer in 1..8, got {octaves}"
                    )));
                }
                Ok(BetaProfile::Noise {
                    scale: positive("scale", get("scale").unwrap_or(10.0))?,
                    amplitude,
                    octaves: octaves as u32,
                    step: {
                        // Each pixel integrates depth/step samples of fractal noise; below
                        // 5 cm a deep scene takes hours for no visible change.
                        let step = positive("step", get("step").unwrap_or(0.5))?;
                        if step < MIN_NOISE_STEP {
                            return Err(ParseError::OutOfRange(format!(
                                "step must be at least {MIN_NOISE_STEP} (scene units), got {step}"
                            )));
                        }
                        step
                    },
                })
            }
        }
    }
}

/// The finest integration step of the `noise` profile (scene units, metres).
pub const MIN_NOISE_STEP: f64 = 0.05;

impl fmt::Display for BetaProfile {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BetaProfile::Homogeneous => f.write_str("homogeneous"),
            BetaProfile::Height {
                scale,
                camera_height,
                pitch_deg,
            } => {
                write!(
                    f,
                    "height:scale={scale},camera_height={camera_height},pitch={pitch_deg}"
                )
            }
            BetaProfile::Noise {
                scale,
                amplitude,
                octaves,
                step,
            } => {
                write!(
                    f,
                    "noise:scale={scale},amp={amplitude},octaves={octaves},step={step}"
                )
            }
        }
    }
}

/// Rendering options, all off by default (the first author's protocol).
#[derive(Clone, Debug, PartialEq)]
pub struct FogOptions {
    /// What invalid disparity means for depth (default: infinitely far).
    pub sky: SkyPolicy,
    /// Decode sRGB to linear light before blending, encode after.
    pub linear: bool,
    /// Path length the fog acts over (default: planar depth).
    pub distance: Distance,
    /// Guided filter of T on the clean image: (radius, eps); Foggy Cityscapes uses window 41
    /// (radius 20) and eps 1e-3.
    pub guided: Option<(usize, f32)>,
    /// How β varies in space (default: homogeneous).
    pub profile: BetaProfile,
}

impl FogOptions {
    /// Whether the one-pass kernel serves these options (homogeneous fog, no guided filter,
    /// sRGB blend, a sky that needs no neighbours): the first author's protocol and its
    /// ray-distance variant.
    pub fn one_pass(&self) -> bool {
        self.profile == BetaProfile::Homogeneous
            && self.guided.is_none()
            && !self.linear
            && self.sky != SkyPolicy::Nearest
    }
}

impl Default for FogOptions {
    fn default() -> Self {
        FogOptions {
            sky: SkyPolicy::Infinite,
            linear: false,
            distance: Distance::Planar,
            guided: None,
            profile: BetaProfile::Homogeneous,
        }
    }
}

impl FogOptions {
    /// One-line description recorded in the manifest.
    pub fn describe(&self) -> String {
        let guided = match self.guided {
            Some((r, e)) => format!("{r}:{e}"),
            None => "none".into(),
        };
        format!(
            "distance={};linear={};guided={guided};profile={}",
            match self.distance {
                Distance::Planar => "planar",
                Distance::Ray => "ray",
            },
            u8::from(self.linear),
            self.profile
        )
    }
}

/// Parses `R,EPS` for `--guided`.
pub fn parse_guided(s: &str) -> std::result::Result<(usize, f32), ParseError> {
    let (r, e) = s
        .split_once(',')
        .ok_or_else(|| ParseError::Syntax(format!("--guided takes R,EPS, got {s:?}")))?;
    let r: usize = r
        .trim()
        .parse()
        .map_err(|_| ParseError::Syntax(format!("bad guided radius {r:?}")))?;
    let e: f32 = e
        .trim()
        .parse()
        .map_err(|_| ParseError::Syntax(format!("bad guided eps {e:?}")))?;
    if r == 0 || e.is_nan() || e <= 0.0 {
        return Err(ParseError::OutOfRange(
            "guided radius and eps must be positive".into(),
        ));
    }
    Ok((r, e))
}

/// Parses `A` (grey) or `R,G,B` for `--airlight`.
pub fn parse_airlight(s: &str) -> std::result::Result<[f32; 3], ParseError> {
    let vals: Vec<f32> = s
        .split(',')
        .map(|v| {
            v.trim()
                .parse::<f32>()
                .map_err(|_| ParseError::Syntax(format!("bad airlight value {v:?}")))
        })
        .collect::<std::result::Result<_, _>>()?;
    match vals.as_slice() {
        [a] => Ok([*a; 3]),
        [r, g, b] => Ok([*r, *g, *b]),
        _ => Err(ParseError::Syntax(format!(
            "airlight takes A or R,G,B, got {s:?}"
        ))),
    }
}

/// Fog of one sample: attenuation (1/m, or 1/scene unit) and airlight in [0, 1].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FogParams {
    /// Attenuation β ≥ 0, 1/m (or 1/scene unit).
    pub beta: f64,
    /// Airlight L∞ as R, G, B in 0–1 (grey views take its BT.601 luma).
    pub airlight: [f32; 3],
}

impl FogParams {
    /// Errs unless β is finite and ≥ 0 and every airlight channel lies in [0, 1].
    pub fn validate(&self) -> Result<()> {
        if !(self.beta >= 0.0 && self.beta.is_finite()) {
            return Err(FogError::InvalidParameter(format!(
                "beta must be a finite number ≥ 0, got {}",
                self.beta
            )));
        }
        if let Some(a) = self.airlight.iter().find(|a| !(0.0..=1.0).contains(*a)) {
            return Err(FogError::InvalidParameter(format!(
                "airlight must lie in [0, 1], got {a}"
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_forms_round_trip_and_reject_nonsense() {
        for s in ["infinite", "nearest", "clamp:0.1"] {
            assert_eq!(s.parse::<SkyPolicy>().unwrap().to_string(), s);
        }
        assert_eq!("clamp".parse::<SkyPolicy>(), Ok(SkyPolicy::Clamp(0.1)));
        assert!("clamp:-1".parse::<SkyPolicy>().is_err());
        assert!("far".parse::<SkyPolicy>().is_err());
        let p: BetaProfile = "height:scale=50,camera_height=1.65".parse().unwrap();
        assert_eq!(
            p,
            BetaProfile::Height {
                scale: 50.0,
                camera_height: 1.65,
                pitch_deg: 0.0
            }
        );
        assert!("height:camera_height=1".parse::<BetaProfile>().is_err());
        assert!(
            "height:scale=5,scael=1"
                .parse::<BetaProfile>()
                .unwrap_err()
                .to_string()
                .contains("scael")
        );
        assert!("noise:amp=2".parse::<BetaProfile>().is_err());
        let n: BetaProfile = "noise:scale=4,amp=0.3".parse().unwrap();
        assert_eq!(n.to_string().parse::<BetaProfile>().unwrap(), n);
        assert_eq!(parse_airlight("0.8").unwrap(), [0.8; 3]);
        assert!(parse_airlight("1,2").is_err());
        assert!(
            FogParams {
                beta: -0.1,
                airlight: [1.0; 3]
            }
            .validate()
            .is_err()
        );
        assert!(
            FogParams {
                beta: 0.1,
                airlight: [1.2, 1.0, 1.0]
            }
            .validate()
            .is_err()
        );
        assert!((beta_from_visibility(45.0) - 0.066_571_83).abs() < 1e-7);
        assert!(parse_guided("20,1e-3").is_ok() && parse_guided("0,1").is_err());
    }
}
