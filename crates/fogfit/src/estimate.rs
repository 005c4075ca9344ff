//! One image's fog: β and the airlight A of `I = J·T + A·(1 − T)`, `T = exp(−β·z)`, from the
//! foggy image I and the distance z of each pixel, with or without the clean image J.
//!
//! - With J the model is exact: for a given β the airlight is linear least squares per channel,
//!   `A = Σ(I − J·T)(1 − T) / Σ(1 − T)²`, and β minimises the residual (a log-spaced grid, then
//!   golden section); pixels whose residual is far above the median are dropped once and the
//!   fit repeated.
//! - Without J, with sky (`z = ∞` on at least 0.1 % of the pixels): A from the sky, then β as
//!   minus the slope of `ln |I − A|` against z by robust (Huber-weighted) least squares;
//!   `ln |J − A|` goes into the intercept, which is exact when the scene's colours do not
//!   change with distance.
//! - Without J and without sky: A and β together from the quantile curves of the foggy values
//!   against distance (`envelope`), which need no opaque pixel.
//! - Without J, the 95 % intervals of β and A come from a bootstrap over 8×8 image tiles (the
//!   scene's structure, not single pixels, is what varies between scenes), so they carry the
//!   error of the colour-independence assumption as well as the noise; with J, from the
//!   curvature of the exact model's residual.

use crate::error::FitError;
use fogsynth::render::srgb_to_linear;

/// A foggy image and the distance of its pixels.
pub struct Observation<'a> {
    /// Image width in pixels.
    pub width: usize,
    /// Image height in pixels.
    pub height: usize,
    /// 1 or 3, interleaved.
    pub channels: usize,
    /// Values in [0, 1].
    pub foggy: &'a [f32],
    /// The same scene without fog, if recorded.
    pub clean: Option<&'a [f32]>,
    /// Distance along which the fog attenuates (metres): NaN unknown, +∞ sky.
    pub distance: &'a [f32],
}

/// How to fit: the colour space and how many pixels to use.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitOptions {
    /// Fit in linear light (sRGB decoded), for fog rendered that way.
    pub linear: bool,
    /// At most this many pixels, taken at a fixed stride over the valid ones.
    pub max_pixels: usize,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            linear: false,
            max_pixels: 1 << 16,
        }
    }
}

/// Which estimator gave a fit: with the clean image or from the foggy one alone.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// With the clean image: the model fitted exactly.
    WithClean,
    /// From the foggy image alone.
    FoggyOnly,
}

impl Method {
    /// The manifest's `method` column: `with-clean` or `foggy-only`.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Method::WithClean => "with-clean",
            Method::FoggyOnly => "foggy-only",
        }
    }
}

/// One image's fitted fog.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Fit {
    /// Extinction coefficient β, per metre.
    pub beta: f64,
    /// Standard error of β: from the fit's residuals with the clean image, the bootstrap's
    /// spread without it.
    pub beta_se: f64,
    /// 95 % interval of β.
    pub beta_interval: [f64; 2],
    /// Grey images repeat their one value.
    pub airlight: [f32; 3],
    /// 95 % interval of each channel's airlight.
    pub airlight_interval: [[f32; 2]; 3],
    /// Without the clean image: the share of bootstrap resamples that could not be fitted.
    pub resample_failures: f64,
    /// Pixels the fit used (after dropping outliers).
    pub pixels: usize,
    /// Root-mean-square residual of the fitted model (intensity, or ln-intensity without J).
    pub rms: f64,
    /// The estimator that gave this fit.
    pub method: Method,
}

impl Fit {
    /// Visibility in metres (the distance at which T = 5 %).
    pub fn visibility(&self) -> f64 {
        fogsynth::params::visibility_from_beta(self.beta)
    }

