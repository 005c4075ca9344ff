//! Named fog severities (`[[severity]]`): five levels of one scheme, each expanded into a
//! condition `NAME-sK` as a `[[sweep]]` expands into one condition per visibility, and the
//! `[scores]` table naming the reference model of the corruption error (`scores`).

use crate::error::ConfigProblem;
use fogsynth::spec::{Amount, FogSpec};
use serde::{Deserialize, Serialize};

/// How a severity level sets the fog's density.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scheme {
    /// Physical: the meteorological optical range (visibility) in metres, β = ln 20 / V.
    Visibility,
    /// Scene-normalised: the median transmission over each sample's valid ground-truth pixels,
    /// β = −ln T / median(z), so a 2 m room and an 80 m street get the same share of fog.
    Transmission,
    /// ImageNet-C's depth-agnostic fog at severities 1–5 (the contrast everyone else uses).
    ImagenetC,
}

impl Scheme {
    /// The names a config may give, as errors list them.
    pub const NAMES: &'static str = "visibility, transmission, imagenet-c";

    /// The standard five levels, mildest first.
    ///
    /// Visibility: fog is V < 1 km (WMO); 500 m (moderate fog), 200 m (thick fog), 100 m,
    /// 50 m (below which German traffic law caps speed at 50 km/h) and 20 m (the densest point
    /// of the paper's sweeps). Transmission: 0.8, 0.6, 0.4, 0.25, 0.1, i.e. optical
    /// depths τ = −ln T of 0.22, 0.51, 0.92, 1.39, 2.30 at the median depth, near-even steps up
    /// to where the median pixel keeps a tenth of its contrast (V ≈ 1.3 × the median depth,
    /// short of the 5 % contrast that defines visibility).
    pub fn standard_levels(self) -> [f64; 5] {
        match self {
            Scheme::Visibility => [500.0, 200.0, 100.0, 50.0, 20.0],
            Scheme::Transmission => [0.8, 0.6, 0.4, 0.25, 0.1],
            Scheme::ImagenetC => [1.0, 2.0, 3.0, 4.0, 5.0],
        }
    }

    /// The text form, as configs write it.
    pub fn name(self) -> &'static str {
        match self {
            Scheme::Visibility => "visibility",
            Scheme::Transmission => "transmission",
            Scheme::ImagenetC => "imagenet-c",
        }
    }

    fn parse(s: &str) -> Option<Self> {
        match s {
            "visibility" => Some(Scheme::Visibility),
            "transmission" => Some(Scheme::Transmission),
            "imagenet-c" => Some(Scheme::ImagenetC),
            _ => None,
        }
    }

    /// Whether `v` is a level this scheme can take.
    fn valid_level(self, v: f64) -> bool {
        match self {
            Scheme::Visibility => v > 0.0 && v.is_finite(),
            Scheme::Transmission => v > 0.0 && v < 1.0,
            Scheme::ImagenetC => (1.0..=5.0).contains(&v) && v.fract() == 0.0,
        }
    }
}

/// A `[[severity]]` table: one scheme's levels (the standard five unless `levels` is given),
/// each a condition `NAME-s1` … `NAME-sN`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeverityEntry {
    /// Prefix of its conditions' names (default: the scheme's name).
    #[serde(default)]
    pub name: Option<String>,
    /// `visibility` (physical, metres), `transmission` (scene-normalised median T) or
    /// `imagenet-c`; text, so that an unknown scheme is an error naming the key.
    pub scheme: String,
    /// The levels, mildest first (default: [`Scheme::standard_levels`]).
    #[serde(default)]
    pub levels: Option<Vec<f64>>,
    /// Everything else of the fog (airlight, sky, profile, …); no density here, and nothing at
    /// all for `imagenet-c`.
    #[serde(default)]
    pub fog: FogSpec,
    /// Datasets it applies to (default: all).
    #[serde(default)]
    pub datasets: Option<Vec<String>>,
}

/// `[scores]`: the corruption error's reference model.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScoresConfig {
    /// Model label every CE is relative to (default: the model labelled or specified `sgm`).
    #[serde(default)]
    pub reference: Option<String>,
}

impl ScoresConfig {
    pub(crate) fn is_default(&self) -> bool {
        self == &ScoresConfig::default()
    }
}

/// One level of a severity scale, as a condition carries it.
#[derive(Clone, Debug, PartialEq)]
pub struct Level {
    /// The `[[severity]]` entry's name.
    pub group: String,
    /// Its scheme.
    pub scheme: Scheme,
    /// 1-based position in the scale.
    pub level: usize,
    /// Visibility (m), median transmission, or ImageNet-C severity.
    pub value: f64,
}

impl SeverityEntry {
    /// The condition-name prefix.
    pub fn label(&self) -> String {
        self.name.clone().unwrap_or_else(|| self.scheme.clone())
    }

