//! Fogging whole datasets: every sample of a layout, the same layout written under OUT, a
//! manifest with parameters and hashes, resume, shards, and parallelism across samples.

use crate::error::{FogError, Result};
use crate::manifest::{self, Row};
use crate::pair::{PairInput, RightDisparity, fog_pair};
use crate::params::{FogParams, visibility_from_beta};
use crate::params_list::ParamsList;
use crate::plan::{BetaSource, FogPlan};
use rayon::prelude::*;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use stereo_io::hash::sha256_hex;
use stereo_io::image::{ImageFormat, encode_image};
use stereo_io::{Calibration, Dataset, DisparityMap, Sample, Shard, read_disparity};

/// Which disparity the depth comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum DisparitySource {
    /// The dataset's ground truth (left, and right where the dataset has it).
    GroundTruth,
    /// `densify` output: `DIR/<left image path>.pfm` and `DIR/<right image path>.pfm`.
    Dense(PathBuf),
}

/// A dataset fogging run.
pub struct SynthJob<'a> {
    /// The dataset to fog; `out` must lie outside its root.
    pub dataset: &'a Dataset,
    /// Where the fogged images (the dataset's layout), manifest and journals go.
    pub out: &'a Path,
    /// Each sample's fog; for samples `params_list` names, only its options and noise salt.
    pub plan: &'a FogPlan,
    /// Process only the samples of this shard (by their index in id order).
    pub shard: Option<Shard>,
    /// Where each sample's depth comes from.
    pub disparity: DisparitySource,
    /// Go on past failed samples (listed in the report) instead of stopping at the first.
    pub keep_going: bool,
    /// The first author's per-image β, airlight, f and B; samples it does not name are left out.
    pub params_list: Option<&'a ParamsList>,
    /// Also write each view's transmission ([`transmission_path`]).
    pub write_transmission: bool,
    /// Replace files under `out` that no manifest row records (another dataset's images, files
    /// put there by hand); without it such a file stops the run before anything is written.
    pub overwrite: bool,
}

/// Where `synth --write-transmission` puts the transmission of sample `id`'s left or right
/// view: `OUT/transmission/{left,right}/<id>.pfm` (float32, the view's size), by id as
/// `predict --aux` writes the estimates.
pub fn transmission_path(out: &Path, id: &str, left: bool) -> PathBuf {
    let side = if left { "left" } else { "right" };
    out.join("transmission")
        .join(side)
        .join(format!("{id}.pfm"))
}

/// What [`run_synth`] did, in samples.
#[derive(Debug, Default)]
pub struct SynthReport {
    /// Samples fogged and written by this run.
    pub fogged: usize,
    /// Samples whose recorded row (manifest or journal) still matched their settings, inputs
    /// and output files (kept, not rewritten).
    pub skipped: usize,
    /// Samples left out because the parameter list does not name them.
    pub unlisted: usize,
    /// (sample id, error message) of each sample that failed; only with `keep_going`, since
    /// otherwise the run returns the first error instead.
    pub failed: Vec<(String, String)>,
    /// Path of the manifest written under OUT.
    pub manifest: PathBuf,
}

/// The path of a dense disparity written by `densify` for image `image` of `ds`.
pub fn dense_path(dir: &Path, ds: &Dataset, image: &Path) -> PathBuf {
    dir.join(ds.relative(image)).with_extension("pfm")
}

pub(crate) fn rel_string(p: &Path) -> String {
    p.components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join("/")
}

fn fmt_f(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        "inf".into()
    }
}

struct Planned {
    params: FogParams,
    salt: u64,
    /// None for ImageNet-C fog, which needs no camera.
    calib: Option<Calibration>,
    out_left: PathBuf,
    out_right: PathBuf,
}

fn sample_err(s: &Sample, e: impl std::fmt::Display) -> FogError {
    FogError::Sample {
        sample: s.id.clone(),
        reason: e.to_string(),
    }
}

