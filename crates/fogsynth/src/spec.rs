//! A fog condition as configuration files and command lines write it (the `[fog]` tables of
//! `fogbench train` and `fogbench bench`, the flags of `fogbench fog` and `synth`, the Python
//! sampler), turned into a [`FogPlan`] by one set of rules and applied to one in-memory pair.

use crate::error::{FogError, Result};
use crate::pair::{FoggedPair, PairInput, fog_pair};
use crate::params::{BetaProfile, Distance, FogOptions, SkyPolicy, parse_airlight, parse_guided};
use crate::plan::{AirlightSource, BetaSource, FogPlan, named_preset, parse_range};
use serde::{Deserialize, Serialize};
use stereo_io::{Calibration, Dataset, DisparityMap, Image, LayoutKind};

/// A camera's height above the ground (scene units) and pitch (degrees): what a height profile
/// without `camera_height=…` takes from the data.
pub type CameraHeight = (f64, f64);

/// The camera height of a dataset, where its layout knows one: FlyingShapes' marker, else the
/// layout's descriptor (`datasets/layouts.toml`).
pub fn camera_height(ds: &Dataset) -> Option<CameraHeight> {
    if ds.layout == LayoutKind::FlyingShapes {
        let text =
            std::fs::read_to_string(ds.root.join(stereo_io::layout::FLYINGSHAPES_MARKER)).ok()?;
        let m: flyingshapes::Manifest = serde_json::from_str(&text).ok()?;
        return Some((m.config.camera_height(), 0.0));
    }
    let d = stereo_io::descriptor::for_layout(ds.layout);
    d.camera_height.map(|h| (h, d.pitch.unwrap_or(0.0)))
}

/// A number, or a `LO:HI` range written as a string.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Amount {
    /// The same value for every sample.
    Value(f64),
    /// `LO:HI`, drawn uniformly per sample.
    Range(String),
}

/// Grey airlight, a `LO:HI` grey range, or an `[r, g, b]` colour.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Airlight {
    /// The same grey for every sample, 0–1.
    Grey(f64),
    /// The same `[r, g, b]` for every sample, 0–1.
    Colour([f64; 3]),
    /// Text: a `LO:HI` grey range drawn per sample, or a fixed `A` or `R,G,B`.
    Range(String),
}

/// One fog condition. Exactly one of `preset`, `beta` or `visibility` says how dense it is.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FogSpec {
    /// `dssmd-sceneflow` or `dssmd-kitti`: the first author's β and airlight sets; or
    /// `fitted:FILE`, pairs fitted from real images by `fogbench fit-fog`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub preset: Option<String>,
    /// β in 1/m, fixed or `LO:HI`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub beta: Option<Amount>,
    /// Visibility in metres (β = ln 20 / V), fixed or `LO:HI`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub visibility: Option<Amount>,
    /// Airlight, 0–1; default the preset's, else 1 (white).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub airlight: Option<Airlight>,
    /// `preset` (the preset's fixed f and B, its default) or `dataset` (each sample's own).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub calibration: Option<String>,
    /// Focal length in pixels replacing every sample's; needs `baseline` too.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub focal: Option<f64>,
    /// Baseline in metres (or scene units) replacing every sample's; needs `focal` too.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub baseline: Option<f64>,
    /// `infinite`, `clamp:D` or `nearest`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sky: Option<String>,
    /// `planar` or `ray`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub distance: Option<String>,
    /// Blend in linear light (sRGB decoded before, encoded after).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub linear: bool,
    /// `R,EPS`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub guided: Option<String>,
    /// `homogeneous`, `height:…` or `noise:…`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub beta_profile: Option<String>,
    /// Scene-normalised density: β per sample such that the median transmission over its valid
    /// ground-truth pixels is this value, in (0, 1); instead of `preset`, `beta`, `visibility`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub median_transmission: Option<f64>,
    /// ImageNet-C's depth-agnostic fog at this severity (1–5), byte for byte the
    /// `imagecorruptions` package's; nothing else may be given with it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub imagenet_c: Option<u32>,
}

fn bad(reason: impl Into<String>) -> FogError {
    FogError::InvalidParameter(reason.into())
}

