//! Pseudo-dense disparity for datasets with sparse ground truth (KITTI's LiDAR), so they can be
//! fogged everywhere: the paper fogs KITTI with a network's dense prediction.
//!
//! Methods: the KITTI devkit's background interpolation; an edge-aware fill that spreads the
//! sparse values along similar colours of the left image; or any stereo model through the
//! [`matcher::Matcher`] interface (optionally keeping the sparse GT where it exists). The right
//! view comes from forward-warping the dense left map (classical fills) or from the model run on
//! the mirrored, swapped pair.

use crate::error::{FogError, Result};
use crate::warp::warp_left_to_right;
use matcher::{Matcher, StereoInput, predict_right};
use rayon::prelude::*;
use std::path::Path;
use stereo_io::provenance::{self, Ledger, Status};
use stereo_io::{Dataset, DisparityMap, Image, Sample};

/// How sparse disparity becomes dense.
pub enum DensifyMethod<'a> {
    /// The KITTI devkit's `interpolateBackground`.
    Background,
    /// Joint-bilateral spreading guided by the left image, then background interpolation.
    EdgeAware,
    /// A stereo model's prediction.
    Model(&'a dyn Matcher),
}

impl DensifyMethod<'_> {
    /// Label for messages: `background`, `edge-aware` or the model's name; not a full identity
    /// (no weights hash).
    pub fn name(&self) -> String {
        match self {
            DensifyMethod::Background => "background".into(),
            DensifyMethod::EdgeAware => "edge-aware".into(),
            DensifyMethod::Model(m) => m.name(),
        }
    }
}

/// KITTI devkit background interpolation of a sparse map. The devkit leaves rows without any
/// sample that lie between sampled rows invalid (its column pass only extrapolates the ends);
/// for fogging those take their nearest filled neighbour.
pub fn background_fill(d: &DisparityMap) -> DisparityMap {
    let mut out = d.clone();
    imgproc::kitti_interpolate_background(&mut out.data, d.width, d.height);
    let valid: Vec<bool> = out.data.iter().map(|v| v.is_finite()).collect();
    imgproc::nearest_fill(&mut out.data, d.width, d.height, &valid);
    out
}

/// Spreads sparse values to invalid pixels with weights exp(−Δc²/2σc²)·exp(−Δx²/2σs²) over
/// windows of growing radius (4, 8, 16, 32 px; colour σc = 0.1, spatial σs = radius/2), using
/// only original samples. What no window reaches is filled along rows as the devkit does and
/// downwards along columns; above the topmost sample of a column (beyond the LiDAR's field of
/// view, mostly sky) nothing is known and the pixel stays invalid, for `--sky` to decide.
pub fn edge_aware_fill(d: &DisparityMap, guide: &Image) -> DisparityMap {
    let (w, h) = (d.width, d.height);
    let gray = guide.to_gray();
    let sparse = &d.data;
    let mut out = d.data.clone();
    let sigma_c2 = 2.0 * 0.1f32 * 0.1;
    for radius in [4usize, 8, 16, 32] {
        let step = (radius / 4).max(1);
        let sigma_s2 = 2.0 * (radius as f32 / 2.0).powi(2);
        let prev = out.clone();
        out.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
            for x in 0..w {
                if prev[y * w + x].is_finite() {
                    continue;
                }
                let c = gray[y * w + x];
                let (mut sw, mut sd) = (0f32, 0f32);
                let (y0, y1) = (y.saturating_sub(radius), (y + radius + 1).min(h));
                let (x0, x1) = (x.saturating_sub(radius), (x + radius + 1).min(w));
                for yy in (y0..y1).step_by(step) {
                    for xx in (x0..x1).step_by(step) {
                        let v = sparse[yy * w + xx];
                        if !v.is_finite() {
                            continue;
                        }
                        let dc = gray[yy * w + xx] - c;
                        let ds = ((yy as f32 - y as f32).powi(2) + (xx as f32 - x as f32).powi(2))
                            / sigma_s2;
                        let wt = (-(dc * dc) / sigma_c2 - ds).exp();
                        sw += wt;
                        sd += wt * v;
                    }
                }
                if sw > 1e-3 {
                    row[x] = sd / sw;
                }
            }
        });
    }
    let mut top: Vec<usize> = (0..w)
        .map(|x| (0..h).find(|&y| sparse[y * w + x].is_finite()).unwrap_or(h))
        .collect();
    // Columns the LiDAR never hits (image borders) take the coverage of the nearest column.
    let mut tops: Vec<f32> = top
        .iter()
        .map(|&t| if t < h { t as f32 } else { f32::NAN })
        .collect();
    nearest_1d(&mut tops);
    for (t, v) in top.iter_mut().zip(&tops) {
        *t = if v.is_finite() { *v as usize } else { h };
    }
    out.par_chunks_mut(w).for_each(imgproc::fill_row_background);
    for x in 0..w {
        for y in 0..h {
            if y < top[x] {
                out[y * w + x] = f32::NAN;
            } else if !out[y * w + x].is_finite() && y > 0 {
                out[y * w + x] = out[(y - 1) * w + x];
            }
        }
    }
    DisparityMap::from_vec(w, h, out)
}

