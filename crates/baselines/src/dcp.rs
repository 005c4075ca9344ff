//! Dark Channel Prior dehazing (He, Sun & Tang, CVPR 2009), refined with the guided filter
//! (He et al. 2010) instead of soft matting, as a pre-stage for any matcher (`dcp+sgm`).
//!
//! dark(x) = min over a 15×15 patch of min over channels; airlight A = the brightest input
//! pixel (channel sum) among the 0.1 % with the largest dark channel; t̃ = 1 − ω·dark(I/A),
//! ω = 0.95, refined by a guided filter on the grey image (r = 30, ε = 1e-3); J = (I − A)/max(t, t0) + A,
//! t0 = 0.1.

use matcher::{MatchError, Matcher, StereoInput};
use stereo_io::{DisparityMap, Image};

/// Knobs of the dark-channel-prior dehazer; the defaults are He et al.'s.
#[derive(Clone, Debug, PartialEq)]
pub struct DcpParams {
    /// Side in pixels of the square patch the dark channel takes its minimum over.
    pub patch: usize,
    /// ω: the fraction of haze removed, t̃ = 1 − ω·dark(I/A); below 1 keeps a little haze so
    /// distant objects still look distant.
    pub omega: f32,
    /// Lower bound t0 of the transmission in the recovery J = (I − A)/max(t, t0) + A.
    pub t0: f32,
    /// Fraction of the darkest-channel pixels the airlight is chosen among.
    pub top: f32,
    /// Radius in pixels of the guided filter that refines the transmission on the grey image.
    pub guided_radius: usize,
    /// Regularisation ε of the guided filter (intensities in 0…1).
    pub guided_eps: f32,
}

impl Default for DcpParams {
    fn default() -> Self {
        DcpParams {
            patch: 15,
            omega: 0.95,
            t0: 0.1,
            top: 0.001,
            guided_radius: 30,
            guided_eps: 1e-3,
        }
    }
}

/// A dehazed image with the estimates behind it.
pub struct Dehazed {
    /// The haze-free estimate J, same size and channels as the input, clamped to 0…1.
    pub image: Image,
    /// Airlight A per channel (RGB, 0…1; a grey input repeats its one value).
    pub airlight: [f32; 3],
    /// Refined transmission t per pixel, row-major w×h, in 0…1 (before the t0 floor).
    pub transmission: Vec<f32>,
}

fn channel_min(img: &Image, scale: [f32; 3]) -> Vec<f32> {
    img.data
        .chunks_exact(img.channels)
        .map(|p| {
            (0..img.channels)
                .map(|c| p[c] / scale[c].max(1e-6))
                .fold(f32::INFINITY, f32::min)
        })
        .collect()
}

/// Estimates the airlight of `img`.
pub fn airlight(img: &Image, p: &DcpParams) -> [f32; 3] {
    let (w, h) = (img.width, img.height);
    let dark = imgproc::min_filter(&channel_min(img, [1.0; 3]), w, h, p.patch / 2);
    let n = ((dark.len() as f32 * p.top).ceil() as usize).max(1);
    let mut idx: Vec<usize> = (0..dark.len()).collect();
    // The n pixels with the largest dark channel (ties: the lower index).
    idx.select_nth_unstable_by(n - 1, |&a, &b| dark[b].total_cmp(&dark[a]).then(a.cmp(&b)));
    let c = img.channels;
    let brightest = idx[..n]
        .iter()
        .copied()
        .max_by(|&a, &b| {
            let s = |i: usize| img.data[i * c..i * c + c].iter().sum::<f32>();
            s(a).total_cmp(&s(b)).then(b.cmp(&a))
        })
        .expect("n ≥ 1");
    let px = &img.data[brightest * c..brightest * c + c];
    if c == 1 {
        [px[0]; 3]
    } else {
        [px[0], px[1], px[2]]
    }
}

/// Dehazes `img` with airlight `a` (estimate it with [`airlight`]).
pub fn dehaze_with(img: &Image, a: [f32; 3], p: &DcpParams) -> Dehazed {
    let (w, h, c) = (img.width, img.height, img.channels);
    let dark = imgproc::min_filter(&channel_min(img, a), w, h, p.patch / 2);
    let raw: Vec<f32> = dark.iter().map(|d| 1.0 - p.omega * d).collect();
    let gray = img.to_gray();
    let t: Vec<f32> = imgproc::guided_filter_gray(&gray, &raw, w, h, p.guided_radius, p.guided_eps)
        .into_iter()
        .map(|v| v.clamp(0.0, 1.0))
        .collect();
    let mut out = img.clone();
    for (i, px) in out.data.chunks_exact_mut(c).enumerate() {
        let tt = t[i].max(p.t0);
        for (k, v) in px.iter_mut().enumerate() {
            let ak = if c == 1 { a[0] } else { a[k] };
            *v = ((*v - ak) / tt + ak).clamp(0.0, 1.0);
        }
    }
    Dehazed {
        image: out,
        airlight: a,
        transmission: t,
    }
}

/// Estimates the airlight and dehazes.
pub fn dehaze(img: &Image, p: &DcpParams) -> Dehazed {
    dehaze_with(img, airlight(img, p), p)
}

/// Output version of dark-channel dehazing (golden test: crates/models/tests/output_versions.rs);
/// bump it with the hash whenever the dehazed bytes change.
pub const DCP_OUTPUT: matcher::OutputVersion = matcher::OutputVersion {
    family: "dcp",
    version: 1,
    golden: "ff5fc173f7877f39e88be83197d3f1c510c03d924dcd4a27d8f4995edc9bdc08",
    file: file!(),
};

/// `dcp+MODEL`: dehazes both views with the left view's airlight, then runs `inner`.
pub struct Dehazer {
    /// DCP settings used for both views.
    pub params: DcpParams,
    /// The matcher run on the dehazed pair.
    pub inner: Box<dyn Matcher>,
}

impl Matcher for Dehazer {
    fn name(&self) -> String {
        format!("dcp+{}", self.inner.name())
    }

    fn files(&self) -> Vec<std::path::PathBuf> {
        self.inner.files()
    }

    fn output_versions(&self) -> Vec<matcher::OutputVersion> {
        let mut v = vec![DCP_OUTPUT];
        v.extend(self.inner.output_versions());
        v
    }

    fn cacheable(&self) -> bool {
        self.inner.cacheable()
    }

    fn needs_clean_pair(&self) -> bool {
        self.inner.needs_clean_pair()
    }

    fn predict(&self, input: &StereoInput) -> Result<DisparityMap, MatchError> {
        input.check_sizes()?;
        let a = airlight(input.left, &self.params);
        let l = dehaze_with(input.left, a, &self.params).image;
        let r = dehaze_with(input.right, a, &self.params).image;
        let mut inner = *input;
        inner.left = &l;
        inner.right = &r;
        self.inner.predict(&inner)
    }
}
