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
/// rms, method, status (`ok`; `weak: why` for a fit too uncertain to draw fog from; `failed:
/// why`). Only `ok` rows are drawn by `fitted:FILE`.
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
        "beta_lo",
        "beta_hi",
        "airlight_r_lo",
        "airlight_r_hi",
        "airlight_g_lo",
        "airlight_g_hi",
        "airlight_b_lo",
        "airlight_b_hi",
        "method",
        "status",
    ]);
    for r in rows {
        let fields: Vec<String> = match &r.fit {
            Ok(f) => {
                let mut v = vec![
                    r.id.clone(),
                    format!("{}", f.beta),
                    format!("{}", f.beta_se),
                    format!("{}", f.visibility()),
                    format!("{}", f.airlight[0]),
                    format!("{}", f.airlight[1]),
                    format!("{}", f.airlight[2]),
                    f.pixels.to_string(),
                    format!("{}", f.rms),
                    format!("{}", f.beta_interval[0]),
                    format!("{}", f.beta_interval[1]),
                ];
                v.extend(f.airlight_interval.iter().flatten().map(|x| format!("{x}")));
                v.push(f.method.name().into());
                v.push(
                    f.weak()
                        .map_or_else(|| "ok".into(), |w| format!("weak: {w}")),
                );
                v
            }
            Err(why) => {
                let mut v = vec![r.id.clone()];
                v.extend((0..17).map(|_| String::new()));
                v.push(format!("failed: {why}"));
                v
            }
        };
        s.push_str(&stereo_io::csv::line(&fields));
    }
    s
}

/// The quantile levels reported, with their names.
const LEVELS: [(&str, f64); 5] = [
    ("min", 0.0),
    ("p10", 0.1),
    ("median", 0.5),
    ("p90", 0.9),
    ("max", 1.0),
];

/// Index of quantile `p` of `n` sorted values (the nearest rank; one row, never an average of
/// two, so that quantiles of values derived from one another name the same row).
fn rank(n: usize, p: f64) -> usize {
    ((n - 1) as f64 * p).round() as usize
}

fn quantiles(mut v: Vec<f64>) -> serde_json::Value {
    if v.is_empty() {
        return serde_json::Value::Null;
    }
    v.sort_by(f64::total_cmp);
    let q = |p: f64| v[rank(v.len(), p)];
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>()
        / v.len().max(2).saturating_sub(1) as f64)
        .sqrt();
    serde_json::json!({
        "min": q(0.0), "p10": q(0.1), "median": q(0.5), "p90": q(0.9), "max": q(1.0),
        "mean": mean, "std": sd,
    })
}

/// Visibility's quantiles as those of the β rows they come from: visibility falls as β grows,
/// so its quantile p is the visibility of β's quantile 1 − p, the same row (ranking the two
/// columns apart took an even count's two middle rows, one for each).
fn visibility_quantiles(betas: &[f64]) -> serde_json::Value {
    if betas.is_empty() {
        return serde_json::Value::Null;
    }
    let mut v = betas.to_vec();
    v.sort_by(f64::total_cmp);
    let vis = fogsynth::params::visibility_from_beta;
    let mut m = serde_json::Map::new();
    for (name, p) in LEVELS {
        m.insert(
            name.into(),
            serde_json::json!(vis(v[rank(v.len(), 1.0 - p)])),
        );
    }
    let all = quantiles(v.iter().map(|&b| vis(b)).collect());
    for k in ["mean", "std"] {
        m.insert(k.into(), all[k].clone());
    }
    serde_json::Value::Object(m)
}

/// The distribution of the fitted values: counts and quantiles of β, visibility and airlight,
/// over the `ok` fits (the ones `fitted:FILE` draws from).
pub fn summary_json(rows: &[Row]) -> serde_json::Value {
    let fits: Vec<&Fit> = rows.iter().filter_map(|r| r.fit.as_ref().ok()).collect();
    let ok: Vec<&Fit> = fits
        .iter()
        .copied()
        .filter(|f| f.weak().is_none())
        .collect();
    let grey = |f: &Fit| f64::from(f.airlight.iter().sum::<f32>() / 3.0);
    let betas: Vec<f64> = ok.iter().map(|f| f.beta).collect();
    serde_json::json!({
        "samples": rows.len(),
        "fitted": ok.len(),
        "weak": fits.len() - ok.len(),
        "failed": rows.len() - fits.len(),
        "beta": quantiles(betas.clone()),
        "visibility_m": visibility_quantiles(&betas),
        "airlight": quantiles(ok.iter().map(|f| grey(f)).collect()),
        "beta_relative_se": quantiles(ok.iter().map(|f| f.beta_se / f.beta).collect()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::Method;

    fn row(id: &str, beta: f64, se: f64) -> Row {
        Row {
            id: id.into(),
            fit: Ok(Fit {
                beta,
                beta_se: se,
                beta_interval: [beta - 2.0 * se, beta + 2.0 * se],
                airlight: [0.8; 3],
                airlight_interval: [[0.78, 0.82]; 3],
                resample_failures: 0.0,
                pixels: 100,
                rms: 0.01,
                method: Method::WithClean,
            }),
        }
    }

    #[test]
    fn even_counts_take_both_medians_from_one_row_and_weak_rows_are_marked() {
        let rows = [row("a", 0.01, 0.0), row("b", 0.03, 0.0)];
        let s = summary_json(&rows);
        let beta = s["beta"]["median"].as_f64().unwrap();
        let vis = s["visibility_m"]["median"].as_f64().unwrap();
        assert!(
            (fogsynth::params::visibility_from_beta(beta) - vis).abs() < 1e-9,
            "β median {beta} and visibility median {vis} from different rows"
        );
        let rows = [row("a", 0.01, 0.001), row("b", 0.03, 0.03)];
        let csv = manifest_csv(&rows);
        assert!(csv.contains(",ok\n") && csv.contains("weak: "), "{csv}");
        assert_eq!(summary_json(&rows)["weak"], 1);
    }
}