impl FogSpec {
    /// A fixed homogeneous fog of visibility `v` metres.
    pub fn visibility(v: f64) -> Self {
        FogSpec {
            visibility: Some(Amount::Value(v)),
            ..Default::default()
        }
    }

    /// The plan this condition draws each sample's fog from, seeded by `seed`, for data whose
    /// camera height is unknown.
    pub fn plan(&self, seed: u64) -> Result<FogPlan> {
        self.plan_for(seed, None)
    }

    /// The plan for data whose camera sits at `camera` (see [`camera_height`]): a height
    /// profile without `camera_height=…` takes it (and its pitch, unless one is given).
    pub fn plan_for(&self, seed: u64, camera: Option<CameraHeight>) -> Result<FogPlan> {
        if let Some(s) = self.imagenet_c {
            return self.imagenet_c_plan(s, seed);
        }
        if self.median_transmission.is_some()
            && (self.preset.is_some() || self.beta.is_some() || self.visibility.is_some())
        {
            return Err(bad(
                "give median_transmission or preset, beta or visibility, not both",
            ));
        }
        let p = match &self.preset {
            Some(name) => Some(named_preset(name)?),
            None => None,
        };
        let beta = match (&self.beta, &self.visibility, &p) {
            (Some(_), Some(_), _) => return Err(bad("give beta or visibility, not both")),
            (Some(Amount::Value(b)), None, _) => BetaSource::Fixed(*b),
            (Some(Amount::Range(r)), None, _) => {
                let (lo, hi) = parse_range(r)?;
                BetaSource::Range(lo, hi)
            }
            (None, Some(Amount::Value(v)), _) if *v > 0.0 => {
                BetaSource::Fixed(crate::params::beta_from_visibility(*v))
            }
            (None, Some(Amount::Value(v)), _) => {
                return Err(bad(format!("visibility {v} must be positive")));
            }
            (None, Some(Amount::Range(r)), _) => {
                let (lo, hi) = parse_range(r)?;
                if lo <= 0.0 {
                    return Err(bad("visibility range must be positive"));
                }
                BetaSource::VisibilityRange(lo, hi)
            }
            (None, None, Some(p)) => p.beta.clone(),
            (None, None, None) if self.median_transmission.is_some() => {
                BetaSource::MedianTransmission(self.median_transmission.unwrap_or(f64::NAN))
            }
            (None, None, None) => {
                return Err(bad(
                    "say how dense the fog is: a fog condition needs preset, beta or visibility (each fixed or LO:HI)",
                ));
            }
        };
        if let BetaSource::Fixed(b) = beta
            && !(b >= 0.0 && b.is_finite())
        {
            return Err(bad(format!("beta must be a finite number ≥ 0, got {b}")));
        }
        let airlight = match (&self.airlight, &p) {
            (Some(Airlight::Grey(a)), _) => AirlightSource::Fixed([*a as f32; 3]),
            (Some(Airlight::Colour(c)), _) => {
                AirlightSource::Fixed([c[0] as f32, c[1] as f32, c[2] as f32])
            }
            (Some(Airlight::Range(r)), _) if r.contains(':') => {
                let (lo, hi) = parse_range(r)?;
                AirlightSource::Range(lo as f32, hi as f32)
            }
            (Some(Airlight::Range(r)), _) => AirlightSource::Fixed(parse_airlight(r)?),
            (None, Some(p)) => p.airlight.clone(),
            (None, None) => AirlightSource::Fixed([1.0; 3]),
        };
        let calib = match (self.focal, self.baseline, self.calibration.as_deref()) {
            (Some(f), Some(b), _) => Some((f, b)),
            (Some(_), None, _) | (None, Some(_), _) => {
                return Err(bad("give focal and baseline together"));
            }
            (None, None, None | Some("preset")) => p.as_ref().and_then(|p| p.calib),
            (None, None, Some("dataset")) => None,
            (None, None, Some(o)) => {
                return Err(bad(format!("calibration {o:?}: preset or dataset")));
            }
        };
        let default_sky = p.as_ref().map_or(SkyPolicy::Infinite, |p| p.sky);
        let mut opts = FogOptions {
            sky: match &self.sky {
                Some(s) => s.parse::<SkyPolicy>()?,
                None => default_sky,
            },
            linear: self.linear,
            distance: match &self.distance {
                Some(s) => s.parse::<Distance>()?,
                None => Distance::Planar,
            },
            guided: match &self.guided {
                Some(s) => Some(parse_guided(s)?),
                None => None,
            },
            profile: match &self.beta_profile {
                Some(s) => s.parse::<BetaProfile>()?,
                None => BetaProfile::Homogeneous,
            },
        };
        if let BetaProfile::Height {
            camera_height,
            pitch_deg,
            ..
        } = &mut opts.profile
            && camera_height.is_nan()
        {
            let (h, pitch) = camera.ok_or_else(|| {
                bad("the height profile needs camera_height=… for this data (no default is known)")
            })?;
            *camera_height = h;
            if *pitch_deg == 0.0 {
                *pitch_deg = pitch;
            }
        }
        let plan = FogPlan {
            beta,
            airlight,
            opts,
            calib,
            seed,
        };
        if matches!(plan.beta, BetaSource::MedianTransmission(_)) {
            plan.validate()?;
        }
        Ok(plan)
    }

