//! The sampler of training batches: pairs of the clean pool (`pool`), their foggy versions
//! (fogsynth on the fly with per-sample seeds, or pre-rendered by `fogbench synth`), augmented
//! (`augment`: scale and stretch, crops, colour jitter, eraser) and gathered into a
//! [`HostBatch`] (`batch`).
//!
//! Every random choice comes from (seed, step, slot): a resumed run sees the same batches.

pub use crate::augment::AugmentConfig;
use crate::augment::{Jitter, crop_chw};
use crate::error::TrainError;
pub use crate::pool::DataConfig;
pub(crate) use crate::pool::{Pool, data_err};
use fogsynth::{FogPlan, FogSpec};
use rayon::prelude::*;
use stereo_io::Image;
use stereo_io::seed::{Rng, sample_seed};

pub use crate::batch::{FogTruth, HostBatch};

/// One sample of a batch (see [`HostBatch`]).
struct Slot {
    id: String,
    views: [Vec<f32>; 4],
    disp: Vec<f32>,
    valid: Vec<f32>,
    /// The left transmission crop and the airlight, when the fog was rendered here.
    fog_truth: Option<(Vec<f32>, [f32; 3])>,
}

/// Draws batches from a pool.
pub(crate) struct Sampler {
    pub pool: Pool,
    pub fog: Option<FogPlan>,
    pub augment: AugmentConfig,
    pub batch: usize,
    pub seed: u64,
    /// Ground truth at or above this is not supervised (RAFT-Stereo: 700; many works: 192).
    pub max_disp: Option<f32>,
}

impl Sampler {
    /// The pool index of batch slot `slot` at step `step`: epochs are seeded permutations.
    pub fn index(&self, step: usize, slot: usize) -> (usize, usize) {
        let n = self.pool.items.len();
        let k = step * self.batch + slot;
        let (epoch, pos) = (k / n, k % n);
        let mut order: Vec<usize> = (0..n).collect();
        let mut rng = Rng::new(sample_seed(self.seed, &format!("epoch/{epoch}")));
        for i in (1..n).rev() {
            let j = rng.below(i as u64 + 1) as usize;
            order.swap(i, j);
        }
        (order[pos], epoch)
    }

    /// The batch of training step `step` (0-based).
    pub fn batch(&self, step: usize) -> Result<HostBatch, TrainError> {
        let [ch, cw] = self.augment.crop;
        let parts: Vec<Result<_, TrainError>> = (0..self.batch)
            .into_par_iter()
            .map(|slot| self.slot(step, slot, ch, cw))
            .collect();
        let mut b = HostBatch {
            batch: self.batch,
            height: ch,
            width: cw,
            ..Default::default()
        };
        let mut truth = Some(FogTruth {
            t_left: Vec::new(),
            airlight: Vec::new(),
        });
        for p in parts {
            let Slot {
                id,
                views: [cl, cr, fl, fr],
                disp,
                valid,
                fog_truth,
            } = p?;
            b.ids.push(id);
            b.clean_left.extend(cl);
            b.clean_right.extend(cr);
            b.fog_left.extend(fl);
            b.fog_right.extend(fr);
            b.disp.extend(disp);
            b.valid.extend(valid);
            match (fog_truth, &mut truth) {
                (Some((t, a)), Some(all)) => {
                    all.t_left.extend(t);
                    all.airlight.extend(a);
                }
                _ => truth = None,
            }
        }
        b.fog_truth = truth;
        Ok(b)
    }

