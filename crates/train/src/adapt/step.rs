//! What every family's `fogbench adapt` shares: the preparation of an adaptation run (the
//! config's checks and the resume key) and one step's passes and losses, so that a family
//! supplies only how its network turns a pair into disparities.

use super::{AdaptConfig, AdaptInputs, PseudoLabeler, adapt_losses};
use crate::batch::HostBatch;
use crate::{Run, Terms, TrainError};
use burn::prelude::*;
use std::path::Path;
use std::sync::Arc;

/// A network's passes over a batch as an adaptation step needs them. Views are
/// `[B, 3, H, W]` in 0–255 (the batch's range); every disparity is `[B, 1, H, W]` in pixels
/// at the views' size.
pub trait AdaptPasses: Sync {
    /// The trained network's disparities, tracked for gradients: one per iteration or scale,
    /// coarse to fine, the last its answer.
    fn trained(&self, left: Tensor<4>, right: Tensor<4>) -> Vec<Tensor<4>>;
    /// The trained network's answer without gradients, views on the inner (non-autodiff)
    /// device.
    fn detached(&self, left: Tensor<4>, right: Tensor<4>) -> Tensor<4>;
    /// The frozen source network's answer, views on the inner device.
    fn source(&self, left: Tensor<4>, right: Tensor<4>) -> Tensor<4>;
}

/// `[B, C, H, W]` mirrored left to right.
fn mirror(t: Tensor<4>) -> Tensor<4> {
    t.flip([3])
}

/// One adaptation step of `net` on `hb`: the clean pair and (when the fog term is on) the
/// fogged pair in one trained batch, as the students train; beside it, on the other core,
/// the detached passes (the mirrored pair's disparity for the left-right check, the frozen
/// source's answer for the anchor), which need none of its results. `dev` is the autodiff
/// device, `inner` the one the detached passes run on.
pub fn adapt_step(
    cfg: &AdaptConfig,
    hb: &HostBatch,
    dev: &Device,
    inner: &Device,
    net: &dyn AdaptPasses,
) -> Terms {
    let (left, right) = (
        hb.images(&hb.clean_left, dev),
        hb.images(&hb.clean_right, dev),
    );
    let b = hb.batch;
    let with_fog = cfg.fog > 0.0 && !hb.fog_left.is_empty();
    let (l_in, r_in) = if with_fog {
        (
            Tensor::cat(vec![left.clone(), hb.images(&hb.fog_left, dev)], 0),
            Tensor::cat(vec![right.clone(), hb.images(&hb.fog_right, dev)], 0),
        )
    } else {
        (left.clone(), right.clone())
    };
    let host = |v: &[f32]| hb.images(v, inner);
    let detached = || {
        let right_disp = (cfg.photometric > 0.0 && cfg.lr_check).then(|| {
            let d = net.detached(mirror(host(&hb.clean_right)), mirror(host(&hb.clean_left)));
            mirror(d).into_data()
        });
        let source = (cfg.anchor > 0.0).then(|| {
            net.source(host(&hb.clean_left), host(&hb.clean_right))
                .into_data()
        });
        (right_disp, source)
    };
    let (out, (right_disp, source)) = rayon::join(|| net.trained(l_in, r_in), detached);
    let to_dev = |d: TensorData| Tensor::<4>::from_data(d, dev);
    let (right_disp, source) = (right_disp.map(to_dev), source.map(to_dev));
    let (clean, fog) = if with_fog {
        let part = |k: usize| -> Vec<Tensor<4>> {
            out.iter().map(|d| d.clone().narrow(0, k * b, b)).collect()
        };
        (part(0), Some(part(1)))
    } else {
        (out, None)
    };
    let pseudo = (cfg.pseudo > 0.0).then(|| hb.disparity(dev));
    let terms = adapt_losses(
        cfg,
        &AdaptInputs {
            left,
            right,
            clean,
            right_disp,
            fog,
            source,
            pseudo,
        },
    );
    Terms {
        total: terms.total,
        values: terms.values,
    }
}

/// The run of an adaptation config (read with `sets`) adapting the weights at `source` into
/// `out`, labelled by `labeler`, and the config's remaining keys (the family's own). The
/// config must hold an `[adapt]` table and read an `unlabelled` data source; a checkpoint
/// resumes only under the same config, source weights and labeler. Errors name the file.
pub fn prepare_adaptation(
    config: &Path,
    out: &Path,
    sets: &[String],
    source: &Path,
    labeler: Option<Arc<dyn PseudoLabeler>>,
) -> Result<(Run, toml::Table), TrainError> {
    let (mut run, rest) = Run::prepare(config, out, sets)?;
    let refuse = |reason: String| TrainError::ConfigFile {
        path: config.to_path_buf(),
        reason,
    };
    if run.cfg.adapt.is_none() {
        return Err(refuse("an adaptation config needs an [adapt] table".into()));
    }
    if run.cfg.data.source != "unlabelled" {
        return Err(refuse(format!(
            "data.source = {:?}: adaptation reads unlabelled pairs (source = \"unlabelled\")",
            run.cfg.data.source
        )));
    }
    // Adapting OUT's own weights into OUT would replace the source the run reads.
    for written in [run.weights_path(), run.checkpoint_path()] {
        stereo_io::atomic::ensure_not_input(&written, &[source])?;
    }
    let labels = labeler.as_ref().map(|l| l.identity()).unwrap_or_default();
    run.config_sha256 = stereo_io::provenance::hash_files(
        &[source],
        &format!("{}\nlabels {labels}", run.config_sha256),
    )?;
    run.labeler = labeler;
    Ok((run, rest))
}
