//! One step's gradients on one device, or data-parallel over several: the batch split into
//! parts, each part's gradients (weighted by its [`Task::share`]) moved to the first device and
//! summed there, one optimizer step after. This is burn-train's multi-device strategy, which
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
    let mut acc = GradientsAccumulator::<T::Model>::new();
    let mut total = 0f64;
    let mut values: Values = Vec::new();
    for ((part, dev), share) in parts.iter().zip(&devices).zip(&shares) {
        let w = if sum > 0.0 { share / sum } else { 0.0 };
        let local = model.clone().fork(dev);
        let terms = task.step(&local, part, dev)?;
        total += w * f64::from(terms.total.clone().into_scalar::<f32>());
        if values.is_empty() {
            values = terms.values.iter().map(|(k, _)| (*k, None)).collect();
        }
        for ((_, sum_v), (_, v)) in values.iter_mut().zip(&terms.values) {
            if let Some(v) = v {
                *sum_v = Some(sum_v.unwrap_or(0.0) + w as f32 * v);
            }
        }
        let grads = GradientsParams::from_grads(terms.total.mul_scalar(w).backward(), &local)
            .to_device(ad, model);
        acc.accumulate(model, grads);
    }
    let terms = Terms {
        total: Tensor::from_data(TensorData::new(vec![total as f32], [1]), ad),
        values,
    };
    Ok((terms, total as f32, acc.grads()))
}