impl SynthJob<'_> {
    fn calibration(&self, s: &Sample, list: Option<(f64, f64)>) -> Result<Calibration> {
        let fixed = list.or(self.plan.calib);
        match fixed {
            Some((f, b)) => {
                let mut c = s
                    .calibration()
                    .unwrap_or_else(|_| Calibration::new(f, b, 0.0, "fixed"));
                c.focal = f;
                c.baseline = b;
                c.source = format!("fixed f={f}, B={b}");
                c.validate()?;
                Ok(c)
            }
            None => s.calibration().map_err(|e| sample_err(s, e)),
        }
    }

    /// The ImageNet-C severity, when the plan is that fog.
    fn imagenet_c(&self) -> Option<u32> {
        match self.plan.beta {
            BetaSource::ImagenetC(sev) if self.params_list.is_none() => Some(sev),
            _ => None,
        }
    }

    /// β of a scene-normalised plan for sample `s`: from its ground-truth depth (not a densified
    /// map: the level is defined over the valid GT pixels), else from the fog's depth source.
    fn median_beta(&self, s: &Sample, t: f64, calib: &Calibration) -> Result<f64> {
        let disp = match s.read_disp_left(None)? {
            Some(d) => d,
            None => match &self.disparity {
                DisparitySource::Dense(dir) => {
                    read_disparity(&dense_path(dir, self.dataset, &s.left), None)?
                }
                DisparitySource::GroundTruth => {
                    return Err(sample_err(s, "has no left disparity for its median depth"));
                }
            },
        };
        crate::plan::beta_for_median_transmission(t, &disp, calib).map_err(|e| sample_err(s, e))
    }

    fn plan_sample(&self, s: &Sample) -> Result<Option<Planned>> {
        let (params, salt, list_calib) = match self.params_list {
            Some(list) => match list.lookup(&s.left) {
                None => return Ok(None),
                Some(e) => {
                    let d = self.plan.draw(&s.id);
                    (
                        FogParams {
                            beta: e.beta,
                            airlight: [e.airlight; 3],
                        },
                        d.salt,
                        Some((e.focal, e.baseline)),
                    )
                }
            },
            None => {
                let d = self.plan.draw(&s.id);
                (d.params, d.salt, None)
            }
        };
        let out = |params, calib| Planned {
            params,
            salt,
            calib,
            out_left: self.out.join(self.dataset.relative(&s.left)),
            out_right: self.out.join(self.dataset.relative(&s.right)),
        };
        if self.imagenet_c().is_some() {
            return Ok(Some(out(params, None)));
        }
        let mut params = params;
        let calib = self.calibration(s, list_calib)?;
        if let (BetaSource::MedianTransmission(t), None) = (&self.plan.beta, self.params_list) {
            params.beta = self.median_beta(s, *t, &calib)?;
        }
        params.validate().map_err(|e| sample_err(s, e))?;
        Ok(Some(Planned {
            params,
            salt,
            calib: Some(calib),
            out_left: self.out.join(self.dataset.relative(&s.left)),
            out_right: self.out.join(self.dataset.relative(&s.right)),
        }))
    }

    /// The files a sample's fog is made from: both images and the disparities its depth comes
    /// from (what exists of them).
    fn input_files(&self, s: &Sample) -> Vec<PathBuf> {
        let mut files = vec![s.left.clone(), s.right.clone()];
        if self.imagenet_c().is_some() {
            return files;
        }
        if matches!(self.plan.beta, BetaSource::MedianTransmission(_))
            && matches!(self.disparity, DisparitySource::Dense(_))
        {
            files.extend(s.disp_left.iter().cloned());
        }
        match &self.disparity {
            DisparitySource::GroundTruth => {
                files.extend(s.disp_left.iter().cloned());
                files.extend(s.disp_right.iter().cloned());
                if s.disp_left.is_none() {
                    files.extend(s.depth_gt.iter().map(|d| d.path.clone()));
                }
            }
            DisparitySource::Dense(dir) => {
                files.push(dense_path(dir, self.dataset, &s.left));
                let r = dense_path(dir, self.dataset, &s.right);
                if r.is_file() {
                    files.push(r);
                }
            }
        }
        files
    }

    /// SHA-256 over the content of the sample's input files and its calibration, so that a
    /// changed image or ground truth makes the stored fog stale even when every parameter is
    /// the same.
    fn input_hash(&self, s: &Sample, p: &Planned) -> Result<String> {
        let files = self.input_files(s);
        let refs: Vec<&Path> = files.iter().map(PathBuf::as_path).collect();
        Ok(stereo_io::provenance::hash_files(
            &refs,
            &format!("{:?}", p.calib),
        )?)
    }

    fn row(
        &self,
        s: &Sample,
        p: &Planned,
        right: RightDisparity,
        sha: (&str, &str),
        inputs: &str,
    ) -> Row {
        let a = p.params.airlight;
        let (focal, baseline) = p.calib.as_ref().map_or_else(
            || ("-".to_string(), "-".to_string()),
            |c| (fmt_f(c.focal), fmt_f(c.baseline)),
        );
        // ImageNet-C fog has no β: its row says so, and records the severity and numpy seed.
        let (beta, visibility, options) = match self.imagenet_c() {
            Some(sev) => (
                "-".to_string(),
                "-".to_string(),
                format!("imagenet-c severity={sev} numpy_seed={}", p.salt >> 32),
            ),
            None => (
                fmt_f(p.params.beta),
                fmt_f((visibility_from_beta(p.params.beta) * 1000.0).round() / 1000.0),
                self.plan.opts.describe(),
            ),
        };
        Row {
            sample_id: s.id.clone(),
            out_left: rel_string(self.dataset.relative(&s.left)),
            out_right: rel_string(self.dataset.relative(&s.right)),
            beta,
            visibility_m: visibility,
            airlight_r: format!("{}", a[0]),
            airlight_g: format!("{}", a[1]),
            airlight_b: format!("{}", a[2]),
            sky: self.plan.opts.sky.to_string(),
            seed: self.plan.seed.to_string(),
            options,
            right_disparity: match right {
                RightDisparity::Given => "given".into(),
                RightDisparity::Warped => "warped".into(),
            },
            focal,
            baseline,
            sha256_left: sha.0.to_string(),
            sha256_right: sha.1.to_string(),
            sha256_inputs: inputs.to_string(),
            output_version: self.output_version(),
        }
    }

    /// The output version tag of the fog this job renders.
    fn output_version(&self) -> String {
        match self.imagenet_c() {
            Some(_) => crate::IMAGENET_C_OUTPUT.tag(),
            None => crate::FOG_OUTPUT.tag(),
        }
    }

    fn disparities(
        &self,
        s: &Sample,
        size: (usize, usize),
    ) -> Result<(DisparityMap, Option<DisparityMap>)> {
        match &self.disparity {
            DisparitySource::GroundTruth => {
                let l = s.read_disp_left(Some(size))?.ok_or_else(|| {
                    sample_err(
                        s,
                        "has no left disparity (densify it and pass --disparity dense:DIR)",
                    )
                })?;
                Ok((l, s.read_disp_right(Some(size))?))
            }
            DisparitySource::Dense(dir) => {
                let pl = dense_path(dir, self.dataset, &s.left);
                let l = read_disparity(&pl, None)?;
                l.ensure_any_valid(&pl)?;
                stereo_io::layout::check_same_size(
                    &s.id,
                    "image",
                    size,
                    &pl.display().to_string(),
                    (l.width, l.height),
                )?;
                let pr = dense_path(dir, self.dataset, &s.right);
                let r = if pr.is_file() {
                    Some(read_disparity(&pr, None)?)
                } else {
                    None
                };
                Ok((l, r))
            }
        }
    }

    /// Fogs one sample and writes its two images; returns its manifest row. The row is passed
    /// to `record` (the journal) before the images are written: a run that dies or fails
    /// between the two has recorded them, with hashes they do not match yet, so the rerun
    /// refogs them instead of refusing files it finds unrecorded.
    fn process(
        &self,
        s: &Sample,
        p: &Planned,
        inputs: &str,
        record: &dyn Fn(&Row) -> Result<()>,
    ) -> Result<Row> {
        let (left, right) = s.read_pair()?;
        // Only ImageNet-C fog is planned without a camera: it reads no depth.
        let fogged = match &p.calib {
            None => self
                .plan
                .fog(
                    &s.id,
                    &left,
                    &right,
                    &DisparityMap::new_invalid(0, 0),
                    None,
                    None,
                )
                .map_err(|e| sample_err(s, e))?,
            Some(calib) => {
                let (dl, dr) = self.disparities(s, (left.width, left.height))?;
                fog_pair(
                    &PairInput {
                        left: &left,
                        right: &right,
                        disp_left: &dl,
                        disp_right: dr.as_ref(),
                        calib,
                    },
                    &p.params,
                    &self.plan.opts,
                    p.salt,
                )
                .map_err(|e| sample_err(s, e))?
            }
        };
        // Transmission of earlier fog goes before the new images land, so that none can
        // outlive the images it belongs to.
        let t_paths = [true, false].map(|left| transmission_path(self.out, &s.id, left));
        for t in &t_paths {
            if t.is_file() {
                std::fs::remove_file(t).map_err(|e| stereo_io::IoError::Write {
                    path: t.clone(),
                    source: e,
                })?;
            }
        }
        let encode = |img: &stereo_io::Image, path: &Path, input: &Path| -> Result<Vec<u8>> {
            stereo_io::ensure_not_input(path, &[input])?;
            let fmt = ImageFormat::from_path(path)?;
            encode_image(img, fmt).map_err(|e| sample_err(s, e))
        };
        let (bl, br) = rayon::join(
            || encode(&fogged.left, &p.out_left, &s.left),
            || encode(&fogged.right, &p.out_right, &s.right),
        );
        let (bl, br) = (bl?, br?);
        let sha = [sha256_hex(&bl), sha256_hex(&br)];
        let row = self.row(s, p, fogged.right_source, (&sha[0], &sha[1]), inputs);
        // The record, then the files, as one under a termination signal.
        stereo_io::atomic::uninterrupted(|| -> Result<()> {
            record(&row)?;
            // Both views land together or neither does: a view that cannot be written (a
            // read-only folder) never leaves the other carrying a new β beside an old one.
            stereo_io::atomic::write_set_atomic(&[(&p.out_left, &bl), (&p.out_right, &br)])?;
            // ImageNet-C fog has no transmission to write.
            if self.write_transmission && self.imagenet_c().is_none() {
                let (w, h) = (fogged.left.width, fogged.left.height);
                for (path, t) in t_paths.iter().zip([fogged.t_left, fogged.t_right]) {
                    let map = stereo_io::DisparityMap::from_vec(w, h, t);
                    stereo_io::write_disparity(path, &map, Some(stereo_io::DispFormat::Pfm))?;
                }
            }
            Ok(())
        })?;
        Ok(row)
    }

    /// Whether `old` already describes outputs equal to what `p` would write.
    fn up_to_date(&self, s: &Sample, p: &Planned, inputs: &str, old: &Row) -> bool {
        let expect_given = self.row(s, p, RightDisparity::Given, ("", ""), inputs);
        let expect_warped = self.row(s, p, RightDisparity::Warped, ("", ""), inputs);
        if old.settings() != expect_given.settings() && old.settings() != expect_warped.settings() {
            return false;
        }
        if old.sha256_inputs != inputs || old.output_version != self.output_version() {
            return false;
        }
        let matches =
            |path: &Path, sha: &str| std::fs::read(path).is_ok_and(|b| sha256_hex(&b) == sha);
        let transmission = !self.write_transmission
            || self.imagenet_c().is_some()
            || [true, false]
                .iter()
                .all(|&l| transmission_path(self.out, &s.id, l).is_file());
        transmission
            && matches(&p.out_left, &old.sha256_left)
            && matches(&p.out_right, &old.sha256_right)
    }
}

