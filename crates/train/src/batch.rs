//! A training batch on the host ([`HostBatch`]): its views, ground truth and fog truth as
//! flat `f32` arrays, split over devices for data-parallel steps, and turned into tensors.

use burn::prelude::*;

/// A batch on the host: images `[B, 3, H, W]` in 0…255 (8-bit values), disparity and mask
/// `[B, 1, H, W]`; with fog rendered on the fly also the left view's transmission `[B, 1, H, W]`
/// and the airlight `[B, 3]` (0…1) the fog was drawn with, for networks that estimate them.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct HostBatch {
    /// Samples in the batch (B).
    pub batch: usize,
    /// Crop height H in pixels.
    pub height: usize,
    /// Crop width W in pixels.
    pub width: usize,
    /// Clean left views, `[B, 3, H, W]`.
    pub clean_left: Vec<f32>,
    /// Clean right views, `[B, 3, H, W]`.
    pub clean_right: Vec<f32>,
    /// Foggy left views, `[B, 3, H, W]`; the clean ones where the data has no fog.
    pub fog_left: Vec<f32>,
    /// Foggy right views, `[B, 3, H, W]`; the clean ones where the data has no fog.
    pub fog_right: Vec<f32>,
    /// Left-view ground-truth disparity in pixels, `[B, 1, H, W]`; 0 where not supervised.
    pub disp: Vec<f32>,
    /// 1 where `disp` is supervised (finite and below the network's limit), else 0.
    pub valid: Vec<f32>,
    /// What the fog was drawn with, when every sample's fog was rendered on the fly (`None`
    /// when any sample's fog was pre-rendered or ImageNet-C's, or the data is not fogged).
    pub fog_truth: Option<FogTruth>,
    /// Each sample's id, in batch order.
    pub ids: Vec<String>,
}

/// What fog rendered on the fly was drawn with, for every sample of a [`HostBatch`].
#[derive(Clone, Debug, PartialEq)]
pub struct FogTruth {
    /// The left view's transmission, `[B, 1, H, W]`.
    pub t_left: Vec<f32>,
    /// The airlight, `[B, 3]` (0…1).
    pub airlight: Vec<f32>,
}

impl HostBatch {
    /// The batch cut into `n` consecutive parts whose sizes differ by at most one (the first
    /// ones larger), for data-parallel training; `n` is at most the batch.
    pub fn split(&self, n: usize) -> Vec<HostBatch> {
        let n = n.clamp(1, self.batch.max(1));
        let px = self.height * self.width;
        let mut out = Vec::with_capacity(n);
        let mut start = 0;
        for k in 0..n {
            let len = self.batch / n + usize::from(k < self.batch % n);
            let cut = |v: &[f32], per: usize| {
                if v.is_empty() {
                    Vec::new()
                } else {
                    v[start * per..(start + len) * per].to_vec()
                }
            };
            out.push(HostBatch {
                batch: len,
                height: self.height,
                width: self.width,
                clean_left: cut(&self.clean_left, 3 * px),
                clean_right: cut(&self.clean_right, 3 * px),
                fog_left: cut(&self.fog_left, 3 * px),
                fog_right: cut(&self.fog_right, 3 * px),
                disp: cut(&self.disp, px),
                valid: cut(&self.valid, px),
                fog_truth: self.fog_truth.as_ref().map(|f| FogTruth {
                    t_left: cut(&f.t_left, px),
                    airlight: cut(&f.airlight, 3),
                }),
                ids: self.ids[start..start + len].to_vec(),
            });
            start += len;
        }
        out
    }

    /// One of the image fields as `[B, 3, H, W]`.
    pub fn images(&self, v: &[f32], dev: &Device) -> Tensor<4> {
        Tensor::from_data(
            TensorData::new(v.to_vec(), [self.batch, 3, self.height, self.width]),
            dev,
        )
    }

    /// Disparity and validity mask, `[B, 1, H, W]` each.
    pub fn disparity(&self, dev: &Device) -> (Tensor<4>, Tensor<4>) {
        let s = [self.batch, 1, self.height, self.width];
        (
            Tensor::from_data(TensorData::new(self.disp.clone(), s), dev),
            Tensor::from_data(TensorData::new(self.valid.clone(), s), dev),
        )
    }

    /// Mean end-point error of a prediction over the supervised pixels: `pred` is
    /// `[k·B, 1, H, W]`, k stacked copies of the batch (clean and foggy halves) scored alike.
    pub fn epe(&self, pred: Tensor<4>) -> f32 {
        let v: Vec<f32> = pred.into_data().try_to_vec().unwrap_or_default();
        let n = self.disp.len();
        let (mut s, mut c) = (0.0f64, 0.0f64);
        for (i, p) in v.iter().enumerate() {
            let k = i % n.max(1);
            if self.valid[k] > 0.0 {
                s += f64::from((p - self.disp[k]).abs());
                c += 1.0;
            }
        }
        if c > 0.0 { (s / c) as f32 } else { f32::NAN }
    }

    /// The left transmission `[B, 1, H, W]` and airlight `[B, 3]`, if the fog was rendered on
    /// the fly for every sample.
    pub fn fog_truth(&self, dev: &Device) -> Option<(Tensor<4>, Tensor<2>)> {
        self.fog_truth.as_ref().map(|f| {
            (
                Tensor::from_data(
                    TensorData::new(f.t_left.clone(), [self.batch, 1, self.height, self.width]),
                    dev,
                ),
                Tensor::from_data(TensorData::new(f.airlight.clone(), [self.batch, 3]), dev),
            )
        })
    }
}
