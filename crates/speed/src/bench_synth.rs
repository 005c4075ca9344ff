//! The `fogbench speed synth` experiment: fog synthesis per stage on the KITTI 2015 and
//! SceneFlow samples, and folder throughput with 1 and 2 threads, next to the numpy + OpenCV
//! script (`benches/synth_numpy.py`) on the same pair.

use crate::error::{BenchError, Result};
use crate::perf::ms;
use crate::process::{field, run_script};
use crate::report::{Report, Table};
use crate::scratch::{copy, first, tempdir};
use crate::synth_speed::{folder_throughput, time_pair};
use std::path::{Path, PathBuf};
use stereo_io::{Calibration, Dataset, LayoutOptions, Sample, discover};

/// What `speed synth` measures.
#[derive(Clone, Debug)]
pub struct Options {
    /// Repetitions per measurement (medians are reported).
    pub reps: usize,
    /// Copies of each sample in the throughput folders.
    pub folder_size: usize,
    /// Also time `benches/synth_numpy.py` (python3 with numpy and OpenCV).
    pub python: bool,
    /// A fogbench binary to time as a whole process (`fog` on the pair, start to exit).
    pub exe: Option<PathBuf>,
}

/// One timed pair: a sample folder under `datasets/samples` and the calibration it is fogged
/// with.
pub struct Case {
    pub(crate) name: &'static str,
    pub(crate) root: &'static str,
    /// Focal length in pixels.
    pub(crate) focal: f64,
    /// Baseline in metres (for SceneFlow, the DSSMD fog lists' convention).
    pub(crate) baseline: f64,
}

/// The pairs timed, one row of each table per case.
pub const CASES: [Case; 2] = [
    Case {
        name: "1242x375 (KITTI 2015 000046)",
        root: "kitti2015",
        focal: 721.5377,
        baseline: 0.5327,
    },
    Case {
        name: "960x540 (SceneFlow A-0032-0006)",
        root: "sceneflow",
        focal: 1050.0,
        baseline: 0.1,
    },
];

/// Runs the experiment on the samples under `base` (the folder holding `datasets/samples` and
/// `benches`): the per-pair table, then the throughput table.
pub fn run(base: &Path, o: &Options) -> Result<Report> {
    let samples = base.join("datasets/samples");
    let scratch = tempdir()?;
    let mut report = Report::default();
    let mut rows = Vec::new();
    let mut thr_rows = Vec::new();
    for case in &CASES {
        let ds = discover(&samples.join(case.root), None, &LayoutOptions::default())?;
        let s = first(&ds)?;
        let calib = Calibration::new(case.focal, case.baseline, 0.0, "bench");
        // Sparse-GT data is fogged from densified left and right maps, as in the paper.
        let dense_dir = scratch.path().join("dense");
        let dense = if s.disp_right.is_none() {
            let m = fogsynth::densify::DensifyMethod::Background;
            fogsynth::densify::densify_dataset(&ds, &dense_dir, &m, &m.name(), false, &|| {})?;
            Some((
                fogsynth::synth::dense_path(&dense_dir, &ds, &s.left),
                fogsynth::synth::dense_path(&dense_dir, &ds, &s.right),
            ))
        } else {
            None
        };
        let dense_refs = dense.as_ref().map(|(l, r)| (l.as_path(), r.as_path()));
        let t = time_pair(s, dense_refs, &calib, scratch.path(), o.reps)?;
        let mut row = vec![
            case.name.to_string(),
            ms(t.decode),
            ms(t.fog),
            ms(t.encode),
            ms(t.total),
            format!("{:.0} %", 100.0 * t.fog / (t.decode + t.encode)),
        ];
        let whole = match &o.exe {
            Some(exe) => Some(whole_process(
                exe,
                s,
                dense_refs,
                case,
                scratch.path(),
                o.reps,
            )?),
            None => None,
        };
        row.push(whole.map_or_else(|| "-".into(), ms));
        if o.python {
            match python_pair(base, s, dense_refs, case, o.reps) {
                Ok(py) => row.extend([
                    ms(py),
                    format!("{:.2}", t.total / py),
                    whole.map_or_else(|| "-".into(), |w| format!("{:.2}", w / py)),
                ]),
                Err(e) => {
                    report.warnings.push(format!(
                        "numpy + OpenCV comparison skipped: {}",
                        e.with_causes()
                    ));
                    row.extend(["-".into(), "-".into(), "-".into()]);
                }
            }
        }
        rows.push(row);
        // Throughput: a folder of copies of this sample, fogged with 1 and 2 threads.
        let folder = tempdir()?;
        copy_as_dataset(&ds, folder.path(), o.folder_size)?;
        let fds = discover(folder.path(), Some(ds.layout), &LayoutOptions::default())?;
        let one = folder_throughput(&fds, 1, 3)?;
        let two = folder_throughput(&fds, 2, 3)?;
        thr_rows.push(vec![
            case.name.to_string(),
            format!("{one:.1}"),
            format!("{two:.1}"),
            format!("{:.2}", two / one),
        ]);
    }
    let mut header = vec![
        "pair",
        "decode ms",
        "fog ms",
        "encode ms",
        "total ms",
        "fog / (decode+encode)",
        "whole process ms",
    ];
    if o.python {
        header.extend([
            "numpy+OpenCV ms",
            "fogbench / numpy",
            "whole process / numpy",
        ]);
    }
    report.tables.push(Table {
        caption: format!(
            "Per stereo pair (median of {} runs; both views, PNG in, PNG out; KITTI from densified left and right disparity; whole process: `fogbench fog` on the pair from start to exit, against the script's in-process time):",
            o.reps
        ),
        header: header.into_iter().map(String::from).collect(),
        rows,
    });
    report.tables.push(Table {
        caption: format!(
            "Folder throughput (`synth`, {} pairs, pairs/s, median of 3):",
            o.folder_size
        ),
        header: ["pairs", "1 thread", "2 threads", "speed-up"]
            .map(String::from)
            .to_vec(),
        rows: thr_rows,
    });
    Ok(report)
}

