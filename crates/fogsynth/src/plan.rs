//! How each sample's fog is chosen: fixed values, ranges, or the first author's preset lists,
//! drawn from (seed, sample id) alone so shards, thread counts and resumed runs agree.

use crate::error::{FogError, ParseError};
use crate::params::{FogOptions, FogParams, SkyPolicy, beta_from_visibility};
use stereo_io::seed::{Rng, sample_seed};
use stereo_io::{Calibration, DisparityMap};

/// Where β comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum BetaSource {
    /// The same β (1/m) for every sample.
    Fixed(f64),
    /// Uniform in [lo, hi].
    Range(f64, f64),
    /// Uniform visibility in [lo, hi] metres, β = ln 20 / V.
    VisibilityRange(f64, f64),
    /// One of these, uniformly.
    Set(Vec<f64>),
    /// One (β, airlight) pair of these, uniformly: fog fitted from real images
    /// (`fitted:FILE`); the airlight comes from the same pair unless one is given.
    Fitted(std::sync::Arc<Vec<(f64, [f32; 3])>>),
    /// β chosen per sample so that the median transmission over its valid ground-truth pixels
    /// is this T in (0, 1): β = −ln T / median(z) ([`beta_for_median_transmission`]), so a
    /// 2 m room and an 80 m street get the same share of fog.
    MedianTransmission(f64),
    /// ImageNet-C's screen-space fog at this severity (1–5, [`crate::imagenet_c`]): no β and
    /// no depth; the numpy seed is [`Draw::numpy_seed`].
    ImagenetC(u32),
}

/// Where the (grey or colour) airlight comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum AirlightSource {
    /// The same (R, G, B) airlight, 0–1, for every sample.
    Fixed([f32; 3]),
    /// Grey, uniform in [lo, hi].
    Range(f32, f32),
    /// Grey, one of these.
    Set(Vec<f32>),
    /// The airlight of the fitted pair β was drawn from ([`BetaSource::Fitted`]).
    Fitted,
}

/// A named parameter set reproducing a published protocol.
#[derive(Clone, Debug, PartialEq)]
pub struct Preset {
    /// The name it is looked up by (`fitted` for every `fitted:FILE`).
    pub name: &'static str,
    /// The β values the protocol draws from.
    pub beta: BetaSource,
    /// The airlights the protocol draws from.
    pub airlight: AirlightSource,
    /// Focal length and baseline the protocol fixes for every image.
    pub calib: Option<(f64, f64)>,
    /// What invalid disparity means under the protocol (`clamp:0.1` for the DSSMD lists).
    pub sky: SkyPolicy,
}

/// The presets of Magicboomliu/DSSMD's fog lists (the CFDNet first author's code).
pub fn preset(name: &str) -> Option<Preset> {
    match name {
        // filenames/SceneFlow_Fog_Val.list: β ∈ {0.02, …, 0.30}, A ∈ {0.8, 0.9, 1.0}, f = 1050, b = 0.1.
        "dssmd-sceneflow" => Some(Preset {
            name: "dssmd-sceneflow",
            beta: BetaSource::Set((2..=30).map(|k| f64::from(k) / 100.0).collect()),
            airlight: AirlightSource::Set(vec![0.8, 0.9, 1.0]),
            calib: Some((1050.0, 0.1)),
            sky: SkyPolicy::Clamp(0.1),
        }),
        // kitti20xx_*_normal_pseudo_para.txt: β ∈ [0.008, 0.060] step 0.001, A ∈ [0.85, 1.00]
        // step 0.01, f = 721.277, b = 0.54; pseudo disparity ≤ 0 is set to 0.1 px.
        "dssmd-kitti" => Some(Preset {
            name: "dssmd-kitti",
            beta: BetaSource::Set((8..=60).map(|k| f64::from(k) / 1000.0).collect()),
            airlight: AirlightSource::Set((85..=100).map(|k| k as f32 / 100.0).collect()),
            calib: Some((721.277, 0.54)),
            sky: SkyPolicy::Clamp(0.1),
        }),
        _ => None,
    }
}

/// The names [`preset`] knows.
pub(crate) const PRESETS: [&str; 2] = ["dssmd-sceneflow", "dssmd-kitti"];

/// The largest fitted manifest read (a row is under 200 bytes: millions of images).
const MAX_FITTED_BYTES: u64 = 256 << 20;

