//! Speed of fog synthesis: one pair split into decode, fog and encode, and folder throughput.

use crate::error::{BenchError, Result};
use crate::perf::{median, time};
use fogsynth::plan::{AirlightSource, BetaSource, FogPlan};
use fogsynth::synth::{DisparitySource, SynthJob, run_synth};
use fogsynth::{FogOptions, FogParams, PairInput, fog_pair};
use std::path::Path;
use stereo_io::image::{ImageFormat, encode_image};
use stereo_io::{Calibration, Dataset, Sample};

/// Median seconds per pair of each stage.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct StageTimes {
    pub(crate) decode: f64,
    pub(crate) fog: f64,
    pub(crate) encode: f64,
    pub(crate) total: f64,
}

/// Times `reps` full passes over one sample: read and decode both views and both disparities,
/// fog both views (β = 0.05, A = 0.9), encode both as PNG and write them to `scratch`.
/// Datasets without right-view GT are timed with the densified left and right maps `dense`
/// (what the first author's protocol fogs KITTI with).
pub fn time_pair(
    s: &Sample,
    dense: Option<(&Path, &Path)>,
    calib: &Calibration,
    scratch: &Path,
    reps: usize,
) -> Result<StageTimes> {
    let params = FogParams {
        beta: 0.05,
        airlight: [0.9; 3],
    };
    let opts = FogOptions::default();
    let (mut d, mut f, mut e) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..reps {
        let (td, r) = time(|| {
            let (l, r) = rayon::join(|| s.read_left(), || s.read_right());
            let (dl, dr) = match dense {
                Some((pl, pr)) => {
                    let (a, b) = rayon::join(
                        || stereo_io::read_disparity(pl, None),
                        || stereo_io::read_disparity(pr, None),
                    );
                    (a.map(Some), b.map(Some))
                }
                None => rayon::join(|| s.read_disp_left(None), || s.read_disp_right(None)),
            };
            Ok::<_, stereo_io::IoError>((l?, r?, dl?, dr?))
        });
        let (l, r, dl, dr) = r?;
        let dl = dl.ok_or_else(|| BenchError::NoGroundTruth {
            sample: s.id.clone(),
        })?;
        let (tf, fogged) = time(|| {
            fog_pair(
                &PairInput {
                    left: &l,
                    right: &r,
                    disp_left: &dl,
                    disp_right: dr.as_ref(),
                    calib,
                },
                &params,
                &opts,
                0,
            )
        });
        let fogged = fogged?;
        let (te, w) = time(|| {
            let (a, b) = rayon::join(
                || encode_image(&fogged.left, ImageFormat::Png),
                || encode_image(&fogged.right, ImageFormat::Png),
            );
            let (a, b) = (a?, b?);
            stereo_io::atomic::write_bytes_atomic(&scratch.join("l.png"), &a)
                .map_err(std::io::Error::other)?;
            stereo_io::atomic::write_bytes_atomic(&scratch.join("r.png"), &b)
                .map_err(std::io::Error::other)?;
            Ok::<_, std::io::Error>(())
        });
        w.map_err(BenchError::file(scratch))?;
        d.push(td);
        f.push(tf);
        e.push(te);
    }
    let total: Vec<f64> = (0..reps).map(|i| d[i] + f[i] + e[i]).collect();
    Ok(StageTimes {
        decode: median(&d),
        fog: median(&f),
        encode: median(&e),
        total: median(&total),
    })
}

/// Pairs per second of `synth` over `ds` with `threads` workers (fresh output each run; the
/// median of `reps` runs).
pub fn folder_throughput(ds: &Dataset, threads: usize, reps: usize) -> Result<f64> {
    let plan = FogPlan {
        beta: BetaSource::Range(0.02, 0.3),
        airlight: AirlightSource::Set(vec![0.8, 0.9, 1.0]),
        opts: FogOptions::default(),
        calib: None,
        seed: 1,
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|source| BenchError::Threads { threads, source })?;
    let mut rates = Vec::new();
    for _ in 0..reps {
        let out = tempfile::tempdir().map_err(BenchError::Scratch)?;
        let job = SynthJob {
            dataset: ds,
            out: out.path(),
            plan: &plan,
            shard: None,
            disparity: DisparitySource::GroundTruth,
            keep_going: false,
            params_list: None,
            write_transmission: false,
            overwrite: false,
        };
        let (t, r) = time(|| pool.install(|| run_synth(&job, &|_| {})));
        r?;
        rates.push(ds.samples.len() as f64 / t);
    }
    Ok(median(&rates))
}
