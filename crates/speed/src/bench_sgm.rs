//! The `fogbench speed sgm` experiment: SGM and block matching next to OpenCV StereoSGBM (modes
//! SGBM and 3WAY, same disparity range, same grey input) on the real samples, clean and fogged:
//! time, cost cells per second (W·H·D / time), bad-3 (D1 on KITTI), and the memory of one
//! prediction in a fresh process (its peak, and how much the prediction added).

use crate::error::{BenchError, Result};
use crate::model_speed::{Memory, model_memory, time_model, time_opencv};
use crate::perf::ms;
use crate::process::run_child;
use crate::report::{Report, Table};
use crate::scratch::{first, tempdir};
use fogsynth::densify::{DensifyMethod, densify_sample};
use fogsynth::{FogOptions, FogParams, PairInput, fog_pair};
use metrics::{EvalSample, Protocol};
use std::path::Path;
use std::process::Command;
use stereo_io::{DisparityMap, LayoutOptions, discover};

/// What `speed sgm` measures.
#[derive(Clone, Debug)]
pub struct Options {
    /// Timed predictions after one warm-up (the median is reported).
    pub reps: usize,
    /// Models to compare (registry specs).
    pub models: Vec<String>,
    /// Python with opencv-python (cv2) and numpy, for the OpenCV rows; none skips them.
    pub opencv: Option<String>,
}

/// The models compared by default.
pub const DEFAULT_MODELS: [&str; 5] = ["sgm", "sgm:paths=3", "sgm:paths=8", "sgm:paths=4", "bm"];

/// One sample folder under `datasets/samples`.
pub(crate) struct Case {
    /// The `pair` cell of its rows.
    pub name: &'static str,
    /// The folder under `datasets/samples`; it also picks the scoring protocol.
    pub root: &'static str,
    /// Disparity range in pixels given to every method (and the D of W·H·D).
    pub max_disp: usize,
    /// β of the foggy condition (with the sample's calibration), airlight 0.9.
    pub beta: f64,
}

/// The pairs compared, one per sample folder.
pub(crate) const CASES: [Case; 4] = [
    Case {
        name: "KITTI 2015 000046",
        root: "kitti2015",
        max_disp: 192,
        beta: 0.03,
    },
    Case {
        name: "KITTI 2012 000151",
        root: "kitti2012",
        max_disp: 192,
        beta: 0.03,
    },
    Case {
        name: "Middlebury Motorcycle (Q)",
        root: "middlebury2014",
        max_disp: 80,
        beta: 0.6,
    },
    Case {
        name: "SceneFlow A-0032-0006",
        root: "sceneflow",
        max_disp: 192,
        beta: 0.1,
    },
];

/// D1 (KITTI 2015 devkit) on KITTI, bad-3 elsewhere — both after the devkit's background
/// interpolation, so sparse and dense outputs are compared the same way.
fn score(case: &Case, gt: &DisparityMap, pred: &DisparityMap) -> Result<(&'static str, f64)> {
    let (protocol, key) = if case.root == "kitti2015" || case.root == "kitti2012" {
        ("kitti2015", "d1")
    } else {
        ("kitti2012", "bad3_all")
    };
    let p = Protocol::parse(protocol, None)?;
    let s = p.score(&EvalSample::new("x", pred.clone(), gt.clone()))?;
    let v = p
        .aggregate(std::slice::from_ref(&s))
        .into_iter()
        .find(|(k, _)| k == key)
        .ok_or(BenchError::MissingMetric { protocol, key })?
        .1;
    Ok((key, v))
}

/// The child mode's arguments for one prediction of `model` on the pair: `--model MODEL
/// --child LEFT,RIGHT,MAX_DISP`.
fn child_args(model: &str, l: &Path, r: &Path, max_disp: usize) -> Vec<String> {
    vec![
        "--model".into(),
        model.into(),
        "--child".into(),
        format!("{},{},{max_disp}", l.display(), r.display()),
    ]
}

/// The child mode: the memory of one prediction of `model` on `spec` (`LEFT,RIGHT,MAX_DISP`)
/// in this process.
pub fn child(model: &str, spec: &str) -> Result<Memory> {
    let bad = || BenchError::ChildSpec {
        spec: spec.to_string(),
        expected: "LEFT,RIGHT,MAX_DISP",
    };
    let mut parts = spec.splitn(3, ',');
    let (l, r, d) = (
        parts.next().ok_or_else(bad)?,
        parts.next().ok_or_else(bad)?,
        parts.next().ok_or_else(bad)?,
    );
    let d: usize = d.parse().map_err(|_| bad())?;
    let (li, ri) = (
        stereo_io::read_image(Path::new(l))?,
        stereo_io::read_image(Path::new(r))?,
    );
    let m = models::build_str(model)?;
    model_memory(m.as_ref(), &li, &ri, d)
}