    /// Why this fit is too uncertain to draw fog from (`weak` in the manifest), if it is:
    /// a standard error above half of β, or none at all.
    /// a standard error above half of β, or none at all; an airlight whose interval is wider
    /// than 0.1 (the scene lacks the depth range or opaque pixels to pin it); a bootstrap that
    /// failed on more than a fifth of its resamples.
    pub fn weak(&self) -> Option<String> {
        let rel = self.beta_se / self.beta;
        if !rel.is_finite() {
            return Some("β's standard error is undetermined".into());
        }
        if rel > MAX_RELATIVE_SE {
            return Some(format!("β's standard error is {:.0} % of β", 100.0 * rel));
        }
        let [lo, hi] = self.beta_interval;
        let half = (hi - lo) / 2.0;
        // NaN bounds (no resample fitted) are as weak as a wide interval.
        if half.is_nan() || half > MAX_BETA_HALF_WIDTH * self.beta {
            return Some(format!(
                "β's 95 % interval is {lo:.4}…{hi:.4} per m, wider than ±{:.0} % of β",
                100.0 * MAX_BETA_HALF_WIDTH
            ));
        }
        if self.resample_failures > 0.2 {
            return Some(format!(
                "{:.0} % of the bootstrap resamples could not be fitted",
                100.0 * self.resample_failures
            ));
        }
        let names = ["red", "green", "blue"];
        for (k, [lo, hi]) in self.airlight_interval.iter().enumerate() {
            if (hi - lo).is_nan() || hi - lo > MAX_AIRLIGHT_WIDTH {
                return Some(format!(
                    "the {} airlight's 95 % interval is {lo:.3}…{hi:.3}: too few opaque pixels \
                     or too little depth range to pin it",
                    names[k]
                ));
            }
        }
        None
    }
}

/// The range of β searched, per metre (visibility 600 km to 0.6 m).
pub const BETA_RANGE: (f64, f64) = (1e-5, 5.0);
/// Points of the log-spaced β grid.
pub(crate) const GRID: usize = 32;
/// A fit whose β interval's half-width is above this fraction of β is `weak`.
const MAX_BETA_HALF_WIDTH: f64 = 0.25;
/// A fit whose airlight's 95 % interval is wider than this (in any channel) is `weak`.
const MAX_AIRLIGHT_WIDTH: f32 = 0.1;
/// Bootstrap resamples without the clean image, and the tiles a side they resample.
const RESAMPLES: usize = 100;
const TILES: usize = 8;
/// A fit whose β's standard error is above this fraction of β is `weak`.
const MAX_RELATIVE_SE: f64 = 0.5;
/// The least spread (2nd to 98th percentile, in [0, 1]) of the foggy image's values that can
/// tell β from the airlight: four 8-bit steps.
const MIN_CONTRAST: f64 = 4.0 / 255.0;
/// The least airlight (its brightest channel): fog of black light is no fog the model renders.
const MIN_AIRLIGHT: f32 = 0.02;
/// Without the clean image β is a slope against distance: the 90th percentile distance must
/// be at least this many times the 10th.
const MIN_DEPTH_RATIO: f64 = 1.5;

/// β at grid point `k` of [`BETA_RANGE`].
pub(crate) fn grid(k: usize) -> f64 {
    let (lo, hi) = (BETA_RANGE.0.ln(), BETA_RANGE.1.ln());
    (lo + (hi - lo) * k as f64 / (GRID - 1) as f64).exp()
}

fn percentile(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * p).round() as usize]
}