/// Replaces NaN entries by the nearest finite one along the slice (ties: the left one).
fn nearest_1d(v: &mut [f32]) {
    let n = v.len();
    let src = v.to_vec();
    for i in 0..n {
        if src[i].is_finite() {
            continue;
        }
        let left = (0..i).rev().find(|&j| src[j].is_finite());
        let right = (i + 1..n).find(|&j| src[j].is_finite());
        v[i] = match (left, right) {
            (Some(l), Some(r)) => src[if i - l <= r - i { l } else { r }],
            (Some(l), None) => src[l],
            (None, Some(r)) => src[r],
            (None, None) => f32::NAN,
        };
    }
}

/// Dense left and right disparity of one sample.
pub fn densify_sample(
    s: &Sample,
    method: &DensifyMethod,
    keep_gt: bool,
) -> Result<(DisparityMap, DisparityMap)> {
    let (left, right) = s.read_pair()?;
    let size = (left.width, left.height);
    let sparse = s.read_disp_left(Some(size))?;
    let need_gt = || {
        sparse.clone().ok_or_else(|| FogError::Sample {
            sample: s.id.clone(),
            reason: "has no ground truth to densify (use --model NAME)".into(),
        })
    };
    let (mut dl, dr) = match method {
        DensifyMethod::Background => {
            let d = background_fill(&need_gt()?);
            let r = warp_left_to_right(&d);
            (d, r)
        }
        DensifyMethod::EdgeAware => {
            let d = edge_aware_fill(&need_gt()?, &left);
            let r = warp_left_to_right(&d);
            (d, r)
        }
        DensifyMethod::Model(m) => {
            let mut input = StereoInput::new(&left, &right);
            input.id = Some(&s.id);
            let l = m.predict(&input)?;
            let r = predict_right(*m, &input)?;
            (l, r)
        }
    };
    if keep_gt && let Some(gt) = &sparse {
        for (o, g) in dl.data.iter_mut().zip(&gt.data) {
            if g.is_finite() {
                *o = *g;
            }
        }
    }
    Ok((dl, dr))
}

/// What [`densify_dataset`] did, in samples.
#[derive(Debug, Default)]
pub struct DensifyReport {
    /// Samples densified and both maps written.
    pub written: usize,
    /// Samples whose two maps already matched their provenance record.
    pub skipped: usize,
}

