//! `fogbench bench-synth`: fog synthesis speed per stage and per folder, next to the
//! numpy + OpenCV script (`benches/synth_numpy.py`) run in the same invocation.

use anyhow::Context;
use bench::perf::{ms, table};
use bench::synth_speed::{folder_throughput, time_pair};
use clap::Parser;
use std::path::PathBuf;
use stereo_io::{LayoutOptions, discover};

#[derive(Parser, Debug)]
pub struct Args {
    /// Repetitions per measurement (medians are reported).
    #[arg(long, default_value_t = 15)]
    pub reps: usize,
    /// Copies of each sample in the throughput folders.
    #[arg(long, default_value_t = 16)]
    pub folder_size: usize,
    /// Skip the numpy + OpenCV comparison.
    #[arg(long)]
    pub no_python: bool,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let samples = repo.join("datasets/samples");
    let cases = [
        (
            "1242x375 (KITTI 2015 000046)",
            samples.join("kitti2015"),
            721.5377,
            0.5327,
        ),
        (
            "960x540 (SceneFlow A-0032-0006)",
            samples.join("sceneflow"),
            1050.0,
            0.1,
        ),
    ];
    let scratch = tempfile::tempdir()?;
    let mut rows = Vec::new();
    let mut thr_rows = Vec::new();
    for (name, root, f, b) in &cases {
        let ds = discover(root, None, &LayoutOptions::default())?;
        let s = &ds.samples[0];
        let calib = stereo_io::Calibration::new(*f, *b, 0.0, "bench");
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
        let t = time_pair(s, dense_refs, &calib, scratch.path(), a.reps)?;
        let mut row = vec![
            name.to_string(),
            ms(t.decode),
            ms(t.fog),
            ms(t.encode),
            ms(t.total),
            format!("{:.0} %", 100.0 * t.fog / (t.decode + t.encode)),
        ];
        if !a.no_python {
            match python_pair(&repo, s, dense_refs, *f, *b, a.reps) {
                Ok(py) => row.extend([ms(py), format!("{:.2}", t.total / py)]),
                Err(e) => {
                    eprintln!("numpy + OpenCV comparison skipped: {e}");
                    row.extend(["-".into(), "-".into()]);
                }
            }
        }
        rows.push(row);
        // Throughput: a folder of copies of this sample, fogged with 1 and 2 threads.
        let folder = tempfile::tempdir()?;
        copy_as_dataset(&ds, folder.path(), a.folder_size)?;
        let fds = discover(folder.path(), Some(ds.layout), &LayoutOptions::default())?;
        let one = folder_throughput(&fds, 1, 3)?;
        let two = folder_throughput(&fds, 2, 3)?;
        thr_rows.push(vec![
            name.to_string(),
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
    ];
    if !a.no_python {
        header.extend(["numpy+OpenCV ms", "fogbench / numpy"]);
    }
    println!(
        "Per stereo pair (median of {} runs; both views, PNG in, PNG out; KITTI from densified left and right disparity):\n",
        a.reps
    );
    println!("{}", table(&header, &rows));
    println!(
        "Folder throughput (`synth`, {} pairs, pairs/s, median of 3):\n",
        a.folder_size
    );
    println!(
        "{}",
        table(&["pairs", "1 thread", "2 threads", "speed-up"], &thr_rows)
    );
    Ok(())
}

fn python_pair(
    repo: &std::path::Path,
    s: &stereo_io::Sample,
    dense: Option<(&std::path::Path, &std::path::Path)>,
    f: f64,
    b: f64,
    reps: usize,
) -> anyhow::Result<f64> {
    let (dl, dr) = match dense {
        Some((l, r)) => (l.display().to_string(), r.display().to_string()),
        None => (
            s.disp_left
                .as_ref()
                .context("no left disparity")?
                .display()
                .to_string(),
            s.disp_right
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or_else(|| "-".into()),
        ),
    };
    let out = std::process::Command::new("python3")
        .arg(repo.join("benches/synth_numpy.py"))
        .args([
            s.left.display().to_string(),
            s.right.display().to_string(),
            dl,
            dr,
            f.to_string(),
            b.to_string(),
            reps.to_string(),
        ])
        .output()
        .context("python3 not found")?;
    anyhow::ensure!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
            .lines()
            .last()
            .unwrap_or("")
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let total = text
        .split_whitespace()
        .find_map(|t| t.strip_prefix("total="))
        .context("no total in the script's output")?;
    Ok(total.parse()?)
}

/// Copies the first sample of `ds` `n` times under `dst`, keeping the layout (ids get suffixes).
fn copy_as_dataset(ds: &stereo_io::Dataset, dst: &std::path::Path, n: usize) -> anyhow::Result<()> {
    let s = &ds.samples[0];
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
                .context("file name")?
                .to_string_lossy()
                .into_owned();
            let new = match name.split_once('_') {
                // KITTI ids end in _10: keep the suffix.
                Some((a, b)) => format!("{a}{i:03}_{b}"),
                None => format!("{i:03}{name}"),
            };
            let target = dst.join(rel.with_file_name(new));
            std::fs::create_dir_all(target.parent().context("parent")?)?;
            std::fs::copy(f, &target)?;
        }
    }
    // The KITTI 2015 sample's calibration goes along.
    let calib = ds.root.join("training/calib_cam_to_cam");
    if calib.is_dir() {
        for i in 0..n {
            let t = dst.join("training/calib_cam_to_cam");
            std::fs::create_dir_all(&t)?;
            std::fs::copy(
                calib.join("000046.txt"),
                t.join(format!("000046{i:03}.txt")),
            )?;
        }
    }
    Ok(())
}
