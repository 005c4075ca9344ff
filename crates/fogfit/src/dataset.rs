//! Fitting every sample of a dataset (in parallel; each row depends on its sample only), and
//! the manifest: `fitted.csv`, one row per sample, and a JSON summary of the distribution.
//! `fogsynth`'s `fitted:FILE` preset reads the CSV's `beta` and `airlight_*` columns.

use crate::error::{FitError, Result};
use crate::estimate::{Fit, FitOptions, Observation, fit};
use rayon::prelude::*;
use std::collections::HashMap;
use stereo_io::layout::pixelaccurate::PixelAccurateId;
use stereo_io::{Dataset, Sample};

/// Where the clean image of a foggy sample comes from.
pub enum CleanSource {
    /// None: fit from the foggy image alone.
    None,
    /// The sample of the same id in another dataset (e.g. the originals of a fogged copy).
    Dataset(Dataset),
    /// PixelAccurateDepth: the frame of the same scene, daytime and index in this weather
    /// (`clear`), looked up in this dataset (the whole one, not a split of it).
    Weather(String, Dataset),
}

/// One sample's fit, or why it has none.
pub struct Row {
    /// The sample's id in its dataset.
    pub id: String,
    /// The fitted fog, or why the sample could not be fitted.
    pub fit: Result<Fit>,
}

/// The distance of each pixel in metres: the depth ground truth, else the disparity ground
/// truth through the calibration (disparity 0 is the sky, +∞).
fn distance(s: &Sample) -> Result<Vec<f32>> {
    if let Some((_, _, z)) = s.read_depth_gt()? {
        return Ok(z
            .into_iter()
            .map(|v| {
                if v > 0.0 && v.is_finite() {
                    v
                } else {
                    f32::NAN
                }
            })
            .collect());
    }
    let Some(d) = s.read_disp_left(None)? else {
        return Err(FitError::Sample {
            id: s.id.clone(),
            reason: "no depth or disparity ground truth to fit against".into(),
        });
    };
    let c = s.calibration()?;
    Ok(d.data
        .iter()
        .map(|&v| {
            if v.is_nan() {
                f32::NAN
            } else if v <= 0.0 {
                f32::INFINITY
            } else {
                c.depth(v)
            }
        })
        .collect())
}

fn clean_of<'a>(
    s: &Sample,
    src: &'a CleanSource,
    by_id: &HashMap<&str, &'a Sample>,
) -> Result<Option<&'a Sample>> {
    let missing = |what: String| FitError::Sample {
        id: s.id.clone(),
        reason: what,
    };
    Ok(match src {
        CleanSource::None => None,
        CleanSource::Dataset(_) => Some(
            *by_id
                .get(s.id.as_str())
                .ok_or_else(|| missing("no sample of this id in the clean dataset".into()))?,
        ),
        CleanSource::Weather(w, _) => {
            let p = PixelAccurateId::parse(&s.id)
                .ok_or_else(|| missing("not a PixelAccurateDepth id".into()))?;
            let id = format!("{}_{}_{}_{}", p.scene, p.daytime, w, p.index);
            Some(
                *by_id
                    .get(id.as_str())
                    .ok_or_else(|| missing(format!("no {id} to serve as its clean image")))?,
            )
        }
    })
}

fn fit_sample(s: &Sample, clean: Option<&Sample>, opts: &FitOptions) -> Result<Fit> {
    let img = s.read_left()?;
    // A fogged copy carries no ground truth of its own: the clean scene's depth is its depth.
    let z = match (s.disp_left.is_some() || s.depth_gt.is_some(), clean) {
        (false, Some(c)) => distance(c)?,
        _ => distance(s)?,
    };
    let j = clean.map(stereo_io::Sample::read_left).transpose()?;
    let fail = |reason: String| FitError::Sample {
        id: s.id.clone(),
        reason,
    };
    if let Some(j) = &j
        && (j.width, j.height, j.channels) != (img.width, img.height, img.channels)
    {
        return Err(fail(format!(
            "its clean image is {}×{}×{}, the foggy one {}×{}×{}",
            j.width, j.height, j.channels, img.width, img.height, img.channels
        )));
    }
    if z.len() != img.width * img.height {
        return Err(fail("the depth and the image differ in size".into()));
    }
    let o = Observation {
        width: img.width,
        height: img.height,
        channels: img.channels,
        foggy: &img.data,
        clean: j.as_ref().map(|j| j.data.as_slice()),
        distance: &z,
    };
    fit(&o, opts).map_err(|e| FitError::SampleFit {
        id: s.id.clone(),
        source: Box::new(e),
    })
}