    fn slot(&self, step: usize, slot: usize, ch: usize, cw: usize) -> Result<Slot, TrainError> {
        let (idx, epoch) = self.index(step, slot);
        let item = &self.pool.items[idx];
        let (l, r) = &item.clean;
        let aug = &self.augment;
        if !aug.scales() && (l.width < cw || l.height < ch) {
            return Err(data_err(format!(
                "crop {ch}x{cw} (h×w) does not fit sample {} of {}x{}",
                item.id, l.height, l.width
            )));
        }
        let fogged;
        let mut truth = None;
        let (fl, fr) = match (&item.fog, &self.fog) {
            (Some((a, b)), _) => (a, b),
            (None, Some(plan)) => {
                let key = format!("{}#{epoch}", item.id);
                let p = plan.fog(
                    &key,
                    l,
                    r,
                    item.fog_disp.as_ref().unwrap_or(&item.disp_left),
                    item.disp_right.as_ref(),
                    item.calib.clone(),
                )?;
                // ImageNet-C fog has no transmission (empty): no fog truth to train on.
                truth = (!p.t_left.is_empty()).then(|| (p.t_left, plan.draw(&key).params.airlight));
                fogged = (p.left, p.right);
                (&fogged.0, &fogged.1)
            }
            (None, None) => (l, r),
        };
        // Spatial scale and stretch of the whole sample (fog first: it needs the true depth).
        let scaled;
        let (views_full, disp_full, t_full, width) = if aug.scales() {
            let mut srng = Rng::new(sample_seed(self.seed, &format!("spatial/{step}/{slot}")));
            let (sx, sy) =
                crate::augment::draw_scale(aug, &mut srng, (l.width, l.height), [ch, cw]);
            let size = crate::augment::scaled_size(l.width, l.height, sx, sy);
            let t = truth.as_ref().map(|(t, _): &(Vec<f32>, [f32; 3])| {
                imgproc::resize_bilinear(t, l.width, l.height, 1, size.0, size.1)
            });
            let scale = |img: &Image| crate::augment::scale_image(img, size);
            // Without fog the foggy views are the clean ones: resampled once.
            let foggy = (!std::ptr::eq(fl, l)).then(|| [fl, fr].map(scale));
            scaled = (
                [l, r].map(scale),
                foggy,
                crate::augment::scale_disparity(&item.disp_left, size),
            );
            let [a, b] = &scaled.0;
            let [c, d] = scaled.1.as_ref().unwrap_or(&scaled.0);
            ([a, b, c, d], &scaled.2, t, size.0)
        } else {
            let t = truth.as_ref().map(|(t, _)| t.clone());
            ([l, r, fl, fr], &item.disp_left, t, l.width)
        };
        let height = views_full[0].height;
        if width < cw || height < ch {
            return Err(data_err(format!(
                "crop {ch}x{cw} (h×w) does not fit sample {} of {height}x{width} (after scaling)",
                item.id
            )));
        }
        let mut rng = Rng::new(sample_seed(self.seed, &format!("crop/{step}/{slot}")));
        let x0 = rng.below((width - cw + 1) as u64) as usize;
        let y0 = rng.below((height - ch + 1) as u64) as usize;
        // The right views may sit a few rows off (imperfect rectification); the ground truth
        // is the left view's and stays where it is.
        let y_right = if aug.yjitter > 0 {
            let mut yr = Rng::new(sample_seed(self.seed, &format!("yjitter/{step}/{slot}")));
            let j = aug.yjitter as i64;
            let dy = yr.below((2 * j + 1) as u64) as i64 - j;
            (y0 as i64 + dy).clamp(0, (height - ch) as i64) as usize
        } else {
            y0
        };
        let mut views: Vec<Vec<f32>> = vec![];
        for (k, img) in views_full.into_iter().enumerate() {
            let mut v = Vec::with_capacity(3 * ch * cw);
            let y = if k % 2 == 1 { y_right } else { y0 };
            crop_chw(img, x0, y, cw, ch, &mut v);
            views.push(v);
        }
        if aug.jitter > 0.0 {
            let j = Jitter::draw(&mut rng, aug.jitter);
            let jr = if rng.next_f64() < aug.asymmetric {
                Jitter::draw(&mut rng, aug.jitter)
            } else {
                j
            };
            for (k, v) in views.iter_mut().enumerate() {
                let which = if k % 2 == 0 { j } else { jr };
                which.apply(v, ch * cw);
            }
        }
        if aug.eraser > 0.0 {
            let mut er = Rng::new(sample_seed(self.seed, &format!("eraser/{step}/{slot}")));
            let rects = crate::augment::draw_eraser(aug, &mut er, ch, cw);
            // The same rectangles on the clean and the foggy right view.
            for v in views.iter_mut().skip(1).step_by(2) {
                crate::augment::erase(v, ch, cw, &rects);
            }
        }
        let mut disp = Vec::with_capacity(ch * cw);
        let mut valid = Vec::with_capacity(ch * cw);
        for y in y0..y0 + ch {
            for &d in &disp_full.row(y)[x0..x0 + cw] {
                let ok = d.is_finite() && self.max_disp.is_none_or(|m| d < m);
                disp.push(if ok { d } else { 0.0 });
                valid.push(if ok { 1.0 } else { 0.0 });
            }
        }
        let fog_truth = match (t_full, truth) {
            (Some(t), Some((_, a))) => {
                let t_crop = (y0..y0 + ch)
                    .flat_map(|y| t[y * width + x0..y * width + x0 + cw].iter().copied())
                    .collect();
                Some((t_crop, a))
            }
            _ => None,
        };
        let mut it = views.into_iter();
        let mut next = || it.next().unwrap_or_default();
        Ok(Slot {
            id: item.id.clone(),
            views: [next(), next(), next(), next()],
            disp,
            valid,
            fog_truth,
        })
    }
}