    /// ImageNet-C's fog ignores depth, camera and airlight: any other key is refused rather
    /// than silently unused.
    fn imagenet_c_plan(&self, severity: u32, seed: u64) -> Result<FogPlan> {
        let others = FogSpec {
            imagenet_c: None,
            ..self.clone()
        };
        if others != FogSpec::default() {
            let json = serde_json::to_string(&others).unwrap_or_default();
            return Err(bad(format!(
                "imagenet_c is screen-space fog with no depth: leave out every other fog key (got {json})"
            )));
        }
        let plan = FogPlan {
            beta: BetaSource::ImagenetC(severity),
            airlight: AirlightSource::Fixed([1.0; 3]),
            opts: FogOptions::default(),
            calib: None,
            seed,
        };
        plan.validate()?;
        Ok(plan)
    }
}

impl FogPlan {
    /// The calibration the fog uses for a sample whose own is `own` (the plan's fixed f and B
    /// replace it when the plan has them).
    pub fn calibration_for(&self, own: Option<Calibration>) -> Result<Calibration> {
        let c = match (self.calib, own) {
            (Some((f, b)), own) => {
                let mut c = own.unwrap_or_else(|| Calibration::new(f, b, 0.0, "fixed"));
                c.focal = f;
                c.baseline = b;
                c.source = format!("fixed f={f}, B={b}");
                c
            }
            (None, Some(c)) => c,
            (None, None) => {
                return Err(bad("the sample has no calibration and the fog fixes none"));
            }
        };
        c.validate()?;
        Ok(c)
    }

    /// Fogs one pair with the fog drawn for `id`.
    pub fn fog(
        &self,
        id: &str,
        left: &Image,
        right: &Image,
        disp_left: &DisparityMap,
        disp_right: Option<&DisparityMap>,
        own_calib: Option<Calibration>,
    ) -> Result<FoggedPair> {
        let mut d = self.draw(id);
        if let BetaSource::ImagenetC(s) = self.beta {
            return imagenet_c_pair(left, right, s, d.numpy_seed(), disp_right.is_some());
        }
        let calib = self.calibration_for(own_calib)?;
        if let BetaSource::MedianTransmission(t) = self.beta {
            d.params.beta = crate::plan::beta_for_median_transmission(t, disp_left, &calib)?;
        }
        fog_pair(
            &PairInput {
                left,
                right,
                disp_left,
                disp_right,
                calib: &calib,
            },
            &d.params,
            &self.opts,
            d.salt,
        )
    }
}

