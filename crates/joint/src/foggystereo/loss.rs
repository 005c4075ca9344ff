//! FoggyStereo's three losses, as its supplement lists them: L1 on the disparity; L1 between the
//! log render at the true disparity, `ln|I − L̂∞| + β̂·Z`, and the clean image's `ln|J − L̂∞|`,
//! in RGB and in grey (which supervises the scattering head through the physics, with no fog
//! ground truth); and L1 between the airlight and the mean intensity of the foggy pixels whose
//! disparity is below 1.5 px (the farthest, where `I ≈ L∞`). The render terms leave out pixels
//! where the estimated optical depth reaches its clamp or the foggy grey is within three 8-bit
//! steps of the airlight (there the logarithm measures rounding). The loss weights are unpublished:
//! all 1 by default. Scenes without such far pixels give the airlight term nothing; the
//! `airlight = "rendered"` option takes the rendered fog's airlight instead.
//!
//! `render_form = "rehaze"` (ours, not the paper's) compares the clean view re-hazed at the true
//! disparity, `J·T̂ + L̂∞·(1 − T̂)`, with the foggy one instead, in linear intensity over every
//! supervised pixel. Both forms hold at the true fog; they differ where the fog has buried the
//! scene (`I ≈ L∞`): there the log form's `ln|I − L̂∞|` measures the airlight's error, not the
//! fog. The mask drops them only where `β̂·Z` reaches the clamp, so while `β̂` is low they stay
//! in and hold it low: on foggy FlyingShapes the log form's loss over `β̂·f·b` has a local
//! minimum near 3 px below a barrier, and trained FoggyStereo-tiny stays there for true values of
//! 6–20 px (docs/joint.md). The re-hazed error at such pixels is at most the airlight's error.

use super::FoggyOutput;
use super::fog_volume::{render, with_grey};
use crate::config::Render;
use burn::prelude::*;
use serde::{Deserialize, Serialize};

/// Pixels whose foggy grey is nearer than this to the estimated airlight (three 8-bit steps)
/// are left out of the render terms.
pub const RENDER_FLOOR: f32 = 3.0 / 255.0;

/// How the render terms compare the estimated fog with the views.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RenderForm {
    /// `|ln|I − L̂∞| + β̂·Z − ln|J − L̂∞||` over the informative pixels (the supplement's).
    Log,
    /// `|J·T̂ + L̂∞·(1 − T̂) − I|` with `T̂ = e^(−β̂·Z)`, over every supervised pixel.
    Rehaze,
}

/// What the airlight estimate is compared with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AirlightTarget {
    /// The mean grey of the foggy pixels nearer than `far_disparity` to zero disparity (the
    /// paper's).
    FarPixels,
    /// The airlight the fog was rendered with (a synthetic-data shortcut).
    Rendered,
}

/// `[loss]` of a FoggyStereo training config.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FoggyLossConfig {
    /// Weight of the L1 disparity term (over the supervised pixels).
    #[serde(default = "one")]
    pub disparity: f32,
    /// The RGB render term.
    #[serde(default = "one")]
    pub render: f32,
    /// The grey render term.
    #[serde(default = "one")]
    pub render_grey: f32,
    /// Weight of the L1 airlight term.
    #[serde(default = "one")]
    pub airlight: f32,
    /// The form of the render terms (by default the paper's log form).
    #[serde(default = "log_form")]
    pub render_form: RenderForm,
    /// What the airlight term compares with (by default the far pixels, as in the paper).
    #[serde(default = "far_pixels")]
    pub airlight_target: AirlightTarget,
    /// Pixels whose true disparity is below this are "far" (the paper: 1.5).
    #[serde(default = "default_far")]
    pub far_disparity: f32,
    /// Ground truth at or above this is not supervised.
    #[serde(default = "default_max_disp")]
    pub max_disp: f32,
}

fn one() -> f32 {
    1.0
}
fn log_form() -> RenderForm {
    RenderForm::Log
}
fn far_pixels() -> AirlightTarget {
    AirlightTarget::FarPixels
}
fn default_far() -> f32 {
    1.5
}
fn default_max_disp() -> f32 {
    192.0
}

impl Default for FoggyLossConfig {
    fn default() -> Self {
        FoggyLossConfig {
            disparity: 1.0,
            render: 1.0,
            render_grey: 1.0,
            airlight: 1.0,
            render_form: RenderForm::Log,
            airlight_target: AirlightTarget::FarPixels,
            far_disparity: default_far(),
            max_disp: default_max_disp(),
        }
    }
}

