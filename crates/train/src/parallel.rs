//! One step's gradients on one device, or data-parallel over several: the batch split into
//! parts, one thread per device computing its part's gradients (weighted by its
//! [`Task::share`]), moved to the first device and summed there, one optimizer step after. This is burn-train's multi-device strategy, which
//! runs on every backend; burn 0.22's all-reduce (`burn::tensor::distributed`) runs only on
//! CUDA with NCCL, so it is not what this uses.

use crate::data::HostBatch;
use crate::error::TrainError;
use crate::log::Values;
use crate::run::{Task, Terms};
use burn::module::Module;
use burn::optim::{GradientsAccumulator, GradientsParams};
use burn::prelude::*;

/// The loss terms of `hb`, their total and its gradients, on `ad`; with `others`, the batch
/// is split over `ad` and them, and the logged terms are the parts' weighted means.
pub(crate) fn gradients<T: Task>(
    task: &T,
    model: &T::Model,
    hb: &HostBatch,
    ad: &Device,
    others: &[Device],
) -> Result<(Terms, f32, GradientsParams), TrainError> {
    if others.is_empty() {
        let terms = task.step(model, hb, ad)?;
        let total: f32 = terms.total.clone().into_scalar();
        let grads = GradientsParams::from_grads(terms.total.clone().backward(), model);
        return Ok((terms, total, grads));
    }
    let devices: Vec<&Device> = std::iter::once(ad).chain(others).collect();
    let parts = hb.split(devices.len());
    let shares: Vec<f64> = parts.iter().map(|p| task.share(p)).collect();
    let sum: f64 = shares.iter().sum();
    // One thread per device, so that the devices work at once; each part's graph lives and
    // dies in its thread. A panic is passed on for the loop to report.
    let results: Vec<Result<(GradientsParams, f64, Values, f64), TrainError>> =
        std::thread::scope(|scope| {
            let handles: Vec<_> = parts
                .iter()
                .zip(&devices)
                .zip(&shares)
                .map(|((part, dev), share)| {
                    let w = if sum > 0.0 { share / sum } else { 0.0 };
                    scope.spawn(move || {
                        let local = model.clone().fork(dev);
                        let terms = task.step(&local, part, dev)?;
                        let total = f64::from(terms.total.clone().into_scalar::<f32>());
                        let grads = GradientsParams::from_grads(
                            terms.total.mul_scalar(w).backward(),
                            &local,
                        );
                        Ok((grads, total, terms.values, w))
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
                .collect()
        });
    let mut acc = GradientsAccumulator::<T::Model>::new();
    let mut total = 0f64;
    let mut values: Values = Vec::new();
    for r in results {
        let (grads, part_total, part_values, w) = r?;
        total += w * part_total;
        if values.is_empty() {
            values = part_values.iter().map(|(k, _)| (*k, None)).collect();
        }
        // A part with no weight (no supervised pixel) or no value leaves the logged mean alone.
        for ((_, sum_v), (_, v)) in values.iter_mut().zip(&part_values) {
            if let Some(v) = v.filter(|v| v.is_finite() && w > 0.0) {
                *sum_v = Some(sum_v.unwrap_or(0.0) + w as f32 * v);
            }
        }
        acc.accumulate(model, grads.to_device(ad, model));
    }
    let terms = Terms {
        total: Tensor::from_data(TensorData::new(vec![total as f32], [1]), ad),
        values,
    };
    Ok((terms, total as f32, acc.grads()))
}