/// Refuses data that cannot determine the fog, whatever number a fit would return: an image
/// without contrast (all black, all white), no pixel at a finite distance (zero or negative
/// disparity everywhere is all sky), and without the clean image, no range of distances.
fn check_identifiable(s: &Samples, with_clean: bool) -> Result<(), FitError> {
    let spread = (0..s.c)
        .map(|k| {
            let mut v: Vec<f64> = s.i.iter().skip(k).step_by(s.c).copied().collect();
            percentile(&mut v, 0.98) - percentile(&mut v, 0.02)
        })
        .fold(0.0, f64::max);
    if spread < MIN_CONTRAST {
        return Err(FitError::Input(format!(
            "the foggy image holds too little contrast (its values span {spread:.4} of [0, 1], \
             at least {MIN_CONTRAST:.4} needed): β and the airlight cannot be told apart"
        )));
    }
    let mut finite: Vec<f64> = s.z.iter().copied().filter(|z| z.is_finite()).collect();
    if finite.len() < 16 {
        return Err(FitError::Input(format!(
            "{} pixels at a finite distance (disparity 0 or below is the sky), at least 16 are \
             needed: no depth range to measure β over",
            finite.len()
        )));
    }
    let (near, far) = (percentile(&mut finite, 0.1), percentile(&mut finite, 0.9));
    if !with_clean && far < MIN_DEPTH_RATIO * near {
        return Err(FitError::Input(format!(
            "the distances span only {near:.3}…{far:.3} m (10th to 90th percentile): too little \
             depth range to measure β without the clean image"
        )));
    }
    Ok(())
}

/// Refuses fitted values the data did not determine: β within the outermost step of the
/// searched grid (the minimum lies at or beyond its edge), and an airlight of about 0.
fn check_fit(f: &Fit) -> Result<(), FitError> {
    if !(f.beta >= grid(1) && f.beta <= grid(GRID - 2)) {
        return Err(FitError::Input(format!(
            "β {:.3e} per m is at the edge of the searched range [{:e}, {}]: the data do not \
             determine it (no fog to measure, or none of the scene seen through it)",
            f.beta, BETA_RANGE.0, BETA_RANGE.1
        )));
    }
    let brightest = f.airlight.iter().copied().fold(0.0, f32::max);
    if brightest.is_nan() || brightest < MIN_AIRLIGHT {
        return Err(FitError::Input(format!(
            "airlight {:?} is about 0: not fog the scattering model renders",
            f.airlight
        )));
    }
    Ok(())
}

/// Valid pixels: every `k`-th pixel with a known, positive distance (`k` so that at most
/// `max` remain), as (distance, foggy, clean) with `c` values each.
struct Samples {
    z: Vec<f64>,
    i: Vec<f64>,
    j: Vec<f64>,
    c: usize,
    /// The image tile (of TILES × TILES) each pixel lies in, for the bootstrap.
    tile: Vec<usize>,
}

fn samples(o: &Observation, opts: &FitOptions) -> Result<Samples, FitError> {
    let n = o.width * o.height;
    let c = o.channels;
    if !(c == 1 || c == 3) {
        return Err(FitError::Input(format!("{c} channels: 1 or 3")));
    }
    if o.foggy.len() != n * c || o.distance.len() != n || o.clean.is_some_and(|j| j.len() != n * c)
    {
        return Err(FitError::Input(
            "the image, the clean image and the distance map differ in size".into(),
        ));
    }
    let valid: Vec<usize> = (0..n)
        .filter(|&p| {
            let z = o.distance[p];
            !z.is_nan() && z > 0.0
        })
        .collect();
    let step = valid.len().div_ceil(opts.max_pixels.max(1)).max(1);
    let dec = |v: f32| {
        let v = v.clamp(0.0, 1.0);
        f64::from(if opts.linear { srgb_to_linear(v) } else { v })
    };
    let mut s = Samples {
        z: Vec::new(),
        i: Vec::new(),
        j: Vec::new(),
        c,
        tile: Vec::new(),
    };
    for &p in valid.iter().step_by(step) {
        s.z.push(f64::from(o.distance[p]));
        let (x, y) = (p % o.width, p / o.width);
        s.tile
            .push((y * TILES / o.height) * TILES + x * TILES / o.width);
        for k in 0..c {
            s.i.push(dec(o.foggy[p * c + k]));
            if let Some(j) = o.clean {
                s.j.push(dec(j[p * c + k]));
            }
        }
    }
    if s.z.len() < 16 {
        return Err(FitError::Input(format!(
            "{} pixels with a known distance; at least 16 are needed",
            s.z.len()
        )));
    }
    Ok(s)
}