/// The disparity maps a pair is fogged from: the densified left and right maps when there are
/// any, else the sample's own (the right one only if the dataset has it).
fn pair_disparities(
    s: &Sample,
    dense: Option<(&Path, &Path)>,
) -> Result<(PathBuf, Option<PathBuf>)> {
    Ok(match dense {
        Some((l, r)) => (l.to_path_buf(), Some(r.to_path_buf())),
        None => (
            s.disp_left
                .clone()
                .ok_or_else(|| BenchError::NoGroundTruth {
                    sample: s.id.clone(),
                })?,
            s.disp_right.clone(),
        ),
    })
}

/// The median seconds of `exe fog` on the pair (β = 0.05, A = 0.9, as [`time_pair`]), start
/// to exit: what a user running one pair waits for.
fn whole_process(
    exe: &Path,
    s: &Sample,
    dense: Option<(&Path, &Path)>,
    case: &Case,
    scratch: &Path,
    reps: usize,
) -> Result<f64> {
    let (dl, dr) = pair_disparities(s, dense)?;
    let mut times = Vec::with_capacity(reps);
    for _ in 0..reps {
        let mut cmd = std::process::Command::new(exe);
        cmd.arg("fog")
            .arg("--left")
            .arg(&s.left)
            .arg("--right")
            .arg(&s.right)
            .arg("--disp-left")
            .arg(&dl);
        if let Some(dr) = &dr {
            cmd.arg("--disp-right").arg(dr);
        }
        cmd.args(["--focal", &case.focal.to_string()])
            .args(["--baseline", &case.baseline.to_string()])
            .args(["--beta", "0.05", "--airlight", "0.9"])
            .arg("--out-left")
            .arg(scratch.join("whole_l.png"))
            .arg("--out-right")
            .arg(scratch.join("whole_r.png"));
        let t0 = std::time::Instant::now();
        run_script(cmd, exe)?;
        times.push(t0.elapsed().as_secs_f64());
    }
    Ok(crate::perf::median(&times))
}

/// The median seconds per pair of `benches/synth_numpy.py`.
fn python_pair(
    base: &Path,
    s: &Sample,
    dense: Option<(&Path, &Path)>,
    case: &Case,
    reps: usize,
) -> Result<f64> {
    let (dl, dr) = pair_disparities(s, dense)?;
    let (dl, dr) = (
        dl.display().to_string(),
        dr.map_or_else(|| "-".into(), |p| p.display().to_string()),
    );
    let script = base.join("benches/synth_numpy.py");
    let mut cmd = std::process::Command::new("python3");
    cmd.arg(&script).args([
        s.left.display().to_string(),
        s.right.display().to_string(),
        dl,
        dr,
        case.focal.to_string(),
        case.baseline.to_string(),
        reps.to_string(),
    ]);
    let text = run_script(cmd, &script)?;
    field(&script.display().to_string(), &text, "total=")
}

/// Copies the first sample of `ds` `n` times under `dst`, keeping the layout (ids get suffixes).
fn copy_as_dataset(ds: &Dataset, dst: &Path, n: usize) -> Result<()> {
    let s = first(ds)?;
    let files: Vec<PathBuf> = [
        Some(&s.left),
        Some(&s.right),
        s.disp_left.as_ref(),
        s.disp_right.as_ref(),
    ]
    .into_iter()
    .flatten()
    .cloned()
    .collect();
    for i in 0..n {
        for f in &files {
            let rel = ds.relative(f);
            let name = rel
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let new = match name.split_once('_') {
                // KITTI ids end in _10: keep the suffix.
                Some((a, b)) => format!("{a}{i:03}_{b}"),
                None => format!("{i:03}{name}"),
            };
            copy(f, &dst.join(rel.with_file_name(new)))?;
        }
    }
    // The KITTI 2015 sample's calibration goes along.
    let calib = ds.root.join("training/calib_cam_to_cam");
    if calib.is_dir() {
        for i in 0..n {
            let t = dst.join("training/calib_cam_to_cam");
            copy(
                &calib.join("000046.txt"),
                &t.join(format!("000046{i:03}.txt")),
            )?;
        }
    }
    Ok(())
}