/// A preset by name: `dssmd-sceneflow`, `dssmd-kitti`, or `fitted:FILE`, the (β, airlight) pairs of a
/// `fogbench fit-fog` manifest (`fitted.csv`: its `beta`, `airlight_r`, `airlight_g`,
/// `airlight_b` columns, rows whose `status` is `ok`), each drawn uniformly.
pub fn named_preset(name: &str) -> crate::error::Result<Preset> {
    if let Some(file) = name.strip_prefix("fitted:") {
        return fitted_preset(std::path::Path::new(file));
    }
    preset(name).ok_or_else(|| {
        ParseError::Unknown {
            what: "fog preset".into(),
            got: name.to_string(),
            known: format!("known: {}, fitted:FILE", PRESETS.join(", ")),
        }
        .into()
    })
}

/// The β a fit can report (fit-fog's search range, per metre) and the least airlight (its
/// brightest channel) that is fog at all.
const FITTED_BETA: (f64, f64) = (1e-5, 5.0);
const FITTED_MIN_AIRLIGHT: f32 = 0.02;

/// A fitted row's values where a fit can put them: a row outside (edited by hand, or from an
/// older fit-fog that marked unidentifiable fits `ok`) is refused, not drawn.
fn fitted_in_range(p: &FogParams) -> crate::error::Result<()> {
    if !(FITTED_BETA.0..=FITTED_BETA.1).contains(&p.beta) {
        return Err(FogError::InvalidParameter(format!(
            "beta {} lies outside [{:e}, {}] per m, the range fit-fog searches",
            p.beta, FITTED_BETA.0, FITTED_BETA.1
        )));
    }
    if p.airlight.iter().copied().fold(0.0, f32::max) < FITTED_MIN_AIRLIGHT {
        return Err(FogError::InvalidParameter(format!(
            "airlight {:?} is about 0: no fog a fit can report",
            p.airlight
        )));
    }
    Ok(())
}

fn fitted_preset(path: &std::path::Path) -> crate::error::Result<Preset> {
    let fail = |why: String| FogError::Fitted {
        path: path.to_path_buf(),
        reason: why,
    };
    let read = |source| FogError::FittedRead {
        path: path.to_path_buf(),
        source,
    };
    let bytes = stereo_io::bounded::read_bounded(path, MAX_FITTED_BYTES).map_err(read)?;
    // Quoted fields (an id with a comma, a reason with a newline) are read as CSV.
    let mut records = stereo_io::csv::records(&bytes);
    let head: Vec<String> = match records.next() {
        Some(Ok((_, h))) => h,
        Some(Err((line, why))) => return Err(fail(format!("line {line}: {why}"))),
        None => Vec::new(),
    };
    let col = |n: &str| {
        head.iter()
            .position(|h| h.trim() == n)
            .ok_or_else(|| fail(format!("no {n} column (a fogbench fit-fog fitted.csv)")))
    };
    let (b, r, g, bl) = (
        col("beta")?,
        col("airlight_r")?,
        col("airlight_g")?,
        col("airlight_b")?,
    );
    let status = head.iter().position(|h| h.trim() == "status");
    let mut rows = Vec::new();
    for rec in records {
        let (line, f) = rec.map_err(|(line, why)| fail(format!("line {line}: {why}")))?;
        if status.is_some_and(|s| f.get(s).is_some_and(|v| v.trim() != "ok")) {
            continue;
        }
        let num = |i: usize| -> crate::error::Result<f64> {
            f.get(i)
                .and_then(|v| v.trim().parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| fail(format!("line {line}: column {} is not a number", head[i])))
        };
        let params = FogParams {
            beta: num(b)?,
            airlight: [num(r)? as f32, num(g)? as f32, num(bl)? as f32],
        };
        params
            .validate()
            .and_then(|()| fitted_in_range(&params))
            .map_err(|e| FogError::FittedRow {
                path: path.to_path_buf(),
                line,
                source: Box::new(e),
            })?;
        rows.push((params.beta, params.airlight));
    }
    if rows.is_empty() {
        return Err(fail("no fitted rows".into()));
    }
    Ok(Preset {
        name: "fitted",
        beta: BetaSource::Fitted(std::sync::Arc::new(rows)),
        airlight: AirlightSource::Fitted,
        calib: None,
        sky: SkyPolicy::Infinite,
    })
}