/// Both views fogged ImageNet-C's way with one numpy seed, hence one fractal: a screen-space
/// fog, identical in both views. It has no transmission (the vectors are empty).
fn imagenet_c_pair(
    left: &Image,
    right: &Image,
    severity: u32,
    numpy_seed: u32,
    right_given: bool,
) -> Result<FoggedPair> {
    if (left.width, left.height) != (right.width, right.height) {
        return Err(bad(format!(
            "size mismatch: left image is {}x{} but the right image is {}x{}",
            left.width, left.height, right.width, right.height
        )));
    }
    let view = |img: &Image| {
        crate::imagenet_c::fog_image(img, severity, u64::from(numpy_seed))
            .map_err(|e| bad(e.to_string()))
    };
    Ok(FoggedPair {
        left: view(left)?,
        right: view(right)?,
        t_left: Vec::new(),
        t_right: Vec::new(),
        right_source: if right_given {
            crate::pair::RightDisparity::Given
        } else {
            crate::pair::RightDisparity::Warped
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> std::result::Result<FogSpec, toml::de::Error> {
        toml::from_str(s)
    }

    #[test]
    fn config_tables_become_plans() {
        let p = parse("visibility = 45\nairlight = 0.9")
            .unwrap()
            .plan(1)
            .unwrap();
        assert!(
            matches!(p.beta, BetaSource::Fixed(b) if (b - 2.995_732_273_553_991 / 45.0).abs() < 1e-12)
        );
        assert_eq!(p.airlight, AirlightSource::Fixed([0.9; 3]));
        let p = parse("preset = \"dssmd-sceneflow\"\ncalibration = \"dataset\"")
            .unwrap()
            .plan(1)
            .unwrap();
        assert!(p.calib.is_none() && matches!(p.opts.sky, SkyPolicy::Clamp(_)));
        let p = parse("preset = \"dssmd-kitti\"").unwrap().plan(1).unwrap();
        assert_eq!(p.calib, Some((721.277, 0.54)));
        let p = parse("beta = \"0.01:0.1\"\nairlight = [1.0, 0.9, 0.8]")
            .unwrap()
            .plan(1)
            .unwrap();
        assert_eq!(p.beta, BetaSource::Range(0.01, 0.1));
        assert_eq!(p.airlight, AirlightSource::Fixed([1.0, 0.9, 0.8]));
        for wrong in [
            "beta = 0.1\nvisibility = 20",
            "preset = \"nope\"",
            "airlight = 1.0",
            "visibility = -3",
            "beta = 0.1\nfocal = 100",
            "beta = 0.1\nsky = \"sometimes\"",
        ] {
            assert!(parse(wrong).unwrap().plan(1).is_err(), "{wrong}");
        }
        assert!(parse("betta = 0.1").is_err(), "unknown keys are refused");
    }

    #[test]
    fn imagenet_c_and_median_transmission_are_fog_kinds() {
        let p = parse("imagenet_c = 3").unwrap().plan(7).unwrap();
        assert_eq!(p.beta, BetaSource::ImagenetC(3));
        assert!(parse("imagenet_c = 6").unwrap().plan(7).is_err());
        let e = parse("imagenet_c = 2\nairlight = 0.9")
            .unwrap()
            .plan(7)
            .unwrap_err()
            .to_string();
        assert!(e.contains("imagenet_c") && e.contains("airlight"), "{e}");
        let p = parse("median_transmission = 0.4\nairlight = 0.9")
            .unwrap()
            .plan(7)
            .unwrap();
        assert_eq!(p.beta, BetaSource::MedianTransmission(0.4));
        for wrong in [
            "median_transmission = 0.4\nvisibility = 20",
            "median_transmission = 1.0",
            "median_transmission = 0",
        ] {
            assert!(parse(wrong).unwrap().plan(1).is_err(), "{wrong}");
        }
        // An in-memory pair: both views get the same fractal (equal views stay equal), and the
        // seed follows from (plan seed, id): another id gives another fog.
        let mut img = Image::new(40, 36, 3);
        for (i, v) in img.data.iter_mut().enumerate() {
            *v = (i % 251) as f32 / 255.0;
        }
        let disp = DisparityMap::from_vec(40, 36, vec![4.0; 40 * 36]);
        let plan = parse("imagenet_c = 4").unwrap().plan(7).unwrap();
        let a = plan.fog("a", &img, &img, &disp, None, None).unwrap();
        assert_eq!(a.left.data, a.right.data);
        assert!(a.t_left.is_empty());
        let seed = plan.draw("a").numpy_seed();
        let direct = crate::imagenet_c::fog_image(&img, 4, u64::from(seed)).unwrap();
        assert_eq!(a.left.data, direct.data);
        let b = plan.fog("b", &img, &img, &disp, None, None).unwrap();
        assert_ne!(a.left.data, b.left.data);
    }
}
