//! Scores of a network's fog estimates against the fog that was rendered: the transmission map's
//! mean absolute and root-mean-square error over the pixels where both are finite, and the
//! airlight's mean absolute error over the colour channels. Means over a dataset are per image
//! (as PSNR is averaged in dehazing papers), [`FogMeans`].

use crate::error::{MetricsError, Result};
use stereo_io::DisparityMap;

/// One image's transmission errors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TransmissionErrors {
    /// Mean absolute error of the transmission (unitless; T itself lies in [0, 1]).
    pub mae: f64,
    /// Root-mean-square error of the transmission.
    pub rmse: f64,
    /// Pixels scored (finite in both maps).
    pub pixels: usize,
}

/// `estimate` against `truth` (maps of one size); `what` names the pair in errors.
pub fn transmission_errors(
    estimate: &DisparityMap,
    truth: &DisparityMap,
    what: &str,
) -> Result<TransmissionErrors> {
    if (estimate.width, estimate.height) != (truth.width, truth.height) {
        return Err(MetricsError::EstimateSize {
            what: what.to_string(),
            ew: estimate.width,
            eh: estimate.height,
            tw: truth.width,
            th: truth.height,
        });
    }
    let (mut abs, mut sq, mut n) = (0.0f64, 0.0f64, 0usize);
    for (e, t) in estimate.data.iter().zip(&truth.data) {
        if e.is_finite() && t.is_finite() {
            let d = f64::from(*e) - f64::from(*t);
            abs += d.abs();
            sq += d * d;
            n += 1;
        }
    }
    if n == 0 {
        return Err(MetricsError::Empty(format!(
            "{what}: no pixel is finite in both transmission maps"
        )));
    }
    Ok(TransmissionErrors {
        mae: abs / n as f64,
        rmse: (sq / n as f64).sqrt(),
        pixels: n,
    })
}

/// The mean absolute error of an airlight over its three channels.
pub fn airlight_error(estimate: [f32; 3], truth: [f32; 3]) -> f64 {
    estimate
        .iter()
        .zip(&truth)
        .map(|(e, t)| (f64::from(*e) - f64::from(*t)).abs())
        .sum::<f64>()
        / 3.0
}

/// Per-image means of a dataset's fog-estimate errors.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FogMeans {
    /// Sum, or after [`FogMeans::means`] mean, of the images' transmission MAE.
    pub transmission_mae: f64,
    /// The same for the transmission RMSE.
    pub transmission_rmse: f64,
    /// The same for the airlight's error ([`airlight_error`], channels on the 0–1 scale the
    /// fog was rendered with).
    pub airlight: f64,
    /// Images added.
    pub samples: usize,
}

impl FogMeans {
    /// Adds one image's errors.
    pub fn add(&mut self, t: TransmissionErrors, airlight: f64) {
        self.transmission_mae += t.mae;
        self.transmission_rmse += t.rmse;
        self.airlight += airlight;
        self.samples += 1;
    }

    /// The means (NaN without samples).
    pub fn means(&self) -> FogMeans {
        let n = self.samples as f64;
        FogMeans {
            transmission_mae: self.transmission_mae / n,
            transmission_rmse: self.transmission_rmse / n,
            airlight: self.airlight / n,
            samples: self.samples,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transmission_errors_skip_non_finite_pixels_and_airlight_averages_channels() {
        let est = DisparityMap::from_vec(2, 2, vec![0.5, 0.2, f32::NAN, 1.0]);
        let truth = DisparityMap::from_vec(2, 2, vec![0.25, 0.2, 0.3, 0.5]);
        let e = transmission_errors(&est, &truth, "s").unwrap();
        // Errors 0.25, 0, 0.5 over three pixels.
        assert!((e.mae - 0.25).abs() < 1e-9);
        assert!((e.rmse - ((0.0625 + 0.25) / 3.0f64).sqrt()).abs() < 1e-7);
        assert_eq!(e.pixels, 3);
        assert!((airlight_error([0.8; 3], [0.9, 0.9, 0.6]) - 0.4 / 3.0).abs() < 1e-6);
        let mut m = FogMeans::default();
        m.add(e, 0.1);
        m.add(
            TransmissionErrors {
                mae: 0.75,
                rmse: 1.0,
                pixels: 1,
            },
            0.3,
        );
        let m = m.means();
        assert!((m.transmission_mae - 0.5).abs() < 1e-9 && (m.airlight - 0.2).abs() < 1e-9);
        let small = DisparityMap::from_vec(1, 2, vec![0.0, 0.0]);
        let err = transmission_errors(&small, &truth, "sample 7").unwrap_err();
        assert!(
            err.to_string().contains("sample 7: the estimate is 1x2"),
            "{err}"
        );
    }
}