    /// The scheme; an error naming `severity.scheme` when it is unknown.
    pub fn scheme(&self) -> Result<Scheme, ConfigProblem> {
        Scheme::parse(&self.scheme).ok_or_else(|| ConfigProblem::Entry {
            kind: "severity",
            name: self.label(),
            rule: format!(
                "severity.scheme {:?} is not a severity scheme (known: {})",
                self.scheme,
                Scheme::NAMES
            ),
        })
    }

    /// The levels, mildest first.
    pub fn levels(&self) -> Vec<f64> {
        match (&self.levels, Scheme::parse(&self.scheme)) {
            (Some(l), _) => l.clone(),
            (None, Some(s)) => s.standard_levels().to_vec(),
            (None, None) => Vec::new(),
        }
    }

    /// Its conditions' names, `NAME-s1` …
    pub fn condition_names(&self) -> Vec<String> {
        (1..=self.levels().len())
            .map(|k| format!("{}-s{k}", self.label()))
            .collect()
    }

    /// The fog of each level with the condition's name and its [`Level`].
    pub fn expand(&self) -> Result<Vec<(String, FogSpec, Level)>, ConfigProblem> {
        let scheme = self.scheme()?;
        Ok(self
            .levels()
            .into_iter()
            .zip(self.condition_names())
            .enumerate()
            .map(|(i, (v, name))| {
                let mut fog = self.fog.clone();
                match scheme {
                    Scheme::Visibility => fog.visibility = Some(Amount::Value(v)),
                    Scheme::Transmission => fog.median_transmission = Some(v),
                    Scheme::ImagenetC => fog.imagenet_c = Some(v as u32),
                }
                let level = Level {
                    group: self.label(),
                    scheme,
                    level: i + 1,
                    value: v,
                };
                (name, fog, level)
            })
            .collect())
    }

    /// The entry's rules: a known scheme, valid levels, no density in its fog, known datasets.
    pub(crate) fn check(&self, datasets: &[String]) -> Result<(), ConfigProblem> {
        let scheme = self.scheme()?;
        let fail = |rule: String| ConfigProblem::Entry {
            kind: "severity",
            name: self.label(),
            rule,
        };
        let levels = self.levels();
        if levels.is_empty() {
            return Err(fail("severity.levels lists no level".into()));
        }
        if let Some(v) = levels.iter().find(|v| !scheme.valid_level(**v)) {
            let want = match scheme {
                Scheme::Visibility => "positive metres",
                Scheme::Transmission => "strictly between 0 and 1",
                Scheme::ImagenetC => "1, 2, 3, 4 or 5",
            };
            return Err(fail(format!(
                "severity.levels: {v} is not a {} level ({want})",
                scheme.name()
            )));
        }
        let f = &self.fog;
        if f.preset.is_some()
            || f.beta.is_some()
            || f.visibility.is_some()
            || f.median_transmission.is_some()
            || f.imagenet_c.is_some()
        {
            return Err(fail(
                "the severity sets the density; leave preset, beta, visibility, \
                 median_transmission and imagenet_c out of its fog"
                    .into(),
            ));
        }
        if scheme == Scheme::ImagenetC && f != &FogSpec::default() {
            return Err(fail(
                "imagenet-c fog ignores depth and airlight: leave its fog table out".into(),
            ));
        }
        for d in self.datasets.iter().flatten() {
            if !datasets.contains(d) {
                return Err(fail(format!("unknown dataset {d}")));
            }
        }
        Ok(())
    }
}