/// Everything that decides one sample's fog.
#[derive(Clone, Debug, PartialEq)]
pub struct FogPlan {
    /// Where each sample's β is drawn from.
    pub beta: BetaSource,
    /// Where each sample's airlight is drawn from.
    pub airlight: AirlightSource,
    /// Rendering options, the same for every sample.
    pub opts: FogOptions,
    /// (f, B) replacing each sample's calibration (presets and `--focal/--baseline`).
    pub calib: Option<(f64, f64)>,
    /// With the sample id, decides every draw ([`FogPlan::draw`]).
    pub seed: u64,
}

/// A sample's fog and the salt of its heterogeneous fog field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Draw {
    /// β and airlight drawn for the sample.
    pub params: FogParams,
    /// Seeds the noise fog field shared by both views; drawn whatever the profile.
    pub salt: u64,
}

impl Draw {
    /// The numpy seed of the sample's ImageNet-C fog: the salt's upper 32 bits (numpy's legacy
    /// seed is 32-bit), so it follows from (plan seed, sample id) alone like every other draw.
    pub fn numpy_seed(&self) -> u32 {
        (self.salt >> 32) as u32
    }
}

/// β of the homogeneous fog whose transmission at the median depth of the valid pixels of
/// `disp` (finite, > 0) is `t`: T = exp(−β z) gives β = −ln T / median(z), z = f·B/(d + doffs).
/// The median of an even count is the mean of the two middle depths.
pub fn beta_for_median_transmission(
    t: f64,
    disp: &DisparityMap,
    calib: &Calibration,
) -> crate::error::Result<f64> {
    if !(t > 0.0 && t < 1.0) {
        return Err(FogError::InvalidParameter(format!(
            "median transmission {t} must lie strictly between 0 and 1"
        )));
    }
    let fb = calib.focal * calib.baseline;
    let mut z: Vec<f64> = disp
        .data
        .iter()
        .filter(|d| d.is_finite() && **d > 0.0)
        .map(|&d| fb / (f64::from(d) + calib.doffs))
        .filter(|z| z.is_finite() && *z > 0.0)
        .collect();
    if z.is_empty() {
        return Err(FogError::InvalidParameter(
            "median transmission needs valid ground-truth depth; the sample has none".into(),
        ));
    }
    z.sort_by(f64::total_cmp);
    let n = z.len();
    let median = if n % 2 == 1 {
        z[n / 2]
    } else {
        (z[n / 2 - 1] + z[n / 2]) / 2.0
    };
    Ok(-t.ln() / median)
}

impl FogPlan {
    /// Checks that every draw the plan can make is valid fog, so that a bad range fails before
    /// the first sample is written rather than at the first sample that draws out of range.
    pub fn validate(&self) -> crate::error::Result<()> {
        let betas: Vec<f64> = match &self.beta {
            BetaSource::Fixed(b) => vec![*b],
            BetaSource::Range(lo, hi) => vec![*lo, *hi],
            BetaSource::VisibilityRange(lo, hi) => {
                if lo.is_nan() || *lo <= 0.0 {
                    return Err(crate::error::FogError::InvalidParameter(format!(
                        "visibility range {lo}:{hi} must be positive"
                    )));
                }
                vec![beta_from_visibility(*lo), beta_from_visibility(*hi)]
            }
            BetaSource::Set(v) => v.clone(),
            BetaSource::Fitted(rows) => rows.iter().map(|r| r.0).collect(),
            BetaSource::MedianTransmission(t) => {
                if !(*t > 0.0 && *t < 1.0) {
                    return Err(crate::error::FogError::InvalidParameter(format!(
                        "median transmission {t} must lie strictly between 0 and 1"
                    )));
                }
                // β is known per sample only; the airlight is checked with any valid β.
                vec![0.0]
            }
            BetaSource::ImagenetC(s) => {
                if !(1..=5).contains(s) {
                    return Err(crate::error::FogError::InvalidParameter(format!(
                        "ImageNet-C severity {s}: must be 1, 2, 3, 4 or 5"
                    )));
                }
                vec![0.0]
            }
        };
        let airlights: Vec<[f32; 3]> = match (&self.airlight, &self.beta) {
            (AirlightSource::Fixed(a), _) => vec![*a],
            (AirlightSource::Range(lo, hi), _) => vec![[*lo; 3], [*hi; 3]],
            (AirlightSource::Set(v), _) => v.iter().map(|a| [*a; 3]).collect(),
            (AirlightSource::Fitted, BetaSource::Fitted(rows)) => {
                rows.iter().map(|r| r.1).collect()
            }
            (AirlightSource::Fitted, _) => {
                return Err(crate::error::FogError::InvalidParameter(
                    "a fitted preset (fitted:FILE) sets β and airlight together: give it without \
                     beta or visibility, or give those with an airlight and no preset"
                        .into(),
                ));
            }
        };
        if let (BetaSource::Fitted(rows), AirlightSource::Fitted) = (&self.beta, &self.airlight) {
            // The pairs as drawn (a manifest may hold millions: not their cross product).
            for &(beta, airlight) in rows.iter() {
                FogParams { beta, airlight }.validate()?;
            }
            return Ok(());
        }
        for &beta in &betas {
            for &airlight in &airlights {
                FogParams { beta, airlight }.validate()?;
            }
        }
        Ok(())
    }