/// Runs a fogging job. `progress` is called once per sample with its id.
pub fn run_synth(job: &SynthJob, progress: &(dyn Fn(&str) + Sync)) -> Result<SynthReport> {
    if job.params_list.is_none() {
        job.plan.validate()?;
    }
    let root = &job.dataset.root;
    if stereo_io::atomic::is_within(job.out, root) {
        return Err(FogError::InvalidParameter(format!(
            "output folder {} is inside the dataset root {} (or equal to it); choose another --out",
            job.out.display(),
            root.display()
        )));
    }
    let samples: Vec<&Sample> = job
        .dataset
        .samples
        .iter()
        .enumerate()
        .filter(|&(i, _)| job.shard.is_none_or(|s| s.contains(i)))
        .map(|(_, s)| s)
        .collect();
    std::fs::create_dir_all(job.out).map_err(|e| stereo_io::IoError::Write {
        path: job.out.to_path_buf(),
        source: e,
    })?;
    // Other runs may write OUT at the same time (shards, a requeued task beside its first
    // attempt): reading the records, the check and the manifest's rewrite hold OUT's lock;
    // rendering does not, and each run appends to its own journal.
    let (existing, journal) = {
        let _lock = stereo_io::lock::FolderLock::acquire(job.out)?;
        // The files first, then the records (see `synth_guard::present`).
        let present = match job.overwrite {
            true => Vec::new(),
            false => crate::synth_guard::present(job, &samples),
        };
        let existing = manifest::read_all(job.out)?;
        crate::synth_guard::ensure_ours(job, &present, &existing)?;
        (existing, manifest::open_journal(job.out, job.shard)?)
    };
    let journal_path = journal.path.clone();
    let journal = Mutex::new(journal.file);
    let stop = AtomicBool::new(false);
    #[derive(PartialEq)]
    enum Outcome {
        Fogged,
        Skipped,
        Unlisted,
        Stopped,
    }
    type SampleResult = (String, Result<(Outcome, Option<Row>)>);
    let results: Vec<SampleResult> = samples
        .par_iter()
        .map(|s| {
            if stop.load(Ordering::Relaxed) {
                return (s.id.clone(), Ok((Outcome::Stopped, None)));
            }
            let r = (|| {
                let Some(p) = job.plan_sample(s)? else {
                    return Ok((Outcome::Unlisted, None));
                };
                let inputs = job.input_hash(s, &p)?;
                if let Some(old) = existing.get(&s.id)
                    && job.up_to_date(s, &p, &inputs, old)
                {
                    return Ok((Outcome::Skipped, Some(old.clone())));
                }
                let record = |row: &Row| -> Result<()> {
                    let line = row.journal_line();
                    let mut j = journal.lock().expect("journal lock");
                    j.write_all(line.as_bytes())
                        .and_then(|_| j.flush())
                        .map_err(|e| stereo_io::IoError::Write {
                            path: journal_path.clone(),
                            source: e,
                        })?;
                    Ok(())
                };
                let row = job.process(s, &p, &inputs, &record)?;
                Ok((Outcome::Fogged, Some(row)))
            })();
            if r.is_err() && !job.keep_going {
                stop.store(true, Ordering::Relaxed);
            }
            progress(&s.id);
            (s.id.clone(), r)
        })
        .collect();
    let mut report = SynthReport {
        manifest: job.out.join(manifest::MANIFEST),
        ..Default::default()
    };
    let mut first_error = None;
    let lock = stereo_io::lock::FolderLock::acquire(job.out)?;
    let mut rows = manifest::read_all(job.out)?;
    for (id, r) in results {
        match r {
            Ok((Outcome::Fogged, Some(row))) => {
                report.fogged += 1;
                rows.insert(id, row);
            }
            Ok((Outcome::Skipped, Some(row))) => {
                report.skipped += 1;
                rows.insert(id, row);
            }
            Ok((Outcome::Unlisted, _)) => report.unlisted += 1,
            Ok(_) => {}
            Err(e) => {
                if first_error.is_none() {
                    first_error = Some(e.to_string());
                }
                // Its journal row was an intent: the sample keeps the row it had before the
                // run, whose hashes tell the rerun whether its files changed (a new sample
                // keeps its intent, so that files it may have written stay its own).
                if let Some(old) = existing.get(&id) {
                    rows.insert(id.clone(), old.clone());
                }
                report.failed.push((id, e.to_string()));
            }
        }
    }
    // Keep only rows whose outputs exist, then replace the journals by the manifest: this
    // run's, and those of runs that ended without doing so (killed ones).
    rows.retain(|_, r| job.out.join(&r.out_left).is_file() && job.out.join(&r.out_right).is_file());
    manifest::write_manifest(job.out, &rows)?;
    drop(journal);
    let _ = std::fs::remove_file(&journal_path);
    manifest::remove_ended_journals(job.out, &rows);
    drop(lock);
    if !job.keep_going
        && let Some(e) = first_error
    {
        return Err(FogError::InvalidParameter(format!(
            "{e} (stopped; {} sample(s) done are kept and recorded; rerun to resume, or pass --keep-going)",
            report.fogged + report.skipped
        )));
    }
    Ok(report)
}
