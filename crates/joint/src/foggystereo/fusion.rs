//! FoggyStereo's fusion of the aggregated cost and fog volumes: each is weighted by its variance
//! along disparity (a volume that discriminates between candidates has a large one), the two are
//! concatenated and three 3-D convolutions give one cost per candidate; the disparity is the
//! softmax-weighted mean of the candidates (soft argmin, as PSMNet regresses it).

use super::volume3d::{Block3, Conv3};
use burn::prelude::*;
use burn::tensor::activation::{relu, softmax};
use netcore::norm::NormKind;

#[derive(Module, Debug)]
pub(crate) struct Fusion {
    pub blocks: Vec<Block3>,
    pub cost: Conv3,
}

impl Fusion {
    pub fn new(c: usize, norm: NormKind, device: &Device) -> Self {
        Fusion {
            blocks: vec![
                Block3::new(2 * c, c, 1, norm, device),
                Block3::new(c, c, 1, norm, device),
            ],
            cost: Conv3::new(c, 1, 1, device),
        }
    }

    /// Cost and fog volumes `[B, D, C, h, w]` → `[B, 1, h, w]` disparity in pixels of the full
    /// resolution, `scale` times the volumes'.
    pub fn forward(&self, cost: Tensor<5>, fog: Tensor<5>, scale: usize) -> Tensor<4> {
        let weighted = |v: Tensor<5>| v.clone().var_bias(1) * v;
        let x = Tensor::cat(vec![weighted(cost), weighted(fog)], 2);
        let x = self.blocks.iter().fold(x, |x, b| relu(b.forward(x)));
        let c = self.cost.forward(x);
        let [b, d, _, h, w] = c.dims();
        regress(c.reshape([b, d, h, w]), scale)
    }
}

/// `[B, D, h, w]` costs (higher: likelier) → `[B, 1, h, w]` soft-argmin disparity, candidate
/// `i` standing for `scale·i` pixels (0 for `i = 0`, whose render the fog volume takes at 1 px:
/// one at infinity is undefined).
pub fn regress(cost: Tensor<4>, scale: usize) -> Tensor<4> {
    let [_, d, _, _] = cost.dims();
    let values: Vec<f32> = (0..d).map(|i| (scale * i) as f32).collect();
    let values = Tensor::<4>::from_data(TensorData::new(values, [1, d, 1, 1]), &cost.device());
    let p = softmax(cost, 1);
    let shape = p.dims();
    (p * values.expand(shape)).sum_dim(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn soft_argmin_of_a_peaked_cost_is_its_candidate() {
        let dev = Device::flex();
        // Costs 0, 20, 0 for candidates 0, 4, 8 px: the mean is 4 px; equal costs give 4 px too.
        let c =
            Tensor::<4>::from_data(TensorData::new(vec![0.0f32, 20.0, 0.0], [1, 3, 1, 1]), &dev);
        let d: f32 = regress(c, 4).into_scalar();
        assert!((d - 4.0).abs() < 1e-4);
        let c =
            Tensor::<4>::from_data(TensorData::new(vec![0.0f32, 0.0, 20.0], [1, 3, 1, 1]), &dev);
        let d: f32 = regress(c, 4).into_scalar();
        assert!((d - 8.0).abs() < 1e-4);
    }

    #[test]
    fn fusion_gives_one_disparity_per_pixel() {
        let dev = Device::flex();
        let f = Fusion::new(4, NormKind::Batch, &dev);
        let v: Tensor<5> = Tensor::random(
            [1, 8, 4, 2, 3],
            burn::tensor::Distribution::Uniform(0.0, 1.0),
            &dev,
        );
        let d = f.forward(v.clone(), v, 4);
        assert_eq!(d.dims(), [1, 1, 2, 3]);
        let d: Vec<f32> = d.into_data().try_to_vec().unwrap();
        assert!(d.iter().all(|v| (0.0..=28.0).contains(v)), "{d:?}");
    }
}
