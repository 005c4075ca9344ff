//! The fog-estimate table: for every model that estimates the fog (the joint networks), its
//! left-view transmission (MAE, RMSE) and airlight (mean absolute error) against the fog the
//! fog stage rendered, per dataset and foggy condition, per-image means (`metrics::fog`).

use crate::error::SuiteError;
use crate::fog::Fogged;
use crate::prepare::{BenchDataset, Condition};
use fogsynth::manifest;
use fogsynth::synth::transmission_path;
use metrics::fog::{FogMeans, airlight_error, transmission_errors};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// Means of one (dataset, condition, model) cell, or why it has none.
#[derive(Clone, Debug, PartialEq)]
pub enum FogScore {
    /// Per-image means over the cell's samples.
    Scored(FogMeans),
    /// The first error met (a manifest, file or sample that could not be used), as text.
    Failed(String),
}

/// One sample's estimate files, by (dataset, condition, model, sample id) positions.
pub type EstimateFiles = BTreeMap<(usize, usize, usize, String), [PathBuf; 2]>;

/// Cells by (dataset, condition, model) positions: the foggy conditions of the models with
/// estimates in `files`.
pub fn score(
    files: &EstimateFiles,
    datasets: &[BenchDataset],
    conditions: &[Condition],
    fogged: &BTreeMap<(String, String), Fogged>,
) -> BTreeMap<(usize, usize, usize), FogScore> {
    type Samples<'a> = Vec<(&'a str, &'a [PathBuf; 2])>;
    let mut cells: BTreeMap<(usize, usize, usize), Samples> = BTreeMap::new();
    for ((di, ci, mi, id), f) in files {
        cells.entry((*di, *ci, *mi)).or_default().push((id, f));
    }
    let mut out = BTreeMap::new();
    for ((di, ci, mi), samples) in cells {
        let (d, c) = (&datasets[di], &conditions[ci]);
        // ImageNet-C fog is no scattering: it has no transmission or airlight to compare with.
        if c.fog.as_ref().is_some_and(|f| f.imagenet_c.is_some()) {
            continue;
        }
        let Some(dir) = fogged
            .get(&(d.name.clone(), c.name.clone()))
            .and_then(|f| f.dir.clone())
        else {
            continue; // the clean condition has no fog to compare with
        };
        let cell = (|| -> Result<FogMeans, SuiteError> {
            let rows = manifest::read_all(&dir)?;
            let mut m = FogMeans::default();
            for (id, [t_est, a_est]) in samples {
                let row = rows
                    .get(id)
                    .ok_or_else(|| SuiteError::NotInManifest { id: id.to_string() })?;
                let a_true = row
                    .airlight()
                    .ok_or_else(|| SuiteError::NoAirlight { id: id.to_string() })?;
                let read = |p: &PathBuf| stereo_io::read_disparity(p, None);
                let t = transmission_errors(
                    &read(t_est)?,
                    &read(&transmission_path(&dir, id, true))?,
                    &format!("sample {id}"),
                )?;
                let a = stereo_io::fog_estimate::read_airlight(a_est)?;
                m.add(t, airlight_error(a, a_true));
            }
            Ok(m.means())
        })();
        out.insert(
            (di, ci, mi),
            match cell {
                Ok(m) => FogScore::Scored(m),
                Err(e) => FogScore::Failed(e.to_string()),
            },
        );
    }
    out
}