/// Runs the experiment on the samples under `base` (the folder holding `datasets/samples` and
/// `benches`). `child` makes the command of a fresh process in this experiment's child mode
/// (the program and its sub-command; [`child`]'s flags are added here), for the memory columns.
pub fn run(base: &Path, o: &Options, child: &dyn Fn() -> Command) -> Result<Report> {
    let tmp = tempdir()?;
    let models: Vec<Box<dyn matcher::Matcher>> = o
        .models
        .iter()
        .map(|m| models::build_str(m))
        .collect::<std::result::Result<_, _>>()?;
    let mut report = Report::default();
    let mut rows = Vec::new();
    for case in &CASES {
        let root = base.join("datasets/samples").join(case.root);
        let ds = discover(&root, None, &LayoutOptions::default())?;
        let s = first(&ds)?;
        let (l, r) = s.read_pair()?;
        let gt = s
            .read_disp_left(None)?
            .ok_or_else(|| BenchError::NoGroundTruth {
                sample: s.id.clone(),
            })?;
        let calib = s.calibration()?;
        // Fog from dense depth: the GT where it is dense, else the edge-aware densified GT.
        let (dl, dr) = if gt.valid_fraction() > 0.9 {
            (gt.clone(), s.read_disp_right(None)?)
        } else {
            let (dl, dr) = densify_sample(s, &DensifyMethod::EdgeAware, true)?;
            (dl, Some(dr))
        };
        let fog = fog_pair(
            &PairInput {
                left: &l,
                right: &r,
                disp_left: &dl,
                disp_right: dr.as_ref(),
                calib: &calib,
            },
            &FogParams {
                beta: case.beta,
                airlight: [0.9; 3],
            },
            &FogOptions::default(),
            0,
        )?;
        let dir = tmp.path().join(case.root);
        let (fl, fr) = (dir.join("fog_l.png"), dir.join("fog_r.png"));
        stereo_io::write_image(&fl, &fog.left)?;
        stereo_io::write_image(&fr, &fog.right)?;
        let conditions: [(&str, &stereo_io::Image, &stereo_io::Image, &Path, &Path); 2] = [
            ("clean", &l, &r, s.left.as_path(), s.right.as_path()),
            ("fog", &fog.left, &fog.right, fl.as_path(), fr.as_path()),
        ];
        let cells = (l.width * l.height * case.max_disp) as f64;
        let row = |cond: &str,
                   method: String,
                   t: f64,
                   d: &DisparityMap,
                   mem: Memory|
         -> Result<Vec<String>> {
            let (k, v) = score(case, &gt, d)?;
            Ok(vec![
                case.name.into(),
                cond.into(),
                method,
                ms(t),
                format!("{:.0}", cells / t / 1e6),
                format!("{} {:.2} %", k.trim_end_matches("_all"), 100.0 * v),
                format!("{:.1} %", 100.0 * d.valid_fraction()),
                format!("{:.0} / {:.0}", mem.peak_mb, mem.work_mb),
            ])
        };
        for (cond, li, ri, lp, rp) in conditions {
            for (m, spec) in models.iter().zip(&o.models) {
                let (t, d) = time_model(m.as_ref(), li, ri, case.max_disp, o.reps)?;
                let mut cmd = child();
                cmd.args(child_args(spec, lp, rp, case.max_disp));
                let mem: Memory = run_child(cmd).map_err(|e| BenchError::Measuring {
                    what: format!("the memory of {spec}"),
                    source: Box::new(e),
                })?;
                let name = m.name().split(':').next().unwrap_or("").to_string() + &short(m.name());
                rows.push(row(cond, name, t, &d, mem)?);
            }
            if let Some(python) = &o.opencv {
                for mode in ["sgbm", "3way"] {
                    match time_opencv(python, base, lp, rp, case.max_disp, mode, o.reps) {
                        Ok((t, d, mem)) => {
                            rows.push(row(cond, format!("OpenCV {mode}"), t, &d, mem)?);
                        }
                        Err(e) => report
                            .warnings
                            .push(format!("OpenCV skipped: {}", e.with_causes())),
                    }
                }
            }
        }
    }
    report.tables.push(Table {
        caption: format!(
            "Median of {} runs on this machine ({} threads); Mcells/s = W·H·D / time; D1 (KITTI 2015 devkit) or bad-3 over all valid GT, both after the devkit's interpolation of invalid pixels; memory of one prediction in a fresh process, its peak / what the prediction added:",
            o.reps,
            rayon::current_num_threads()
        ),
        header: [
            "pair",
            "input",
            "method",
            "time ms",
            "Mcells/s",
            "error",
            "density",
            "memory MB",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    });
    Ok(report)
}

/// The distinguishing parameters of a model name (paths for SGM).
fn short(name: String) -> String {
    name.split(',')
        .find(|p| p.starts_with("paths="))
        .map(|p| format!(" ({p})"))
        .unwrap_or_default()
}