fn encode(a: f64, linear: bool) -> f32 {
    let a = a.clamp(0.0, 1.0) as f32;
    if linear {
        fogsynth::render::linear_to_srgb(a)
    } else {
        a
    }
}

fn to_rgb(a: &[f64], linear: bool) -> [f32; 3] {
    match a {
        [g] => [encode(*g, linear); 3],
        [r, g, b] => [encode(*r, linear), encode(*g, linear), encode(*b, linear)],
        _ => [0.0; 3],
    }
}

/// Fits one image.
pub fn fit(o: &Observation, opts: &FitOptions) -> Result<Fit, FitError> {
    let s = samples(o, opts)?;
    check_identifiable(&s, o.clean.is_some())?;
    let f = if o.clean.is_some() {
        fit_with_clean(&s, opts)
    } else {
        fit_foggy_only(&s, opts)
    }?;
    check_fit(&f)?;
    Ok(f)
}

/// For a given β: the least-squares airlight per channel and the residual sum of squares,
/// over the pixels `keep` marks, in one pass: with `e = I − J·T` and `u = 1 − T`, the
/// airlight is `Σe·u / Σu²` and the residual `Σe² − (Σe·u)² / Σu²` per channel.
fn airlight_and_residual(s: &Samples, beta: f64, keep: &[bool]) -> (Vec<f64>, f64) {
    let c = s.c;
    let (mut eu, mut ee, mut uu) = ([0f64; 3], [0f64; 3], 0f64);
    for (p, &z) in s.z.iter().enumerate() {
        if !keep[p] {
            continue;
        }
        let t = (-beta * z).exp();
        let u = 1.0 - t;
        uu += u * u;
        for k in 0..c {
            let e = s.i[p * c + k] - s.j[p * c + k] * t;
            eu[k] += e * u;
            ee[k] += e * e;
        }
    }
    let a: Vec<f64> = (0..c)
        .map(|k| if uu > 0.0 { eu[k] / uu } else { 0.0 })
        .collect();
    let r = (0..c)
        .map(|k| {
            if uu > 0.0 {
                ee[k] - eu[k] * eu[k] / uu
            } else {
                ee[k]
            }
        })
        .sum::<f64>()
        .max(0.0);
    (a, r)
}

fn pixel_residual(s: &Samples, p: usize, t: f64, a: &[f64]) -> f64 {
    (0..s.c)
        .map(|k| {
            let e = s.i[p * s.c + k] - s.j[p * s.c + k] * t - a[k] * (1.0 - t);
            e * e
        })
        .sum()
}

