//! The `fogbench speed eval` experiment: scoring speed on the KITTI 2015 devkit's demo frame
//! and on a folder of copies of it, under the `all` and `kitti2015` protocols, next to the numpy
//! reference (`benches/eval_numpy.py`) on the same frame.

use crate::error::{BenchError, Result};
use crate::eval_speed::{time_folder, time_frame, time_score_only};
use crate::perf::ms;
use crate::process::{field, run_script};
use crate::report::Table;
use crate::scratch::{copy, tempdir};
use metrics::Protocol;
use std::path::Path;

/// What `speed eval` measures.
#[derive(Clone, Debug)]
pub struct Options {
    /// Timed runs of the one-frame measurements (numpy: at most 5).
    pub reps: usize,
    /// Frames in the folder benchmark.
    pub frames: usize,
    /// Also time `benches/eval_numpy.py` (python3 with numpy).
    pub python: bool,
}

/// The devkit's demo prediction and ground truth, under `base`.
pub const FRAME: &str = "datasets/samples/kitti2015/devkit/matlab/data";

/// The protocols timed.
pub const PROTOCOLS: [&str; 2] = ["all", "kitti2015"];

/// Runs the experiment on the frame under `base` (the folder holding `datasets/samples` and
/// `benches`).
pub fn run(base: &Path, o: &Options) -> Result<Table> {
    let d = base.join(FRAME);
    let (pred, gt) = (d.join("disp_est.png"), d.join("disp_gt.png"));
    let folder = tempdir()?;
    for i in 0..o.frames {
        copy(&pred, &folder.path().join(format!("pred/{i:06}.png")))?;
        copy(&gt, &folder.path().join(format!("gt/{i:06}.png")))?;
    }
    for sub in ["pred", "gt"] {
        let dir = folder.path().join(sub);
        std::fs::create_dir_all(&dir).map_err(BenchError::file(dir))?;
    }
    let mut rows = Vec::new();
    for name in PROTOCOLS {
        let p = Protocol::parse(name, None)?;
        let ours = time_frame(&p, &pred, &gt, o.reps)?;
        let ours_score = time_score_only(&p, &pred, &gt, o.reps)?;
        let one = time_folder(&p, folder.path(), o.frames, 1)?;
        let two = time_folder(&p, folder.path(), o.frames, 2)?;
        let mut row = vec![
            name.to_string(),
            ms(ours),
            ms(ours_score),
            format!("{:.2}", one),
            format!("{:.2}", two),
        ];
        if o.python {
            let script = base.join("benches/eval_numpy.py");
            let mut cmd = std::process::Command::new("python3");
            cmd.arg(&script).args([
                name,
                &pred.display().to_string(),
                &gt.display().to_string(),
                &o.reps.min(5).to_string(),
            ]);
            // A script that cannot run leaves dashes; one that runs must print its timings.
            match run_script(cmd, &script) {
                Ok(text) => {
                    let what = script.display().to_string();
                    let (t, ts) = (
                        field(&what, &text, "median=")?,
                        field(&what, &text, "score=")?,
                    );
                    row.extend([
                        ms(t),
                        ms(ts),
                        format!("{:.3}", ours / t),
                        format!("{:.3}", ours_score / ts),
                    ]);
                }
                Err(_) => row.extend(["-".into(), "-".into(), "-".into(), "-".into()]),
            }
        }
        rows.push(row);
    }
    let mut header = vec![
        "protocol".to_string(),
        "1 frame ms (read + score)".into(),
        "score only ms".into(),
        format!("folder s, 1 thread ({} frames)", o.frames),
        "folder s, 2 threads".into(),
    ];
    if o.python {
        header.extend(
            [
                "numpy ms (read + score)",
                "numpy score only ms",
                "ratio (read + score)",
                "ratio (score only)",
            ]
            .map(String::from),
        );
    }
    Ok(Table {
        caption: "KITTI 2015 devkit demo frame (1242x375, uint16 PNG prediction and GT):".into(),
        header,
        rows,
    })
}
