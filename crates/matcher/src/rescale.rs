//! Running a model at a fraction of the input's resolution (`scale=` on any model spec):
//! both views (and the clean pair) are resampled by `scale`, the model matches them, and its
//! disparity comes back at the input's size, divided by `scale` (a match `d` pixels away at
//! the model's resolution is `d / scale` pixels away at the input's).
//!
//! This is RAFT-Stereo's practice on Middlebury (it evaluates the half- or quarter-resolution
//! images): a network meets disparities beyond what it was trained on at full size, and the
//! rule in docs/cfdnet.md ("Inference beyond the trained range") says how to pick `scale`.
//! Images are shrunk with the antialiased bilinear filter; the disparity and transmission are
//! enlarged bilinearly (the smooth estimate of a network, not a label, so mixing neighbours is
//! what the upsampling should do).

use crate::{FogEstimate, MatchError, Matcher, OutputVersion, StereoInput};
use stereo_io::{DisparityMap, Image};

/// Output version of the resampling around a rescaled model (golden test:
/// crates/models/tests/output_versions.rs); bump it with the hash when its bytes change.
pub const RESCALE_OUTPUT: OutputVersion = OutputVersion {
    family: "rescale",
    version: 1,
    golden: "5715ba49c48d2bf753368050583230aa182930da456083f1f291acf6f0a0abc4",
    file: file!(),
};

/// A model run at `scale` times the input's resolution.
pub struct Rescaled {
    /// The spec with `scale=…`, the cache identity.
    pub label: String,
    /// Resolution factor in (0, 4].
    pub scale: f64,
    /// The model itself.
    pub inner: Box<dyn Matcher>,
}

/// The size `w × h` shrinks or grows to at `scale` (at least 8 pixels a side).
pub fn scaled_size(w: usize, h: usize, scale: f64) -> (usize, usize) {
    (
        ((w as f64 * scale).round() as usize).max(8),
        ((h as f64 * scale).round() as usize).max(8),
    )
}

fn resample(img: &Image, size: (usize, usize)) -> Image {
    Image::from_vec(
        size.0,
        size.1,
        img.channels,
        imgproc::resize_bilinear(
            &img.data,
            img.width,
            img.height,
            img.channels,
            size.0,
            size.1,
        ),
    )
}

/// A map at the model's resolution back at the input's, values times `gain`.
fn back(map: &DisparityMap, size: (usize, usize), gain: f32) -> DisparityMap {
    let mut v = imgproc::resize_bilinear(&map.data, map.width, map.height, 1, size.0, size.1);
    if gain != 1.0 {
        v.iter_mut().for_each(|x| *x *= gain);
    }
    DisparityMap::from_vec(size.0, size.1, v)
}

impl Rescaled {
    fn run<T>(
        &self,
        input: &StereoInput,
        f: impl FnOnce(&StereoInput) -> Result<T, MatchError>,
    ) -> Result<T, MatchError> {
        input.check_sizes()?;
        let size = scaled_size(input.left.width, input.left.height, self.scale);
        let (l, r) = (resample(input.left, size), resample(input.right, size));
        let clean = input
            .clean
            .map(|(a, b)| (resample(a, size), resample(b, size)));
        let mut small = StereoInput::new(&l, &r);
        small.id = input.id;
        small.clean = clean.as_ref().map(|(a, b)| (a, b));
        // The search range shrinks with the image.
        small.max_disp = input
            .max_disp
            .map(|d| ((d as f64 * self.scale).ceil() as usize).max(1));
        f(&small)
    }

    fn full(&self, input: &StereoInput) -> (usize, usize) {
        (input.left.width, input.left.height)
    }
}

impl Matcher for Rescaled {
    fn name(&self) -> String {
        self.label.clone()
    }

    fn files(&self) -> Vec<std::path::PathBuf> {
        self.inner.files()
    }