/// The fog plan of a `[fog]` table, if any, for data whose camera sits at `camera`.
pub fn fog_plan(
    spec: Option<&FogSpec>,
    seed: u64,
    camera: Option<fogsynth::spec::CameraHeight>,
) -> Result<Option<FogPlan>, TrainError> {
    Ok(match spec {
        Some(s) => Some(s.plan_for(seed, camera)?),
        None => None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sampler(batch: usize) -> Sampler {
        let data = DataConfig {
            count: 5,
            width: 64,
            height: 48,
            ..Default::default()
        };
        let spec = FogSpec::visibility(30.0);
        Sampler {
            pool: Pool::load(&data, None).unwrap(),
            fog: fog_plan(Some(&spec), 3, None).unwrap(),
            augment: AugmentConfig {
                crop: [32, 48],
                ..Default::default()
            },
            batch,
            seed: 9,
            max_disp: None,
        }
    }

    #[test]
    fn epochs_are_permutations_and_batches_are_reproducible() {
        let s = sampler(2);
        let mut seen: Vec<usize> = (0..5).map(|k| s.index(k / 2, k % 2).0).collect();
        seen.sort();
        assert_eq!(seen, vec![0, 1, 2, 3, 4]);
        let a = s.batch(3).unwrap();
        assert_eq!(a, s.batch(3).unwrap());
        assert_ne!(a, s.batch(4).unwrap());
        assert_eq!(a.clean_left.len(), 2 * 3 * 32 * 48);
        assert!(
            a.clean_left
                .iter()
                .all(|v| (0.0..=255.0).contains(v) && v.fract() == 0.0)
        );
        // Fog brightens the far background towards the airlight: foggy mean above clean mean.
        let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
        assert!(mean(&a.fog_left) > mean(&a.clean_left));
        // FlyingShapes has dense ground truth: every pixel supervised.
        assert!(a.valid.iter().all(|&v| v == 1.0));
    }

    #[test]
    fn fog_rendered_on_the_fly_comes_with_its_transmission_and_airlight() {
        let mut s = sampler(2);
        s.augment.jitter = 0.0;
        let a = s.batch(1).unwrap();
        let n = 32 * 48;
        let truth = a.fog_truth.as_ref().expect("fog rendered on the fly");
        assert_eq!((truth.t_left.len(), truth.airlight.len()), (2 * n, 6));
        // Each foggy pixel is J·T + A·(1 − T) of its clean pixel, up to 8-bit rounding.
        for k in 0..2 {
            for c in 0..3 {
                for i in (0..n).step_by(37) {
                    let t = truth.t_left[k * n + i];
                    let j = a.clean_left[(k * 3 + c) * n + i] / 255.0;
                    let want = j * t + truth.airlight[k * 3 + c] * (1.0 - t);
                    let got = a.fog_left[(k * 3 + c) * n + i] / 255.0;
                    assert!((got - want).abs() < 1.5 / 255.0, "{got} vs {want}");
                }
            }
        }
    }

    /// Mean |left(x) − right(x − d − offset)| over the pixels whose match lies in the crop.
    fn match_error(b: &HostBatch, k: usize, offset: f32) -> f32 {
        let (h, w) = (b.height, b.width);
        let n = h * w;
        let (mut s, mut c) = (0.0f32, 0usize);
        for y in 0..h {
            for x in 0..w {
                let d = b.disp[k * n + y * w + x];
                let xr = x as f32 - d - offset;
                if xr < 0.0 || xr > (w - 1) as f32 {
                    continue;
                }
                let (x0, f) = (xr.floor() as usize, xr - xr.floor());
                let x1 = (x0 + 1).min(w - 1);
                for ch in 0..3 {
                    let at = |v: &[f32], xx: usize| v[(k * 3 + ch) * n + y * w + xx];
                    let r = at(&b.clean_right, x0) * (1.0 - f) + at(&b.clean_right, x1) * f;
                    s += (at(&b.clean_left, x) - r).abs();
                    c += 1;
                }
            }
        }
        s / c as f32
    }

    #[test]
    fn scaled_and_stretched_crops_keep_left_and_right_in_correspondence() {
        let mut s = sampler(2);
        s.augment.jitter = 0.0;
        s.augment.scale = [0.5, 1.0];
        s.augment.stretch_prob = 1.0;
        s.augment.stretch = 0.2;
        let plain = {
            let mut p = sampler(2);
            p.augment.jitter = 0.0;
            p.batch(0).unwrap()
        };
        let b = s.batch(0).unwrap();
        for k in 0..2 {
            // Enlarged views are smoother, so 3 px off costs less than unscaled; the minimum
            // must still sit at the scaled disparity, and about as low as without scaling.
            let at = match_error(&b, k, 0.0);
            let off = match_error(&b, k, 3.0).min(match_error(&b, k, -3.0));
            assert!(
                at < 0.6 * off,
                "sample {k}: {at} at the disparity, {off} 3 px off"
            );
            let base = match_error(&plain, k, 0.0);
            assert!(at < 1.5 * base, "sample {k}: {at} scaled, {base} unscaled");
        }
        // Scaling up by 2^0.3…2^1.2 enlarges the disparities.
        let max = |v: &[f32]| v.iter().copied().fold(0.0, f32::max);
        assert!(
            max(&b.disp) > max(&plain.disp),
            "{} vs {}",
            max(&b.disp),
            max(&plain.disp)
        );
    }

    #[test]
    fn the_eraser_paints_flat_rectangles_on_both_right_views_only() {
        let mut s = sampler(1);
        s.augment.jitter = 0.0;
        s.augment.eraser = 1.0;
        s.augment.eraser_size = [8, 12];
        let b = s.batch(0).unwrap();
        let mut plain = sampler(1);
        plain.augment.jitter = 0.0;
        let p = plain.batch(0).unwrap();
        assert_eq!(b.clean_left, p.clean_left);
        assert_eq!(b.fog_left, p.fog_left);
        let changed = |a: &[f32], o: &[f32]| a.iter().zip(o).filter(|(x, y)| x != y).count();
        let n = changed(&b.clean_right, &p.clean_right);
        // At least one 8×8 rectangle in some channel, at most two 12×12 in all three.
        assert!(n > 0 && n <= 2 * 12 * 12 * 3, "{n}");
        assert!(changed(&b.fog_right, &p.fog_right) > 0);
    }

    #[test]
    fn a_crop_larger_than_the_images_is_an_error_naming_the_sample() {
        let mut s = sampler(1);
        s.augment.crop = [100, 48];
        let e = s.batch(0).unwrap_err().to_string();
        assert!(e.contains("does not fit sample"), "{e}");
    }
}