/// Fits every sample of `ds` (the clean ones of a `Weather` source are skipped: they are the
/// references). Rows are in the dataset's order.
pub fn fit_dataset(
    ds: &Dataset,
    clean: &CleanSource,
    opts: &FitOptions,
    progress: &(dyn Fn() + Sync),
) -> Vec<Row> {
    let by_id: HashMap<&str, &Sample> = match clean {
        CleanSource::Dataset(c) | CleanSource::Weather(_, c) => {
            c.samples.iter().map(|s| (s.id.as_str(), s)).collect()
        }
        CleanSource::None => HashMap::new(),
    };
    let targets: Vec<&Sample> = ds
        .samples
        .iter()
        .filter(|s| match clean {
            CleanSource::Weather(w, _) => {
                PixelAccurateId::parse(&s.id).is_none_or(|p| &p.weather != w)
            }
            _ => true,
        })
        .collect();
    targets
        .par_iter()
        .map(|s| {
            let r = clean_of(s, clean, &by_id).and_then(|c| fit_sample(s, c, opts));
            progress();
            Row {
                id: s.id.clone(),
                fit: r,
            }
        })
        .collect()
}

/// `fitted.csv`: id, beta, beta_se, visibility_m, airlight_r, airlight_g, airlight_b, pixels,
/// rms, method, status (`ok` or the reason).
pub fn manifest_csv(rows: &[Row]) -> String {
    let mut s = stereo_io::csv::line(&[
        "id",
        "beta",
        "beta_se",
        "visibility_m",
        "airlight_r",
        "airlight_g",
        "airlight_b",
        "pixels",
        "rms",
        "method",
        "status",
    ]);
    for r in rows {
        let fields: Vec<String> = match &r.fit {
            Ok(f) => vec![
                r.id.clone(),
                format!("{}", f.beta),
                format!("{}", f.beta_se),
                format!("{}", f.visibility()),
                format!("{}", f.airlight[0]),
                format!("{}", f.airlight[1]),
                format!("{}", f.airlight[2]),
                f.pixels.to_string(),
                format!("{}", f.rms),
                f.method.name().into(),
                "ok".into(),
            ],
            Err(why) => {
                let mut v = vec![r.id.clone()];
                v.extend((0..9).map(|_| String::new()));
                v.push(format!("failed: {why}"));
                v
            }
        };
        s.push_str(&stereo_io::csv::line(&fields));
    }
    s
}

fn quantiles(mut v: Vec<f64>) -> serde_json::Value {
    if v.is_empty() {
        return serde_json::Value::Null;
    }
    v.sort_by(f64::total_cmp);
    let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>()
        / v.len().max(2).saturating_sub(1) as f64)
        .sqrt();
    serde_json::json!({
        "min": q(0.0), "p10": q(0.1), "median": q(0.5), "p90": q(0.9), "max": q(1.0),
        "mean": mean, "std": sd,
    })
}

/// The distribution of the fitted values: counts and quantiles of β, visibility and airlight.
pub fn summary_json(rows: &[Row]) -> serde_json::Value {
    let ok: Vec<&Fit> = rows.iter().filter_map(|r| r.fit.as_ref().ok()).collect();
    let grey = |f: &Fit| f64::from(f.airlight.iter().sum::<f32>() / 3.0);
    serde_json::json!({
        "samples": rows.len(),
        "fitted": ok.len(),
        "failed": rows.len() - ok.len(),
        "beta": quantiles(ok.iter().map(|f| f.beta).collect()),
        "visibility_m": quantiles(ok.iter().map(|f| f.visibility()).collect()),
        "airlight": quantiles(ok.iter().map(|f| grey(f)).collect()),
        "beta_relative_se": quantiles(ok.iter().map(|f| f.beta_se / f.beta).collect()),
    })
}