    fn output_versions(&self) -> Vec<OutputVersion> {
        let mut v = vec![RESCALE_OUTPUT];
        v.extend(self.inner.output_versions());
        v
    }

    fn cacheable(&self) -> bool {
        self.inner.cacheable()
    }

    fn needs_clean_pair(&self) -> bool {
        self.inner.needs_clean_pair()
    }

    fn estimates_fog(&self) -> bool {
        self.inner.estimates_fog()
    }

    fn predict(&self, input: &StereoInput) -> Result<DisparityMap, MatchError> {
        let d = self.run(input, |s| self.inner.predict(s))?;
        Ok(back(&d, self.full(input), (1.0 / self.scale) as f32))
    }

    fn predict_with_fog(
        &self,
        input: &StereoInput,
    ) -> Result<(DisparityMap, Option<FogEstimate>), MatchError> {
        let (d, fog) = self.run(input, |s| self.inner.predict_with_fog(s))?;
        let size = self.full(input);
        let fog = fog.map(|f| FogEstimate {
            transmission: f.transmission.map(|t| back(&t, size, 1.0)),
            airlight: f.airlight,
        });
        Ok((back(&d, size, (1.0 / self.scale) as f32), fog))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reports the same disparity everywhere.
    struct Constant(f32);

    impl Matcher for Constant {
        fn name(&self) -> String {
            "constant".into()
        }
        fn output_versions(&self) -> Vec<OutputVersion> {
            vec![]
        }
        fn predict(&self, input: &StereoInput) -> Result<DisparityMap, MatchError> {
            let (w, h) = (input.left.width, input.left.height);
            Ok(DisparityMap::from_vec(w, h, vec![self.0; w * h]))
        }
    }

    #[test]
    fn disparity_comes_back_at_full_size_divided_by_the_scale() {
        let m = Rescaled {
            label: "constant,scale=0.5".into(),
            scale: 0.5,
            inner: Box::new(Constant(6.0)),
        };
        let img = Image::from_vec(40, 24, 3, vec![0.5; 40 * 24 * 3]);
        let d = m.predict(&StereoInput::new(&img, &img)).unwrap();
        assert_eq!((d.width, d.height), (40, 24));
        // 6 px at half resolution is 12 px at full resolution.
        assert!(d.data.iter().all(|&v| (v - 12.0).abs() < 1e-5));
    }

    #[test]
    fn a_shifted_pattern_is_found_at_its_full_resolution_disparity() {
        // The inner model measures the shift of a bright column between the views.
        struct Column;
        impl Matcher for Column {
            fn name(&self) -> String {
                "column".into()
            }
            fn output_versions(&self) -> Vec<OutputVersion> {
                vec![]
            }
            fn predict(&self, input: &StereoInput) -> Result<DisparityMap, MatchError> {
                let centroid = |img: &Image| {
                    let (mut s, mut n) = (0.0f64, 0.0f64);
                    for x in 0..img.width {
                        let v = f64::from(img.at(x, 0, 0));
                        s += v * x as f64;
                        n += v;
                    }
                    s / n
                };
                let d = (centroid(input.left) - centroid(input.right)) as f32;
                let (w, h) = (input.left.width, input.left.height);
                Ok(DisparityMap::from_vec(w, h, vec![d; w * h]))
            }
        }
        let bar = |x0: usize| {
            let mut v = vec![0.0f32; 64 * 8];
            for y in 0..8 {
                for x in x0..x0 + 4 {
                    v[y * 64 + x] = 1.0;
                }
            }
            Image::from_vec(64, 8, 1, v)
        };
        let (l, r) = (bar(40), bar(20));
        let m = Rescaled {
            label: "column,scale=0.5".into(),
            scale: 0.5,
            inner: Box::new(Column),
        };
        let d = m.predict(&StereoInput::new(&l, &r)).unwrap();
        assert!((d.data[0] - 20.0).abs() < 0.05, "{}", d.data[0]);
    }
}