    /// Draws the fog of sample `id`: β first, then the airlight, then the noise salt.
    pub fn draw(&self, id: &str) -> Draw {
        let mut rng = Rng::new(sample_seed(self.seed, id));
        let mut fitted_airlight = [1.0; 3];
        let beta = match &self.beta {
            BetaSource::Fixed(b) => *b,
            BetaSource::Range(lo, hi) => rng.uniform(*lo, *hi),
            BetaSource::VisibilityRange(lo, hi) => beta_from_visibility(rng.uniform(*lo, *hi)),
            BetaSource::Set(v) => *rng.choose(v),
            BetaSource::Fitted(rows) => {
                let r = rng.choose(rows);
                fitted_airlight = r.1;
                r.0
            }
            // Resolved per sample from its depth (`resolve_beta`); NaN until then, so an
            // unresolved draw fails validation instead of fogging with a made-up β.
            BetaSource::MedianTransmission(_) => f64::NAN,
            BetaSource::ImagenetC(_) => 0.0,
        };
        let airlight = match &self.airlight {
            AirlightSource::Fixed(a) => *a,
            AirlightSource::Range(lo, hi) => {
                [rng.uniform(f64::from(*lo), f64::from(*hi)) as f32; 3]
            }
            AirlightSource::Set(v) => [*rng.choose(v); 3],
            AirlightSource::Fitted => fitted_airlight,
        };
        Draw {
            params: FogParams { beta, airlight },
            salt: rng.next_u64(),
        }
    }
}