/// The reference model's label: `scores.reference`, else the model labelled `sgm` or, failing
/// that, the first whose spec is `sgm` (any letter case; parameters allowed). None when the
/// config has no severity.
pub(crate) fn reference(
    scores: &ScoresConfig,
    severities: &[SeverityEntry],
    models: &[(String, String)],
) -> Result<Option<String>, ConfigProblem> {
    if let Some(r) = &scores.reference {
        if !models.iter().any(|(label, _)| label == r) {
            return Err(ConfigProblem::Unknown {
                key: "scores.reference",
                what: "model",
                name: r.clone(),
            });
        }
        return Ok(Some(r.clone()));
    }
    if severities.is_empty() {
        return Ok(None);
    }
    let is_sgm = |s: &str| {
        let s = s.to_ascii_lowercase();
        s == "sgm" || s.starts_with("sgm:")
    };
    models
        .iter()
        .find(|(label, _)| label.eq_ignore_ascii_case("sgm"))
        .or_else(|| models.iter().find(|(_, spec)| is_sgm(spec)))
        .map(|(label, _)| Some(label.clone()))
        .ok_or(ConfigProblem::Missing(
            "scores.reference: no model is sgm, the default reference; name one",
        ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(toml_text: &str) -> SeverityEntry {
        toml::from_str(toml_text).unwrap()
    }

    #[test]
    fn a_scale_expands_into_one_condition_per_level() {
        let e = entry("scheme = \"transmission\"\nfog = { airlight = 0.9 }");
        let x = e.expand().unwrap();
        let names: Vec<&str> = x.iter().map(|c| c.0.as_str()).collect();
        assert_eq!(
            names,
            [
                "transmission-s1",
                "transmission-s2",
                "transmission-s3",
                "transmission-s4",
                "transmission-s5"
            ]
        );
        assert_eq!(x[3].1.median_transmission, Some(0.25));
        assert_eq!(x[3].2.level, 4);
        assert!(x[3].1.airlight.is_some() && x[3].1.visibility.is_none());
        let e = entry("name = \"V\"\nscheme = \"visibility\"\nlevels = [80, 40]");
        let x = e.expand().unwrap();
        assert_eq!(
            (x[1].0.as_str(), &x[1].1.visibility),
            ("V-s2", &Some(Amount::Value(40.0)))
        );
        let x = entry("scheme = \"imagenet-c\"").expand().unwrap();
        assert_eq!(x[4].1.imagenet_c, Some(5));
    }

    #[test]
    fn bad_scales_are_errors_naming_the_key() {
        let ds = ["kitti".to_string()];
        let e = entry("scheme = \"fog-c\"")
            .check(&ds)
            .unwrap_err()
            .to_string();
        assert!(e.contains("severity.scheme") && e.contains("fog-c"), "{e}");
        let e = entry("scheme = \"transmission\"\nlevels = [0.5, 1.0]")
            .check(&ds)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("severity.levels") && e.contains("1 is not"),
            "{e}"
        );
        let e = entry("scheme = \"imagenet-c\"\nlevels = [2.5]")
            .check(&ds)
            .unwrap_err()
            .to_string();
        assert!(e.contains("2.5"), "{e}");
        let e = entry("scheme = \"visibility\"\nfog = { beta = 0.1 }")
            .check(&ds)
            .unwrap_err()
            .to_string();
        assert!(e.contains("density"), "{e}");
        let e = entry("scheme = \"visibility\"\ndatasets = [\"nope\"]")
            .check(&ds)
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown dataset nope"), "{e}");
    }

    #[test]
    fn the_reference_defaults_to_sgm_and_must_exist() {
        let sev = vec![entry("scheme = \"visibility\"")];
        let m = |v: &[(&str, &str)]| -> Vec<(String, String)> {
            v.iter()
                .map(|(a, b)| (a.to_string(), b.to_string()))
                .collect()
        };
        let none = ScoresConfig::default();
        let models = m(&[("DCP+SGM", "dcp+sgm"), ("SGM-128", "sgm:disp=128")]);
        assert_eq!(
            reference(&none, &sev, &models).unwrap().as_deref(),
            Some("SGM-128")
        );
        let models2 = m(&[("x", "sgm"), ("SGM", "bm")]);
        assert_eq!(
            reference(&none, &sev, &models2).unwrap().as_deref(),
            Some("SGM")
        );
        let e = reference(&none, &sev, &m(&[("a", "bm")]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("scores.reference"), "{e}");
        let named = ScoresConfig {
            reference: Some("b".into()),
        };
        let e = reference(&named, &sev, &models).unwrap_err().to_string();
        assert!(e.contains("scores.reference") && e.contains("\"b\""), "{e}");
        assert_eq!(reference(&none, &[], &m(&[("a", "bm")])).unwrap(), None);
    }
}

#[cfg(test)]
mod config_tests {
    use crate::config::BenchConfig;
    use std::path::Path;

    const BASE: &str = r#"
[[dataset]]
name = "fs"
flyingshapes = { count = 2 }
[[condition]]
name = "clean"
[[model]]
name = "SGM"
spec = "sgm"
[[model]]
spec = "bm"
"#;

    #[test]
    fn severity_tables_expand_into_conditions_and_check_the_reference() {
        let cfg = BenchConfig::parse(
            &format!("{BASE}[[severity]]\nscheme = \"visibility\"\n[[severity]]\nname = \"ic\"\nscheme = \"imagenet-c\"\n"),
            Path::new("b.toml"),
        )
        .unwrap();
        assert_eq!(cfg.reference().as_deref(), Some("SGM"));
        let c = crate::prepare::conditions(&cfg);
        let names: Vec<&str> = c.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names.len(), 11);
        assert_eq!((names[5], names[10]), ("visibility-s5", "ic-s5"));
        // Visibility levels are sweep points too (curves, sweep tables); ImageNet-C's are not.
        assert_eq!(c[5].sweep, Some(("visibility".to_string(), 20.0)));
        assert!(c[10].sweep.is_none());
        assert_eq!(c[10].fog.as_ref().and_then(|f| f.imagenet_c), Some(5));
        let e = BenchConfig::parse(
            &format!(
                "{BASE}[scores]\nreference = \"DCP\"\n[[severity]]\nscheme = \"transmission\"\n"
            ),
            Path::new("b.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("b.toml") && e.contains("scores.reference") && e.contains("DCP"),
            "{e}"
        );
        let e = BenchConfig::parse(
            &format!("{BASE}[[severity]]\nscheme = \"mor\"\n"),
            Path::new("b.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("severity.scheme") && e.contains("mor"), "{e}");
    }
}
