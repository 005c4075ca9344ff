//! `fogbench bench-sgm`: SGM and block matching next to OpenCV StereoSGBM (modes SGBM and
//! 3WAY, same disparity range, same grey input) on the real samples, clean and fogged:
//! time, cost cells per second (W·H·D / time), bad-3 (D1 on KITTI), and the memory of one
//! prediction in a fresh process (its peak, and how much the prediction added).

use anyhow::Context;
use bench::model_speed::{Memory, model_memory, time_model, time_opencv};
use bench::perf::{ms, table};
use clap::Parser;
use fogsynth::densify::{DensifyMethod, densify_sample};
use fogsynth::{FogOptions, FogParams, PairInput, fog_pair};
use metrics::{EvalSample, Protocol};
use std::path::{Path, PathBuf};
use stereo_io::{DisparityMap, LayoutOptions, discover};

#[derive(Parser, Debug)]
pub struct Args {
    #[arg(long, default_value_t = 5)]
    pub reps: usize,
    /// Models to compare (any registered names).
    #[arg(long, default_values_t = vec!["sgm".to_string(), "sgm:paths=4".to_string(), "sgm:paths=5".to_string(), "sgm:paths=3".to_string(), "bm".to_string()])]
    pub model: Vec<String>,
    #[arg(long)]
    pub no_opencv: bool,
    /// Python with opencv-python (cv2) and numpy, for the OpenCV rows.
    #[arg(long, default_value = "python3")]
    pub python: String,
    /// Internal: one prediction of --model[0] on LEFT,RIGHT,MAX_DISP in this process; prints
    /// its memory as JSON.
    #[arg(long, hide = true)]
    pub child: Option<String>,
}

/// The memory of one prediction, in a fresh process.
fn memory_in_child(model: &str, l: &Path, r: &Path, max_disp: usize) -> anyhow::Result<Memory> {
    let mut cmd = super::child_process(rayon::current_num_threads())?;
    cmd.args(["bench-sgm", "--model", model, "--child"])
        .arg(format!("{},{},{max_disp}", l.display(), r.display()));
    Ok(bench::net_speed::parse_json_line(model, &cmd.output()?)?)
}

fn child(a: &Args, spec: &str) -> anyhow::Result<()> {
    let mut parts = spec.splitn(3, ',');
    let (l, r, d) = (
        parts.next().context("LEFT")?,
        parts.next().context("RIGHT")?,
        parts.next().context("MAX_DISP")?.parse::<usize>()?,
    );
    let (li, ri) = (
        stereo_io::read_image(Path::new(l))?,
        stereo_io::read_image(Path::new(r))?,
    );
    let m = super::models::build(a.model.first().context("--model")?)?;
    println!(
        "{}",
        serde_json::to_string(&model_memory(m.as_ref(), &li, &ri, d)?)?
    );
    Ok(())
}

struct Case {
    name: &'static str,
    root: &'static str,
    max_disp: usize,
    /// β of the foggy condition (with the sample's calibration), airlight 0.9.
    beta: f64,
}

const CASES: [Case; 4] = [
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
fn score(case: &Case, gt: &DisparityMap, pred: &DisparityMap) -> anyhow::Result<(String, f64)> {
    let (name, key) = if case.root == "kitti2015" || case.root == "kitti2012" {
        ("kitti2015", "d1")
    } else {
        ("kitti2012", "bad3_all")
    };
    let p = Protocol::parse(name, None)?;
    let s = p.score(&EvalSample::new("x", pred.clone(), gt.clone()))?;
    let v = p
        .aggregate(std::slice::from_ref(&s))
        .into_iter()
        .find(|(k, _)| k == key)
        .context("metric")?
        .1;
    Ok((key.to_string(), v))
}

pub fn run(a: Args) -> anyhow::Result<()> {
    if let Some(spec) = &a.child {
        return child(&a, spec);
    }
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let tmp = tempfile::tempdir()?;
    let models: Vec<Box<dyn matcher::Matcher>> = a
        .model
        .iter()
        .map(|m| super::models::build(m))
        .collect::<anyhow::Result<_>>()?;
    let mut rows = Vec::new();
    for case in &CASES {
        let ds = discover(
            &repo.join("datasets/samples").join(case.root),
            None,
            &LayoutOptions::default(),
        )?;
        let s = &ds.samples[0];
        let (l, r) = s.read_pair()?;
        let gt = s.read_disp_left(None)?.context("GT")?;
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
        let row = |method: String,
                   t: f64,
                   d: &DisparityMap,
                   mem: Memory|
         -> anyhow::Result<Vec<String>> {
            let (k, v) = score(case, &gt, d)?;
            Ok(vec![
                case.name.into(),
                method,
                ms(t),
                format!("{:.0}", cells / t / 1e6),
                format!("{} {:.2} %", k.trim_end_matches("_all"), 100.0 * v),
                format!("{:.1} %", 100.0 * d.valid_fraction()),
                format!("{:.0} / {:.0}", mem.peak_mb, mem.work_mb),
            ])
        };
        for (cond, li, ri, lp, rp) in conditions {
            for (m, spec) in models.iter().zip(&a.model) {
                let (t, d) = time_model(m.as_ref(), li, ri, case.max_disp, a.reps)?;
                let mem = memory_in_child(spec, lp, rp, case.max_disp)?;
                let name = m.name().split(':').next().unwrap_or("").to_string() + &short(m.name());
                let mut r = row(name, t, &d, mem)?;
                r.insert(1, cond.into());
                rows.push(r);
            }
            if !a.no_opencv {
                for mode in ["sgbm", "3way"] {
                    match time_opencv(&a.python, &repo, lp, rp, case.max_disp, mode, a.reps) {
                        Ok((t, d, mem)) => {
                            let mut r = row(format!("OpenCV {mode}"), t, &d, mem)?;
                            r.insert(1, cond.into());
                            rows.push(r);
                        }
                        Err(e) => eprintln!("OpenCV skipped: {e}"),
                    }
                }
            }
        }
    }
    println!(
        "Median of {} runs on this machine ({} threads); Mcells/s = W·H·D / time; D1 (KITTI 2015 devkit) or bad-3 over all valid GT, both after the devkit's interpolation of invalid pixels; memory of one prediction in a fresh process, its peak / what the prediction added:\n",
        a.reps,
        rayon::current_num_threads()
    );
    println!(
        "{}",
        table(
            &[
                "pair",
                "input",
                "method",
                "time ms",
                "Mcells/s",
                "error",
                "density",
                "memory MB"
            ],
            &rows
        )
    );
    Ok(())
}

/// The distinguishing parameters of a model name (paths for SGM).
fn short(name: String) -> String {
    name.split(',')
        .find(|p| p.starts_with("paths="))
        .map(|p| format!(" ({p})"))
        .unwrap_or_default()
}
