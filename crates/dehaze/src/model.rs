//! Either dehazer behind one module, and parameter counting.

use crate::aod::AodNet;
use crate::config::DehazeConfig;
use crate::ffa::FfaNet;
use burn::module::{Module, ModuleVisitor, Param};
use burn::prelude::*;

// Built once and moved rarely; boxing would hide the variants from burn's Module derive.
#[allow(clippy::large_enum_variant)]
/// A dehazer network of either kind, as [`DehazeConfig`] chooses.
#[derive(Module, Debug)]
pub enum DehazeNet {
    /// AOD-Net.
    Aod(AodNet),
    /// FFA-Net.
    Ffa(FfaNet),
}

impl DehazeNet {
    /// A seeded initialisation with canonical parameter ids (so optimizer state reloads).
    pub fn new(cfg: &DehazeConfig, device: &Device) -> Self {
        netcore::record::canonical_ids(match cfg {
            DehazeConfig::AodNet => DehazeNet::Aod(AodNet::new(device)),
            DehazeConfig::FfaNet(f) => DehazeNet::Ffa(FfaNet::new(f, device)),
        })
    }

    /// `[B, 3, H, W]` hazy in 0…1 → dehazed (not clamped: the losses see the raw output).
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        match self {
            DehazeNet::Aod(a) => a.forward(x),
            DehazeNet::Ffa(f) => f.forward(x),
        }
    }
}

struct Count(usize);

impl ModuleVisitor for Count {
    fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
        self.0 += p.lazy_shape().num_elements();
    }
}

/// Number of trainable values.
pub fn parameters<M: Module>(m: &M) -> usize {
    let mut c = Count(0);
    m.visit(&mut c);
    c.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aod_net_has_the_papers_1761_parameters_and_ffa_the_official_count() {
        let dev = Device::flex();
        assert_eq!(
            parameters(&DehazeNet::new(&DehazeConfig::AodNet, &dev)),
            1761
        );
        // The official FFA(gps=3, blocks=19): per block 2 convs 64·64·9 + 64 and two attention
        // bottlenecks (CA 64→8→64, PA 64→8→1); per group a 3×3 conv; head, fusion, PA, tail.
        let conv = |i: usize, o: usize, k: usize| i * o * k * k + o;
        let block =
            2 * conv(64, 64, 3) + conv(64, 8, 1) + conv(8, 64, 1) + conv(64, 8, 1) + conv(8, 1, 1);
        let group = 19 * block + conv(64, 64, 3);
        let want = conv(3, 64, 3)
            + 3 * group
            + conv(192, 4, 1)
            + conv(4, 192, 1)
            + conv(64, 8, 1)
            + conv(8, 1, 1)
            + conv(64, 64, 3)
            + conv(64, 3, 3);
        let ffa = DehazeConfig::preset("ffa-net").unwrap();
        assert_eq!(parameters(&DehazeNet::new(&ffa, &dev)), want);
        assert_eq!(want, 4_455_913);
    }

    #[test]
    fn aod_net_is_the_identity_where_k_is_one() {
        // J = ReLU(K·I − K + 1) = I when K = 1: zero weights, conv5 bias 1.
        let dev = Device::flex();
        let net = AodNet::new(&dev);
        let zero = |c: netcore::conv::Conv, b: f32| {
            let w = c.weight.val().zeros_like();
            let bias = c.bias.as_ref().map(|x| x.val().zeros_like() + b);
            netcore::conv::Conv {
                weight: Param::from_tensor(w),
                bias: bias.map(Param::from_tensor),
                ..c
            }
        };
        let net = AodNet {
            conv1: zero(net.conv1, 0.0),
            conv2: zero(net.conv2, 0.0),
            conv3: zero(net.conv3, 0.0),
            conv4: zero(net.conv4, 0.0),
            conv5: zero(net.conv5, 1.0),
        };
        let x: Tensor<4> = Tensor::random(
            [1, 3, 6, 5],
            burn::tensor::Distribution::Uniform(0.0, 1.0),
            &dev,
        );
        let e: f32 = (net.forward(x.clone()) - x).abs().max().into_scalar();
        assert!(e < 1e-6, "{e}");
    }
}