/// The ground truth of a batch.
#[derive(Clone, Debug)]
pub(crate) struct FoggyTargets {
    /// `[B, 1, H, W]` left disparity (pixels) and its 0/1 supervision mask.
    pub disp: Tensor<4>,
    pub valid: Tensor<4>,
    /// `[B, 3, H, W]` clean and foggy left views, 0…1.
    pub clean: Tensor<4>,
    pub foggy: Tensor<4>,
    /// `[B, 3]` the airlight the fog was rendered with.
    pub airlight: Tensor<2>,
}

/// The weighted terms and their sum.
#[derive(Clone, Debug)]
pub(crate) struct FoggyLoss {
    pub total: Tensor<1>,
    pub disparity: Tensor<1>,
    pub render: Tensor<1>,
    pub render_grey: Tensor<1>,
    pub airlight: Tensor<1>,
}

/// The mean of `x` over the pixels (and channels) where `mask` `[B, 1, H, W]` is 1.
fn masked_mean(x: Tensor<4>, mask: Tensor<4>) -> Tensor<1> {
    let [b, c, h, w] = x.dims();
    let m = mask.expand([b, c, h, w]);
    (x * m.clone()).sum() / m.sum().clamp_min(1.0)
}

pub(crate) fn loss(
    out: &FoggyOutput,
    t: &FoggyTargets,
    cfg: &FoggyLossConfig,
    max_optical_depth: f32,
) -> FoggyLoss {
    let [b, _, h, w] = t.disp.dims();
    let disparity = masked_mean(
        (out.disparity.clone() - t.disp.clone()).abs(),
        t.valid.clone(),
    );

    // The renders at the true depth. In the log form, pixels whose estimated optical depth
    // reaches the clamp, or whose foggy grey lies within RENDER_FLOOR of the airlight, are left
    // out: there `ln|I − L̂∞|` measures the 8-bit rounding of I, not the fog.
    let tau = (out.beta.clone().reshape([b, 1, 1, 1]).expand([b, 1, h, w])
        / t.disp.clone().clamp_min(1.0))
    .clamp_max(max_optical_depth);
    let shape = [b, 4, h, w];
    let a1 = out.airlight.clone().reshape([b, 1, 1, 1]);
    let a = a1.clone().expand(shape);
    let (err, mask) = match cfg.render_form {
        RenderForm::Log => {
            let grey_gap = (t.foggy.clone().mean_dim(1) - a1.expand([b, 1, h, w])).abs();
            let informative = tau.clone().lower_elem(max_optical_depth).float()
                * grey_gap.greater_equal_elem(RENDER_FLOOR).float();
            let rendered = render(
                with_grey(t.foggy.clone()),
                a.clone(),
                tau.expand(shape),
                Render::Log,
            );
            let target = render(
                with_grey(t.clean.clone()),
                a,
                Tensor::zeros(shape, &t.disp.device()),
                Render::Log,
            );
            (
                (rendered - target).abs(),
                t.valid.clone() * informative.detach(),
            )
        }
        RenderForm::Rehaze => {
            let transmission = tau.neg().exp().expand(shape);
            let rehazed =
                with_grey(t.clean.clone()) * transmission.clone() + a * (transmission.neg() + 1.0);
            (
                (rehazed - with_grey(t.foggy.clone())).abs(),
                t.valid.clone(),
            )
        }
    };
    let render_rgb = masked_mean(err.clone().narrow(1, 0, 3), mask.clone());
    let render_grey = masked_mean(err.narrow(1, 3, 1), mask);

    let airlight = match cfg.airlight_target {
        AirlightTarget::Rendered => (out.airlight.clone() - t.airlight.clone().mean_dim(1))
            .abs()
            .mean(),
        AirlightTarget::FarPixels => {
            let far = t.valid.clone() * t.disp.clone().lower_elem(cfg.far_disparity).float();
            let count = far.clone().sum_dim(3).sum_dim(2).reshape([b, 1]);
            let grey = t.foggy.clone().mean_dim(1);
            let mean =
                (grey * far).sum_dim(3).sum_dim(2).reshape([b, 1]) / count.clone().clamp_min(1.0);
            let has = count.greater_elem(0.0).float();
            ((out.airlight.clone() - mean).abs() * has.clone()).sum() / has.sum().clamp_min(1.0)
        }
    };
    let total = disparity.clone() * cfg.disparity
        + render_rgb.clone() * cfg.render
        + render_grey.clone() * cfg.render_grey
        + airlight.clone() * cfg.airlight;
    FoggyLoss {
        total,
        disparity,
        render: render_rgb,
        render_grey,
        airlight,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scalar(t: Tensor<1>) -> f32 {
        t.into_scalar()
    }

    /// A grey 1×2 image (`[1, 3, 1, 2]`) with these two pixel values.
    fn img(v: [f32; 2], dev: &Device) -> Tensor<4> {
        Tensor::from_data(TensorData::new([v, v, v].concat(), [1, 3, 1, 2]), dev)
    }

    /// A 1×2 map (`[1, 1, 1, 2]`).
    fn row(v: [f32; 2], dev: &Device) -> Tensor<4> {
        Tensor::from_data(TensorData::new(v.to_vec(), [1, 1, 1, 2]), dev)
    }

    /// `J·T + L∞·(1 − T)` with `T = e^(−τ)`.
    fn fogged(j: f32, a: f32, tau: f32) -> f32 {
        j * (-tau).exp() + a * (1.0 - (-tau).exp())
    }

    /// The targets of a 1×2 image, both pixels supervised, grey airlight `a`.
    fn targets(
        disp: [f32; 2],
        clean: [f32; 2],
        foggy: [f32; 2],
        a: f32,
        dev: &Device,
    ) -> FoggyTargets {
        FoggyTargets {
            disp: row(disp, dev),
            valid: row([1.0, 1.0], dev),
            clean: img(clean, dev),
            foggy: img(foggy, dev),
            airlight: Tensor::full([1, 3], a, dev),
        }
    }

    #[test]
    fn the_loss_of_hand_built_maps_is_the_hand_computed_sum() {
        let dev = Device::flex();
        // One 1×2 image: a near pixel (8 px) and a far one (1 px, the far-pixel set).
        let row = |v| row(v, &dev);
        // True fog: L∞ = 0.9, β·f·b = 8: T = e^(−1) at 8 px, e^(−8) → clamped τ 5 at 1 px.
        let (a, j) = (0.9f32, [0.2f32, 0.5]);
        let tau = [1.0f32, 5.0];
        let foggy = [fogged(j[0], a, tau[0]), fogged(j[1], a, tau[1])];
        let t = targets([8.0, 1.0], j, foggy, a, &dev);
        let close = |x: f32, y: f32| assert!((x - y).abs() < 1e-4, "{x} vs {y}");
        // The true fog and disparity: every term 0 but the airlight's (far pixel grey vs 0.9);
        // the far pixel (τ clamped, I within 3/255 of L∞) is left out of the render terms.
        let exact = FoggyOutput {
            disparity: row([8.0, 1.0]),
            beta: Tensor::full([1, 1], 8.0, &dev),
            airlight: Tensor::full([1, 1], a, &dev),
        };
        let l = loss(&exact, &t, &FoggyLossConfig::default(), 5.0);
        close(scalar(l.disparity), 0.0);
        close(scalar(l.render), 0.0);
        close(scalar(l.render_grey), 0.0);
        close(scalar(l.airlight), (a - foggy[1]).abs());
        // β·f·b 4 instead of 8: τ is 0.5 (not 1) at 8 px, so the near pixel's render is off by
        // 0.5 (the far one is still left out: its I is 0.0027 from L∞); disparity errors 1 and 0.5.
        let off = FoggyOutput {
            disparity: row([9.0, 0.5]),
            beta: Tensor::full([1, 1], 4.0, &dev),
            airlight: Tensor::full([1, 1], a, &dev),
        };
        let cfg = FoggyLossConfig {
            airlight_target: AirlightTarget::Rendered,
            render_grey: 2.0,
            ..Default::default()
        };
        let l = loss(&off, &t, &cfg, 5.0);
        close(scalar(l.disparity.clone()), 0.75);
        close(scalar(l.render.clone()), 0.5);
        close(scalar(l.render_grey.clone()), 0.5);
        close(scalar(l.airlight.clone()), 0.0);
        close(scalar(l.total), 0.75 + 0.5 + 2.0 * 0.5);
        // Light fog (τ 0.25 and 2): both pixels count; β·f·b 1 instead of 2 gives τ̂ 1/8 and 1,
        // render errors 0.125 and 1.
        let t2 = targets(
            [8.0, 1.0],
            j,
            [fogged(j[0], a, 0.25), fogged(j[1], a, 2.0)],
            a,
            &dev,
        );
        let guess = FoggyOutput {
            beta: Tensor::full([1, 1], 1.0, &dev),
            ..exact.clone()
        };
        let l = loss(&guess, &t2, &FoggyLossConfig::default(), 5.0);
        close(scalar(l.render), (0.125 + 1.0) / 2.0);
    }

    #[test]
    fn the_rehazed_form_compares_the_clean_view_fogged_by_the_estimate_with_the_foggy_one() {
        let dev = Device::flex();
        let row = |v| row(v, &dev);
        // Pixels at 8 and 1 px, L∞ = 0.9, true β·f·b = 2: τ 0.25 and 2.
        let (a, j) = (0.9f32, [0.2f32, 0.5]);
        let foggy = [fogged(j[0], a, 0.25), fogged(j[1], a, 2.0)];
        let t = targets([8.0, 1.0], j, foggy, a, &dev);
        let cfg = FoggyLossConfig {
            render_form: RenderForm::Rehaze,
            ..Default::default()
        };
        // β̂·f·b 1: τ̂ 1/8 and 1, errors |(J − L∞)·(e^(−τ̂) − e^(−τ))| in every channel and grey.
        let guess = FoggyOutput {
            disparity: row([8.0, 1.0]),
            beta: Tensor::full([1, 1], 1.0, &dev),
            airlight: Tensor::full([1, 1], a, &dev),
        };
        let l = loss(&guess, &t, &cfg, 5.0);
        let want = (0.7 * ((-0.125f32).exp() - (-0.25f32).exp())
            + 0.4 * ((-1.0f32).exp() - (-2.0f32).exp()))
            / 2.0;
        for got in [scalar(l.render), scalar(l.render_grey)] {
            assert!((got - want).abs() < 1e-5, "{got} vs {want}");
        }
    }

    #[test]
    fn buried_pixels_give_the_log_form_a_local_minimum_and_not_the_rehazed_one() {
        let dev = Device::flex();
        let row = |v| row(v, &dev);
        // True β·f·b 16, L∞ 0.9: a near pixel at 16 px (τ 1) and a background one at 2 px
        // (τ 8, buried: I within 0.0002 of L∞). The airlight estimate is 0.05 low.
        let (a, j) = (0.9f32, [0.2f32, 0.5]);
        let tau = [1.0f32, 8.0];
        let foggy = [fogged(j[0], a, tau[0]), fogged(j[1], a, tau[1])];
        let t = targets([16.0, 2.0], j, foggy, a, &dev);
        let curve = |form: RenderForm| -> Vec<f32> {
            let cfg = FoggyLossConfig {
                render_form: form,
                ..Default::default()
            };
            (1..=24)
                .map(|k| {
                    let out = FoggyOutput {
                        disparity: row([16.0, 2.0]),
                        beta: Tensor::full([1, 1], k as f32, &dev),
                        airlight: Tensor::full([1, 1], a - 0.05, &dev),
                    };
                    scalar(loss(&out, &t, &cfg, 5.0).render)
                })
                .collect()
        };
        // Log form: the background's |ln 0.05 + k/2 − ln 0.35| holds β̂·f·b near 3.9 until k/2
        // reaches the clamp (k = 10) and drops it; hand-derived, the minima are at 4 and 18.
        let log = curve(RenderForm::Log);
        assert!(log[3] < log[2] && log[3] < log[4], "{log:?}");
        assert!(log[8] > log[3] + 1.0, "{log:?}");
        // Re-hazed: falls all the way from 1 to 18 (the minimum, above 16 by the airlight's error).
        let rehazed = curve(RenderForm::Rehaze);
        assert!(rehazed[..18].windows(2).all(|w| w[1] < w[0]), "{rehazed:?}");
        assert!(rehazed[18] > rehazed[17], "{rehazed:?}");
    }

    #[test]
    fn the_render_form_is_read_from_the_loss_table_and_defaults_to_the_papers() {
        let parse = |text: &str| toml::from_str::<FoggyLossConfig>(text);
        assert_eq!(parse("").unwrap().render_form, RenderForm::Log);
        let c = parse("render_form = \"rehaze\"").unwrap();
        assert_eq!(c.render_form, RenderForm::Rehaze);
        assert!(parse("render_form = \"linear\"").is_err());
    }
}