/// Parses `LO:HI` into a pair with LO ≤ HI.
pub fn parse_range(s: &str) -> Result<(f64, f64), ParseError> {
    let (a, b) = s
        .split_once(':')
        .ok_or_else(|| ParseError::Syntax(format!("range {s:?} must be LO:HI")))?;
    let a: f64 = a
        .trim()
        .parse()
        .map_err(|_| ParseError::Syntax(format!("bad range start in {s:?}")))?;
    let b: f64 = b
        .trim()
        .parse()
        .map_err(|_| ParseError::Syntax(format!("bad range end in {s:?}")))?;
    if a > b || !a.is_finite() || !b.is_finite() {
        return Err(ParseError::OutOfRange(format!(
            "range {s:?} needs finite LO ≤ HI"
        )));
    }
    Ok((a, b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_reproduce_the_listed_value_sets() {
        let sf = preset("dssmd-sceneflow").unwrap();
        let BetaSource::Set(b) = &sf.beta else {
            panic!()
        };
        assert_eq!(b.len(), 29);
        assert_eq!((b[0], b[28]), (0.02, 0.30));
        assert!(b.windows(2).all(|w| ((w[1] - w[0]) - 0.01).abs() < 1e-12));
        let k = preset("dssmd-kitti").unwrap();
        let BetaSource::Set(b) = &k.beta else {
            panic!()
        };
        assert_eq!((b.len(), b[0], b[52]), (53, 0.008, 0.060));
        let AirlightSource::Set(a) = &k.airlight else {
            panic!()
        };
        assert_eq!((a.len(), a[0], a[15]), (16, 0.85, 1.0));
        assert_eq!(k.calib, Some((721.277, 0.54)));
        assert!(preset("nope").is_none());
    }

    #[test]
    fn fitted_presets_draw_the_manifests_pairs() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("fitted.csv");
        std::fs::write(
            &p,
            "id,beta,beta_se,visibility_m,airlight_r,airlight_g,airlight_b,pixels,rms,method,status\n\
             \"a, the first\",0.05,0.001,59.9,0.8,0.81,0.82,100,0.01,with-clean,ok\n\
             \"b, the second\",,,,,,,,,,\"failed: no depth\nat all\"\n\
             c,0.02,0.001,149.8,0.9,0.9,0.9,100,0.01,foggy-only,ok\n",
        )
        .unwrap();
        let pr = named_preset(&format!("fitted:{}", p.display())).unwrap();
        let plan = FogPlan {
            beta: pr.beta,
            airlight: pr.airlight,
            opts: FogOptions::default(),
            calib: pr.calib,
            seed: 1,
        };
        plan.validate().unwrap();
        let mut seen = std::collections::BTreeSet::new();
        for i in 0..200 {
            let d = plan.draw(&format!("s{i}"));
            // Each draw is one of the two fitted pairs, β and airlight together.
            let pair = if d.params.beta == 0.05 {
                (d.params.airlight == [0.8, 0.81, 0.82], 'a')
            } else if d.params.beta == 0.02 {
                (d.params.airlight == [0.9; 3], 'c')
            } else {
                panic!("β {} is not fitted", d.params.beta)
            };
            assert!(pair.0, "{d:?}");
            seen.insert(pair.1);
        }
        assert_eq!(seen.len(), 2);
        // Rows a fit cannot report: β past the searched range, black airlight.
        for row in ["5.53,0.8,0.8,0.8", "1e-7,0.8,0.8,0.8", "0.05,0,0,0"] {
            std::fs::write(
                &p,
                format!("beta,airlight_r,airlight_g,airlight_b\n{row}\n"),
            )
            .unwrap();
            let e = named_preset(&format!("fitted:{}", p.display()))
                .unwrap_err()
                .to_string();
            assert!(e.contains("line 2") && e.contains("fit"), "{e}");
        }
        std::fs::write(&p, "beta,airlight_r\n0.1,0.5\n").unwrap();
        let e = named_preset(&format!("fitted:{}", p.display())).unwrap_err();
        assert!(matches!(e, FogError::Fitted { .. }), "{e}");
        let e = e.to_string();
        assert!(e.contains("airlight_g") && e.contains("fitted.csv"), "{e}");
        let e = named_preset("nope").unwrap_err();
        assert!(
            matches!(e, FogError::Parse(ParseError::Unknown { .. })),
            "{e}"
        );
        assert!(e.to_string().contains("fitted:FILE"));
    }

    #[test]
    fn median_transmission_sets_beta_from_the_median_depth() {
        // f·B = 100: disparities 10, 5, 2 and 4 are depths 10, 20, 50 and 25; NaN and 0 are
        // not valid. Median of {10, 20, 25, 50} = 22.5, so β = ln 2 / 22.5 for T = 0.5.
        let d = DisparityMap::from_vec(3, 2, vec![10.0, 5.0, f32::NAN, 2.0, 0.0, 4.0]);
        let c = Calibration::new(100.0, 1.0, 0.0, "t");
        let b = beta_for_median_transmission(0.5, &d, &c).unwrap();
        assert!((b - std::f64::consts::LN_2 / 22.5).abs() < 1e-15, "{b}");
        // At that β the median depth's transmission is the target.
        assert!(((-b * 22.5).exp() - 0.5).abs() < 1e-12);
        assert!(beta_for_median_transmission(1.0, &d, &c).is_err());
        let none = DisparityMap::new_invalid(2, 2);
        assert!(beta_for_median_transmission(0.5, &none, &c).is_err());
    }

    #[test]
    fn draws_depend_on_seed_and_id_only_and_cover_the_set() {
        let p = preset("dssmd-sceneflow").unwrap();
        let plan = FogPlan {
            beta: p.beta,
            airlight: p.airlight,
            opts: FogOptions::default(),
            calib: p.calib,
            seed: 3,
        };
        assert_eq!(plan.draw("a"), plan.draw("a"));
        let mut seen_b = std::collections::BTreeSet::new();
        let mut seen_a = std::collections::BTreeSet::new();
        for i in 0..2000 {
            let d = plan.draw(&format!("s{i}"));
            seen_b.insert((d.params.beta * 100.0).round() as i64);
            seen_a.insert((d.params.airlight[0] * 10.0).round() as i64);
        }
        assert_eq!(seen_b.len(), 29);
        assert_eq!(seen_a.into_iter().collect::<Vec<_>>(), vec![8, 9, 10]);
        assert!(parse_range("0.1:0.05").is_err() && parse_range("1:2").is_ok());
    }
}
