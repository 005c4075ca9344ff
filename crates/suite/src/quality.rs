//! The dehazing-quality table: for every model with a dehazing stage (`dcp+`, `ffa:W+`,
//! `aod:W+`), PSNR and SSIM (`metrics::quality`, scikit-image's definitions) of its dehazed
//! left views against the clean ones, per dataset and foggy condition, means over the samples.

use crate::error::SuiteError;
use crate::fog::{Fogged, pair_paths};
use crate::prepare::{BenchDataset, BenchModel, Condition};
use std::collections::BTreeMap;

/// Means of one (dataset, condition, model) cell, or why it has none.
#[derive(Clone, Debug, PartialEq)]
pub enum Quality {
    /// Every sample of the cell dehazed and scored.
    Scored {
        /// Mean PSNR in dB, each sample's capped at `metrics::quality::PSNR_CAP`.
        psnr: f64,
        /// Mean SSIM (−1…1).
        ssim: f64,
        /// Samples averaged.
        samples: usize,
    },
    /// The dehazer did not build, a sample failed (`sample ID: why`), or there were none.
    Failed(String),
}

/// Cells by (dataset, condition, model) positions; models without a dehazer have none.
pub fn dehazing(
    models: &[BenchModel],
    datasets: &[BenchDataset],
    conditions: &[Condition],
    fogged: &BTreeMap<(String, String), Fogged>,
    tick: &(dyn Fn(&str) + Sync),
) -> BTreeMap<(usize, usize, usize), Quality> {
    let mut out = BTreeMap::new();
    for (mi, m) in models.iter().enumerate() {
        let dehaze = match models::dehazer(&m.spec) {
            Ok(Some(d)) => Ok(d),
            Ok(None) => continue,
            Err(e) => Err(e),
        };
        for (di, d) in datasets.iter().enumerate() {
            for (ci, c) in conditions.iter().enumerate() {
                let Some(f) = fogged.get(&(d.name.clone(), c.name.clone())) else {
                    continue;
                };
                if c.is_clean() {
                    continue;
                }
                // A dehazer that does not build fails exactly the cells it would have scored.
                let dehaze = match &dehaze {
                    Ok(d) => d,
                    Err(e) => {
                        out.insert((di, ci, mi), Quality::Failed(e.to_string()));
                        continue;
                    }
                };
                let mut sum = metrics::quality::QualityMeans::default();
                let mut failed = None;
                for s in &d.data.samples {
                    let one = || -> Result<(f64, f64), SuiteError> {
                        let (fl, _) = pair_paths(&d.data, s, f);
                        let foggy = stereo_io::read_image(&fl)?;
                        let clean = s.read_left()?;
                        let img = dehaze(&foggy)?;
                        let p = metrics::quality::psnr(&img, &clean)?;
                        let q = metrics::quality::ssim(&img, &clean, Default::default())?;
                        Ok((p, q))
                    };
                    match one() {
                        Ok((p, q)) => sum.add(p, q),
                        Err(e) => {
                            failed = Some(format!("sample {}: {e}", s.id));
                            break;
                        }
                    }
                }
                tick(&format!("dehazing quality {}", m.label));
                let cell = match (failed, sum.means()) {
                    (Some(e), _) => Quality::Failed(e),
                    (None, None) => Quality::Failed("no samples".into()),
                    (None, Some((psnr, ssim))) => Quality::Scored {
                        psnr,
                        ssim,
                        samples: sum.samples(),
                    },
                };
                out.insert((di, ci, mi), cell);
            }
        }
    }
    out
}