/// Densifies every sample, writing `OUT/<left image path>.pfm` and `OUT/<right image path>.pfm`
/// (the dataset's layout mirrored). `identity` names the method completely (for a model: its
/// weights' hashes too); with the hashes of each sample's images and GT it is recorded in
/// `OUT/provenance.csv`, and a sample is skipped only when both files match their record. Maps
/// of another method in OUT are an error, not overwritten; a densified map without a single
/// valid pixel is an error.
pub fn densify_dataset(
    ds: &Dataset,
    out: &Path,
    method: &DensifyMethod,
    identity: &str,
    keep_gt: bool,
    progress: &(dyn Fn() + Sync),
) -> Result<DensifyReport> {
    if stereo_io::atomic::is_within(out, &ds.root) {
        return Err(FogError::InvalidParameter(format!(
            "output folder {} is inside the dataset root {}; choose another --out",
            out.display(),
            ds.root.display()
        )));
    }
    let producer = format!("densify {identity} keep_gt={keep_gt}");
    let ledger = Ledger::open(out)?;
    let results: Vec<Result<bool>> = ds
        .samples
        .par_iter()
        .map(|s| {
            let r = densify_one(ds, out, s, method, keep_gt, &producer, &ledger);
            progress();
            r
        })
        .collect();
    ledger.finish()?;
    let mut rep = DensifyReport::default();
    for r in results {
        if r? {
            rep.written += 1;
        } else {
            rep.skipped += 1;
        }
    }
    Ok(rep)
}

/// One sample: skipped (false) when both maps are fresh, else densified and written (true).
fn densify_one(
    ds: &Dataset,
    out: &Path,
    s: &Sample,
    method: &DensifyMethod,
    keep_gt: bool,
    producer: &str,
    ledger: &Ledger,
) -> Result<bool> {
    let paths = [
        crate::synth::dense_path(out, ds, &s.left),
        crate::synth::dense_path(out, ds, &s.right),
    ];
    let rels: Vec<String> = paths
        .iter()
        .map(|p| {
            let r = p.strip_prefix(out).unwrap_or(p);
            r.components()
                .map(|c| c.as_os_str().to_string_lossy().into_owned())
                .collect::<Vec<_>>()
                .join("/")
        })
        .collect();
    let mut files: Vec<&Path> = vec![&s.left, &s.right];
    files.extend(s.disp_left.as_deref());
    if s.disp_left.is_none() {
        files.extend(s.depth_gt.as_ref().map(|d| d.path.as_path()));
    }
    // The code's output versions count as inputs: maps of an older densifier are stale, so an
    // upgrade recomputes them rather than erring on another producer.
    let versions = match method {
        DensifyMethod::Model(m) => m.output_versions(),
        DensifyMethod::Background | DensifyMethod::EdgeAware => vec![crate::DENSIFY_OUTPUT],
    };
    let inputs = provenance::hash_files(&files, &matcher::output_tag(&versions))?;
    let mut fresh = true;
    for (p, rel) in paths.iter().zip(&rels) {
        match ledger.status(rel, p, producer, &inputs) {
            Status::Fresh => {}
            Status::Foreign(by) => {
                return Err(FogError::Sample {
                    sample: s.id.clone(),
                    reason: format!(
                        "{} is already there, made by {by}, not by {producer}; choose another --out",
                        p.display()
                    ),
                });
            }
            Status::Missing | Status::Stale => fresh = false,
        }
    }
    if fresh {
        return Ok(false);
    }
    let (l, r) = densify_sample(s, method, keep_gt)?;
    if !l.data.iter().any(|v| v.is_finite()) {
        return Err(FogError::Sample {
            sample: s.id.clone(),
            reason: format!("{} left no valid pixel; nothing to fog with", method.name()),
        });
    }
    for ((p, rel), map) in paths.iter().zip(&rels).zip([&l, &r]) {
        let bytes = stereo_io::write_disparity_bytes(p, map, stereo_io::DispFormat::Pfm)?;
        ledger.record(rel, producer, &inputs, &stereo_io::hash::sha256_hex(&bytes))?;
    }
    Ok(true)
}