/// β minimising the residual: the best of a log-spaced grid over [1e-5, 5] m⁻¹ (on every
/// 8th pixel), refined by golden section between its neighbours (on all of them); with
/// `near`, only a ±10 % bracket around it is searched.
fn best_beta(s: &Samples, keep: &[bool], near: Option<f64>) -> f64 {
    const N: usize = GRID;
    let at = |k: usize| grid(k).ln();
    let cost = |lb: f64| airlight_and_residual(s, lb.exp(), keep).1;
    let (a, b) = match near {
        Some(beta) => (beta.ln() - 0.1, beta.ln() + 0.1),
        None => {
            let coarse: Vec<bool> = keep
                .iter()
                .enumerate()
                .map(|(p, &k)| k && p % 8 == 0)
                .collect();
            let best = (0..N)
                .map(|k| (k, airlight_and_residual(s, at(k).exp(), &coarse).1))
                .min_by(|x, y| x.1.total_cmp(&y.1))
                .map_or(0, |b| b.0);
            (at(best.saturating_sub(1)), at((best + 1).min(N - 1)))
        }
    };
    // 30 steps shrink the bracket by 0.618³⁰ ≈ 5e-7.
    crate::envelope::golden(a, b, 30, cost).0.exp()
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn fit_with_clean(s: &Samples, opts: &FitOptions) -> Result<Fit, FitError> {
    let n = s.z.len();
    let mut keep = vec![true; n];
    let mut beta = best_beta(s, &keep, None);
    // One robust pass: pixels the model cannot explain (noise spikes, saturation, moving
    // objects between the clean and the foggy recording) are dropped and the fit repeated.
    let (a, _) = airlight_and_residual(s, beta, &keep);
    let res: Vec<f64> = (0..n)
        .map(|p| pixel_residual(s, p, (-beta * s.z[p]).exp(), &a))
        .collect();
    let cut = 9.0 * median(res.clone()).max(1e-12);
    for (k, r) in keep.iter_mut().zip(&res) {
        *k = *r <= cut;
    }
    if keep.iter().filter(|&&k| k).count() >= n / 2 {
        beta = best_beta(s, &keep, Some(beta));
    } else {
        keep.fill(true);
    }
    let (a, r) = airlight_and_residual(s, beta, &keep);
    let used = keep.iter().filter(|&&k| k).count();
    let dof = (used * s.c).saturating_sub(s.c + 1).max(1) as f64;
    // Standard error from the curvature of the residual at its minimum.
    let h = beta * 1e-3;
    let rr = |b: f64| airlight_and_residual(s, b, &keep).1;
    let curv = (rr(beta + h) - 2.0 * r + rr(beta - h)) / (h * h);
    let sigma2 = r / dof;
    let beta_se = if curv > 0.0 {
        (2.0 * sigma2 / curv).sqrt()
    } else {
        f64::INFINITY
    };
    // The airlight's standard error at the fitted β: linear least squares, σ² / Σ(1 − T)².
    let uu: f64 = (0..n)
        .filter(|&p| keep[p])
        .map(|p| (1.0 - (-beta * s.z[p]).exp()).powi(2))
        .sum();
    let a_se = (sigma2 / uu.max(1e-300)).sqrt();
    let lo: Vec<f64> = a.iter().map(|v| v - 1.96 * a_se).collect();
    let hi: Vec<f64> = a.iter().map(|v| v + 1.96 * a_se).collect();
    Ok(Fit {
        beta,
        beta_se,
        beta_interval: [beta - 1.96 * beta_se, beta + 1.96 * beta_se],
        airlight: to_rgb(&a, opts.linear),
        airlight_interval: intervals(&lo, &hi, opts.linear),
        resample_failures: 0.0,
        pixels: used,
        rms: (r / (used * s.c) as f64).sqrt(),
        method: Method::WithClean,
    })
}

/// Per channel `[lo, hi]` in the output's encoding (grey repeats its one channel).
fn intervals(lo: &[f64], hi: &[f64], linear: bool) -> [[f32; 2]; 3] {
    let (l, h) = (to_rgb(lo, linear), to_rgb(hi, linear));
    [[l[0], h[0]], [l[1], h[1]], [l[2], h[2]]]
}

/// One foggy-only estimate over the pixels `idx` (a multiset of sample indices): β, the
/// airlight per channel, the pixels used and the RMS residual.
struct Point {
    beta: f64,
    a: Vec<f64>,
    pixels: usize,
    rms: f64,
    /// Without sky: the fits on the dark and on the bright quantiles alone.
    halves: Vec<(f64, Vec<f64>)>,
}

/// Whether the sky (`z = ∞`) covers enough of the pixels to be the airlight: 0.1 % of them,
/// at least 16.
fn has_sky(s: &Samples) -> bool {
    let want = (s.z.len() / 1000).max(16);
    s.z.iter().filter(|z| z.is_infinite()).count() >= want
}

fn foggy_point(s: &Samples, idx: &[usize], sky: bool, halves: bool) -> Result<Point, FitError> {
    let c = s.c;
    if !sky {
        let b = crate::envelope::bins(&s.z, &s.i, c, idx).ok_or_else(|| {
            FitError::Input(format!(
                "{} pixels at a finite distance: too few for the distance bins the fit without \
                 sky or the clean image needs",
                idx.len()
            ))
        })?;
        let (beta, a, rms) = crate::envelope::fit_bins(&b, &crate::envelope::ALL);
        // The model error: what the dark and the bright quantiles say alone, and the nearer
        // and the farther half of the distances.
        // (For the full image only: the bootstrap's resamples need the point estimate alone.)
        let mut parts: Vec<(f64, Vec<f64>)> = Vec::new();
        if halves {
            for l in [&crate::envelope::DARK[..], &crate::envelope::BRIGHT[..]] {
                let (bh, ah, _) = crate::envelope::fit_bins(&b, l);
                parts.push((bh, ah));
            }
            for far in [false, true] {
                let (bh, ah, _) = crate::envelope::fit_bins(&b.half(far), &crate::envelope::ALL);
                parts.push((bh, ah));
            }
        }
        return Ok(Point {
            beta,
            a,
            pixels: idx.len(),
            rms,
            halves: parts,
        });
    }
    let a: Vec<f64> = (0..c)
        .map(|k| {
            median(
                idx.iter()
                    .filter(|&&p| s.z[p].is_infinite())
                    .map(|&p| s.i[p * c + k])
                    .collect(),
            )
        })
        .collect();
    // ln |I − A| against z, where the difference is above quantisation.
    let (mut zs, mut ys) = (Vec::new(), Vec::new());
    for &p in idx.iter().filter(|&&p| s.z[p].is_finite()) {
        let d = (0..c).map(|k| (s.i[p * c + k] - a[k]).abs()).sum::<f64>() / c as f64;
        if d > 1.0 / 255.0 {
            zs.push(s.z[p]);
            ys.push(d.ln());
        }
    }
    if zs.len() < 16 {
        return Err(FitError::Input(format!(
            "only {} pixels differ from the airlight; the image holds too little contrast to fit",
            zs.len()
        )));
    }
    let (slope, _, rms) = huber_line(&zs, &ys);
    let beta = -slope;
    if beta.is_nan() || beta <= 0.0 {
        return Err(FitError::Input(format!(
            "the contrast does not fall with distance (slope {slope:.3e} per m): no fog to fit"
        )));
    }
    Ok(Point {
        beta,
        a,
        pixels: zs.len(),
        rms,
        halves: Vec::new(),
    })
}

fn percentile_of(v: &mut [f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    percentile(v, p)
}

fn fit_foggy_only(s: &Samples, opts: &FitOptions) -> Result<Fit, FitError> {
    let (n, c) = (s.z.len(), s.c);
    let sky = has_sky(s);
    let all: Vec<usize> = (0..n).collect();
    let point = foggy_point(s, &all, sky, true)?;
    // Bootstrap over image tiles: resample the tiles with replacement, fit again. The seed is
    // fixed, so the same image gives the same interval on every run.
    let mut by_tile: Vec<Vec<usize>> = vec![Vec::new(); TILES * TILES];
    for (p, &t) in s.tile.iter().enumerate() {
        by_tile[t].push(p);
    }
    let tiles: Vec<&Vec<usize>> = by_tile.iter().filter(|t| !t.is_empty()).collect();
    let mut rng = stereo_io::seed::Rng::new(0x5EED_F0C5);
    let (mut betas, mut airs, mut failed) = (Vec::new(), vec![Vec::new(); c], 0usize);
    for _ in 0..RESAMPLES {
        let mut idx = Vec::with_capacity(n);
        for _ in 0..tiles.len() {
            idx.extend_from_slice(tiles[rng.below(tiles.len() as u64) as usize]);
        }
        // A resample without sky pixels cannot take the sky's airlight: it counts as failed.
        if sky && !idx.iter().any(|&p| s.z[p].is_infinite()) {
            failed += 1;
            continue;
        }
        match foggy_point(s, &idx, sky, false) {
            Ok(p) => {
                betas.push(p.beta);
                for (k, v) in p.a.iter().enumerate() {
                    airs[k].push(*v);
                }
            }
            Err(_) => failed += 1,
        }
    }
    let mean = betas.iter().sum::<f64>() / betas.len().max(1) as f64;
    let sd = (betas.iter().map(|b| (b - mean).powi(2)).sum::<f64>()
        / (betas.len().max(2) - 1) as f64)
        .sqrt();
    let mut beta_interval = [
        percentile_of(&mut betas.clone(), 0.025),
        percentile_of(&mut betas, 0.975),
    ];
    let mut lo: Vec<f64> = airs.iter_mut().map(|v| percentile_of(v, 0.025)).collect();
    let mut hi: Vec<f64> = airs.iter_mut().map(|v| percentile_of(v, 0.975)).collect();
    // The interval also spans what the dark and the bright quantiles say alone: the bootstrap
    // sees the noise of the scene's content, the halves' disagreement the model's error.
    for (b, a) in &point.halves {
        beta_interval = [beta_interval[0].min(*b), beta_interval[1].max(*b)];
        for k in 0..c {
            lo[k] = lo[k].min(a[k]);
            hi[k] = hi[k].max(a[k]);
        }
    }
    Ok(Fit {
        beta: point.beta,
        beta_se: if betas.len() >= 2 { sd } else { f64::INFINITY },
        beta_interval,
        airlight: to_rgb(&point.a, opts.linear),
        airlight_interval: intervals(&lo, &hi, opts.linear),
        resample_failures: failed as f64 / RESAMPLES as f64,
        pixels: point.pixels,
        rms: point.rms,
        method: Method::FoggyOnly,
    })
}

/// Huber-weighted least squares of y = a + b·x (iteratively reweighted, scale from the MAD):
/// (b, standard error of b, weighted RMS residual).
fn huber_line(x: &[f64], y: &[f64]) -> (f64, f64, f64) {
    let n = x.len();
    let mut w = vec![1f64; n];
    let (mut a, mut b) = (0f64, 0f64);
    for _ in 0..10 {
        let sw: f64 = w.iter().sum();
        let mx = x.iter().zip(&w).map(|(v, w)| v * w).sum::<f64>() / sw;
        let my = y.iter().zip(&w).map(|(v, w)| v * w).sum::<f64>() / sw;
        let sxx: f64 = x.iter().zip(&w).map(|(v, w)| w * (v - mx).powi(2)).sum();
        let sxy: f64 = (0..n).map(|i| w[i] * (x[i] - mx) * (y[i] - my)).sum();
        b = if sxx > 0.0 { sxy / sxx } else { 0.0 };
        a = my - b * mx;
        let r: Vec<f64> = (0..n).map(|i| y[i] - a - b * x[i]).collect();
        let mad = median(r.iter().map(|v| v.abs()).collect()) / 0.6745;
        let k = 1.345 * mad.max(1e-12);
        for (wi, ri) in w.iter_mut().zip(&r) {
            *wi = if ri.abs() <= k { 1.0 } else { k / ri.abs() };
        }
    }
    let sw: f64 = w.iter().sum();
    let mx = x.iter().zip(&w).map(|(v, w)| v * w).sum::<f64>() / sw;
    let sxx: f64 = x.iter().zip(&w).map(|(v, w)| w * (v - mx).powi(2)).sum();
    let ss: f64 = (0..n).map(|i| w[i] * (y[i] - a - b * x[i]).powi(2)).sum();
    let sigma2 = ss / (sw - 2.0).max(1.0);
    let se = if sxx > 0.0 {
        (sigma2 / sxx).sqrt()
    } else {
        f64::INFINITY
    };
    (b, se, (ss / sw).sqrt())
}
