//! Hostile and careless input through the CLI, as a new user would give it: every case must end
//! with a non-zero exit, a message naming the file or parameter, no output written, and every
//! input byte-identical to before (checked by SHA-256).

mod common;
use common::*;
use std::path::{Path, PathBuf};
use std::process::Command;

fn sha(p: &Path) -> String {
    stereo_io::hash::sha256_hex(std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())))
}

/// Runs a command that must fail: non-zero exit, stderr naming every `needle`, and the `inputs`
/// unchanged; returns stderr.
fn refused(args: &[&str], needles: &[&str], inputs: &[&Path]) -> String {
    let before: Vec<String> = inputs.iter().map(|p| sha(p)).collect();
    let e = fails(args);
    for n in needles {
        assert!(
            e.contains(n),
            "fogbench {args:?}: message should name {n:?}:\n{e}"
        );
    }
    assert!(!e.contains("panicked"), "fogbench {args:?} panicked:\n{e}");
    let after: Vec<String> = inputs.iter().map(|p| sha(p)).collect();
    assert_eq!(before, after, "fogbench {args:?} changed an input");
    e
}

/// Every hidden temporary file (`.NAME.tmp…`) below `dir`.
fn temporaries(dir: &Path) -> Vec<PathBuf> {
    let mut out = vec![];
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(temporaries(&p));
        } else if p.file_name().is_some_and(|n| {
            n.to_string_lossy().starts_with('.') && n.to_string_lossy().contains(".tmp")
        }) {
            out.push(p);
        }
    }
    out
}

fn generate(dir: &Path, name: &str, count: usize) -> PathBuf {
    let fs = dir.join(name);
    ok(&[
        "generate",
        "flyingshapes",
        "--out",
        s(&fs),
        "--count",
        &count.to_string(),
        "--size",
        "96x64",
        "--seed",
        "1",
    ]);
    fs
}

/// A 1-channel PFM (bottom-up rows, little-endian) with these values.
fn write_pfm(p: &Path, w: usize, h: usize, v: &[f32], channels: usize) {
    let mut b = format!(
        "{}\n{w} {h}\n-1.0\n",
        if channels == 3 { "PF" } else { "Pf" }
    )
    .into_bytes();
    for x in v {
        b.extend_from_slice(&x.to_le_bytes());
    }
    std::fs::write(p, b).unwrap();
}

fn left_gt(fs: &Path, id: &str) -> PathBuf {
    fs.join("disparity/left").join(format!("{id}.pfm"))
}

/// The pass folder (`RGB_…`) of a generated FlyingShapes set.
fn pass(fs: &Path) -> String {
    std::fs::read_dir(fs)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .find(|n| n.starts_with("RGB_"))
        .expect("an RGB_ pass folder")
}

/// The left image of sample `id` of dataset `fs`, under `root` (the dataset itself, or a
/// fogged copy that mirrors its layout).
fn image_in(fs: &Path, root: &Path, view: &str, id: &str) -> PathBuf {
    root.join(pass(fs)).join(view).join(format!("{id}.png"))
}

fn left_image(fs: &Path, id: &str) -> PathBuf {
    image_in(fs, fs, "left", id)
}

/// `synth` of dataset `fs` into `out` at 30 m visibility, with `extra` arguments.
fn synth_args<'a>(fs: &'a str, out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec!["synth", "--root", fs, "--out", out, "--visibility", "30"];
    a.extend_from_slice(extra);
    a
}

/// SGM's predictions for dataset `fs` into folder `out`.
fn sgm(fs: &Path, out: &Path) -> std::process::Output {
    ok(&[
        "predict",
        "--model",
        "sgm:disp=24",
        "--root",
        s(fs),
        "--out",
        s(out),
    ])
}

#[test]
fn reports_never_overwrite_their_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let fs = generate(dir.path(), "fs", 2);
    let pred = dir.path().join("pred");
    sgm(&fs, &pred);
    let gt = left_gt(&fs, "000000");
    let p0 = pred.join("000000.pfm");
    // Onto the ground truth, onto a prediction, and both reports onto one file.
    refused(
        &[
            "eval",
            "--pred",
            s(&pred),
            "--root",
            s(&fs),
            "--json",
            s(&gt),
        ],
        &["--json", "000000.pfm"],
        &[&gt, &p0],
    );
    refused(
        &[
            "eval",
            "--pred",
            s(&pred),
            "--root",
            s(&fs),
            "--csv",
            s(&p0),
        ],
        &["--csv", "000000.pfm"],
        &[&gt, &p0],
    );
    refused(
        &["eval", "--pred", s(&p0), "--gt", s(&gt), "--json", s(&gt)],
        &["--json"],
        &[&gt, &p0],
    );
    let r = dir.path().join("r.txt");
    refused(
        &[
            "eval",
            "--pred",
            s(&pred),
            "--root",
            s(&fs),
            "--json",
            s(&r),
            "--csv",
            s(&r),
        ],
        &["--json and --csv", "r.txt"],
        &[&gt, &p0],
    );
    assert!(!r.exists());
    // Where the reports may go, they are written.
    ok(&[
        "eval",
        "--pred",
        s(&pred),
        "--root",
        s(&fs),
        "--json",
        s(&r),
    ]);
    assert!(
        std::fs::read_to_string(&r)
            .unwrap()
            .contains("\"protocol\"")
    );

    // dehaze: the transmission onto the input, or onto the output image.
    let img = left_image(&fs, "000000");
    let out = dir.path().join("dehazed.png");
    refused(
        &["dehaze", s(&img), s(&out), "--transmission", s(&img)],
        &["000000.png", "overwrite an input"],
        &[&img],
    );
    refused(
        &["dehaze", s(&img), s(&out), "--transmission", s(&out)],
        &["--transmission", "dehazed.png"],
        &[&img],
    );
    assert!(!out.exists());
}

#[test]
fn training_never_replaces_a_run_silently() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("c.toml");
    std::fs::write(
        &cfg,
        "stage = \"student-c\"\nsteps = 1\nbatch = 1\niters = 1\n[data]\ncount = 1\nwidth = 96\nheight = 64\n[augment]\ncrop = [64, 96]\n",
    )
    .unwrap();
    let out = dir.path().join("run");
    // --resume with nothing to resume is an error, not a fresh start.
    refused(
        &["train", "--config", s(&cfg), "--out", s(&out), "--resume"],
        &["--resume", "checkpoint.cfd"],
        &[&cfg],
    );
    assert!(!out.join("model.cfd").exists());
    ok(&["train", "--config", s(&cfg), "--out", s(&out)]);
    let files = [
        out.join("model.cfd"),
        out.join("checkpoint.cfd"),
        out.join("log.csv"),
    ];
    let inputs: Vec<&Path> = files
        .iter()
        .map(PathBuf::as_path)
        .chain([cfg.as_path()])
        .collect();
    refused(
        &["train", "--config", s(&cfg), "--out", s(&out)],
        &[
            "already holds a training run",
            "model.cfd",
            "--resume",
            "--overwrite",
        ],
        &inputs,
    );
    // Asked for, the run is replaced.
    ok(&[
        "train",
        "--config",
        s(&cfg),
        "--out",
        s(&out),
        "--overwrite",
    ]);
    assert!(files.iter().all(|f| f.is_file()));
}

#[test]
fn resume_knows_what_produced_each_file() {
    let dir = tempfile::tempdir().unwrap();
    let fs = generate(dir.path(), "fs", 2);
    let pred = dir.path().join("pred");
    sgm(&fs, &pred);
    let p0 = pred.join("000000.pfm");
    // Another model into the same folder: an error naming the file and its producer.
    refused(
        &[
            "predict",
            "--model",
            "bm:disp=24",
            "--root",
            s(&fs),
            "--out",
            s(&pred),
        ],
        &["000000.pfm", "sgm", "--overwrite"],
        &[&p0],
    );
    // A file with no record (put there by hand) is not replaced either.
    let foreign = dir.path().join("foreign");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::copy(&p0, foreign.join("000001.pfm")).unwrap();
    refused(
        &[
            "predict",
            "--model",
            "sgm:disp=24",
            "--root",
            s(&fs),
            "--out",
            s(&foreign),
        ],
        &["000001.pfm", "no record"],
        &[&foreign.join("000001.pfm")],
    );
    assert!(
        !foreign.join("provenance.csv").exists(),
        "a refused run leaves no ledger behind"
    );
    // The same model: up to date. Then a changed input image redoes exactly that sample.
    let o = sgm(&fs, &pred);
    assert!(
        stdout(&o).contains("0 predicted") && stdout(&o).contains("2 up to date"),
        "{}",
        stdout(&o)
    );
    for view in ["left", "right"] {
        std::fs::copy(
            image_in(&fs, &fs, view, "000000"),
            image_in(&fs, &fs, view, "000001"),
        )
        .unwrap();
    }
    let o = sgm(&fs, &pred);
    assert!(
        stdout(&o).contains("1 predicted (1 redone"),
        "{}",
        stdout(&o)
    );
    assert_eq!(
        sha(&pred.join("000001.pfm")),
        sha(&p0),
        "same images, same map"
    );

    // synth: fog made from old images is stale once the images change.
    let fog = dir.path().join("fog");
    let synth = synth_args(s(&fs), s(&fog), &["--seed", "3"]);
    ok(&synth);
    let o = ok(&synth);
    assert!(
        stdout(&o).contains("0 fogged, 2 up to date"),
        "{}",
        stdout(&o)
    );
    let fogged = image_in(&fs, &fog, "left", "000000");
    let before = sha(&fogged);
    let img0 = left_image(&fs, "000000");
    let mut bytes = image::open(&img0).unwrap().to_rgb8();
    bytes
        .pixels_mut()
        .for_each(|p| p.0 = [255 - p.0[0], p.0[1], p.0[2]]);
    bytes.save(&img0).unwrap();
    let o = ok(&synth);
    assert!(
        stdout(&o).contains("1 fogged, 1 up to date"),
        "{}",
        stdout(&o)
    );
    assert_ne!(before, sha(&fogged), "re-fogged from the new image");
}

#[test]
fn malformed_disparities_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // An 8-bit PNG is not a KITTI disparity map (it would read 256 times too small).
    let gt8 = d.join("gt8.png");
    image::GrayImage::from_pixel(8, 4, image::Luma([40u8]))
        .save(&gt8)
        .unwrap();
    let pfm = d.join("p.pfm");
    write_pfm(&pfm, 8, 4, &[10.0; 32], 1);
    refused(
        &["eval", "--pred", s(&pfm), "--gt", s(&gt8)],
        &["gt8.png", "16-bit"],
        &[&gt8, &pfm],
    );
    let conv = d.join("c.pfm");
    refused(
        &["convert", s(&gt8), s(&conv)],
        &["gt8.png", "16-bit"],
        &[&gt8],
    );
    assert!(!conv.exists());
    // A 3-channel PF file is not a disparity map.
    let pf3 = d.join("rgb.pfm");
    write_pfm(&pf3, 8, 4, &[1.0; 96], 3);
    refused(
        &["eval", "--pred", s(&pfm), "--gt", s(&pf3)],
        &["rgb.pfm", "3-channel"],
        &[&pf3],
    );
    // Ground truth without one valid pixel (+inf everywhere).
    let zero = d.join("zero.pfm");
    write_pfm(&zero, 8, 4, &[f32::INFINITY; 32], 1);
    refused(
        &["eval", "--pred", s(&pfm), "--gt", s(&zero)],
        &["zero.pfm", "no valid pixel"],
        &[&zero],
    );
    // A disparity a KITTI PNG cannot hold is refused, not saturated.
    let big = d.join("big.pfm");
    write_pfm(&big, 8, 4, &[300.0; 32], 1);
    let png = d.join("big.png");
    refused(
        &["convert", s(&big), s(&png)],
        &["big.png", "300", "KITTI"],
        &[&big],
    );
    assert!(!png.exists());
    // Two predictions for one sample: which one was meant is not guessed.
    let fs = generate(d, "fs", 1);
    let pred = d.join("pred");
    sgm(&fs, &pred);
    ok(&[
        "convert",
        s(&pred.join("000000.pfm")),
        s(&pred.join("000000.npy")),
    ]);
    refused(
        &["eval", "--pred", s(&pred), "--root", s(&fs)],
        &["000000.pfm", "000000.npy"],
        &[],
    );
}

#[test]
fn empty_ground_truth_is_an_error_everywhere() {
    let dir = tempfile::tempdir().unwrap();
    let fs = generate(dir.path(), "fs", 2);
    let gt = left_gt(&fs, "000001");
    write_pfm(&gt, 96, 64, &[f32::INFINITY; 96 * 64], 1);
    let fog = dir.path().join("fog");
    refused(
        &synth_args(s(&fs), s(&fog), &[]),
        &["000001.pfm", "no valid pixel"],
        &[&gt],
    );
    assert!(
        !image_in(&fs, &fog, "left", "000001").exists(),
        "no white image written"
    );
    let dense = dir.path().join("dense");
    refused(
        &[
            "densify",
            "--root",
            s(&fs),
            "--out",
            s(&dense),
            "--method",
            "background",
        ],
        &["000001.pfm", "no valid pixel"],
        &[&gt],
    );
    let pred = dir.path().join("pred");
    sgm(&fs, &pred);
    refused(
        &["eval", "--pred", s(&pred), "--root", s(&fs)],
        &["000001.pfm", "no valid pixel"],
        &[&gt],
    );
}

#[test]
fn corrupted_weights_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let w = dir.path().join("student.cfd");
    let mut b = std::fs::read(repo().join("weights/cfdnet-tiny-flyingshapes/student.cfd")).unwrap();
    let mid = b.len() / 2;
    for x in &mut b[mid..mid + 4096] {
        *x ^= 0x5a;
    }
    std::fs::write(&w, &b).unwrap();
    let fs = generate(dir.path(), "fs", 1);
    let (l, r) = (
        left_image(&fs, "000000"),
        image_in(&fs, &fs, "right", "000000"),
    );
    let r = s(&r).to_string();
    let out = dir.path().join("d.pfm");
    let spec = format!("cfdnet:{}", s(&w));
    let args = [
        "predict",
        "--model",
        &spec,
        "--left",
        s(&l),
        "--right",
        &r,
        "--out",
        s(&out),
    ];
    refused(&args, &["student.cfd", "checksum"], &[&w]);
    assert!(!out.exists());
    // A file cut short, too.
    std::fs::write(&w, &b[..b.len() - 100]).unwrap();
    refused(&args, &["student.cfd"], &[&w]);
}

#[test]
fn absurd_parameters_are_bounded() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    refused(
        &["--threads", "100000", "models"],
        &["--threads", "100000"],
        &[],
    );
    let big = d.join("big");
    refused(
        &[
            "generate",
            "flyingshapes",
            "--out",
            s(&big),
            "--count",
            "1",
            "--size",
            "20000x20000",
        ],
        &["20000x20000", "too large"],
        &[],
    );
    assert!(!big.join("flyingshapes.json").exists());
    // Under an address-space limit, a size that would not fit is an error before allocating.
    let o = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v 3000000; exec '{}' generate flyingshapes --out '{}' --count 1 --size 9000x9000",
            bin().display(),
            s(&d.join("mem"))
        ))
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("memory") && e.contains("9000x9000"),
        "{e}"
    );
    let fs = generate(d, "fs", 1);
    refused(
        &synth_args(
            s(&fs),
            s(&d.join("fog")),
            &["--beta-profile", "noise:step=1e-9"],
        ),
        &["step must be at least"],
        &[],
    );
    // An airlight range that can leave [0, 1] fails before the first sample is written.
    let fog2 = d.join("fog2");
    refused(
        &synth_args(s(&fs), s(&fog2), &["--airlight-range", "0.5:2"]),
        &["airlight", "2"],
        &[],
    );
    assert!(temporaries(&fog2).is_empty() && !image_in(&fs, &fog2, "left", "000000").exists());
    // A FlyingShapes size no machine holds, in a benchmark config.
    let cfg = d.join("b.toml");
    std::fs::write(
        &cfg,
        "[[dataset]]\nname = \"fs\"\nflyingshapes = { count = 1, width = 100000, height = 100000 }\n[[condition]]\nname = \"clean\"\n[[model]]\nname = \"SGM\"\nspec = \"sgm\"\n",
    )
    .unwrap();
    refused(
        &["bench", s(&cfg), "--out", s(&d.join("b"))],
        &["100000x100000"],
        &[&cfg],
    );
    // --principal NaN is not "the default".
    let img = left_image(&fs, "000000");
    let gt = left_gt(&fs, "000000");
    let out = d.join("f.png");
    refused(
        &[
            "fog",
            "--left",
            s(&img),
            "--right",
            s(&img),
            "--disp-left",
            s(&gt),
            "--out-left",
            s(&out),
            "--out-right",
            s(&d.join("g.png")),
            "--visibility",
            "30",
            "--focal",
            "100",
            "--baseline",
            "0.1",
            "--principal",
            "nan,nan",
        ],
        &["--principal", "finite"],
        &[&img, &gt],
    );
    assert!(!out.exists());
}

#[test]
fn a_timed_out_command_model_is_stopped_with_its_children() {
    let dir = tempfile::tempdir().unwrap();
    let fs = generate(dir.path(), "fs", 1);
    let marker = dir.path().join("still-running");
    let spec = format!(
        "cmd[timeout=1]:sh -c 'sleep 3; touch {}' & wait",
        s(&marker)
    );
    refused(
        &[
            "predict",
            "--model",
            &spec,
            "--root",
            s(&fs),
            "--out",
            s(&dir.path().join("p")),
        ],
        &["timed out"],
        &[],
    );
    std::thread::sleep(std::time::Duration::from_secs(4));
    assert!(
        !marker.exists(),
        "the script's child kept running after the timeout"
    );
}

#[test]
fn a_file_size_limit_leaves_no_temporaries() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fs");
    let o = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -f 8; exec '{}' generate flyingshapes --out '{}' --count 2 --size 320x192",
            bin().display(),
            s(&out)
        ))
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && (e.contains("too large") || e.contains("File too large")),
        "{e}"
    );
    assert_eq!(temporaries(&out), Vec::<PathBuf>::new());
    // A temporary file left by a process that died (pid 0 never exists) goes at the next write.
    let fs = generate(dir.path(), "fs2", 1);
    let pred = dir.path().join("pred");
    std::fs::create_dir_all(&pred).unwrap();
    let stale = pred.join(".000000.pfm.tmp0-3");
    std::fs::write(&stale, b"partial").unwrap();
    sgm(&fs, &pred);
    assert!(!stale.exists());
}

#[test]
fn sample_names_with_newlines_resume() {
    let dir = tempfile::tempdir().unwrap();
    let fs = generate(dir.path(), "fs", 2);
    // Rename sample 000001 to a name with a newline, a comma and a quote in every folder.
    let odd = "a\nb,\"c";
    let mut renamed = 0;
    for sub in walk(&fs) {
        if sub.file_stem().is_some_and(|s| s == "000001") {
            let ext = sub.extension().unwrap().to_string_lossy().into_owned();
            std::fs::rename(&sub, sub.with_file_name(format!("{odd}.{ext}"))).unwrap();
            renamed += 1;
        }
    }
    assert!(renamed >= 4, "images and disparities renamed");
    let fog = dir.path().join("fog");
    let synth = synth_args(s(&fs), s(&fog), &[]);
    let o = ok(&synth);
    assert!(stdout(&o).contains("2 fogged"), "{}", stdout(&o));
    let o = ok(&synth);
    assert!(
        stdout(&o).contains("0 fogged, 2 up to date"),
        "{}",
        stdout(&o)
    );
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = vec![];
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}

#[test]
fn clean_errors_that_already_held() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let gt = d.join("gt.pfm");
    write_pfm(&gt, 8, 4, &[5.0; 32], 1);
    // A PFM cut short, and PNG bytes under a .pfm name.
    let cut = d.join("cut.pfm");
    std::fs::write(&cut, &std::fs::read(&gt).unwrap()[..40]).unwrap();
    refused(
        &["eval", "--pred", s(&cut), "--gt", s(&gt)],
        &["cut.pfm"],
        &[&cut, &gt],
    );
    let fake = d.join("fake.pfm");
    image::GrayImage::new(8, 4)
        .save_with_format(&fake, image::ImageFormat::Png)
        .unwrap();
    refused(
        &["eval", "--pred", s(&fake), "--gt", s(&gt)],
        &["fake.pfm"],
        &[&fake, &gt],
    );
    // A pickle that would run a command when unpickled by torch.load.
    let pth = d.join("evil.pth");
    let mut z =
        zip_with_pickle(b"\x80\x02cos\nsystem\nq\x00X\x05\x00\x00\x00touchq\x01\x85q\x02Rq\x03.");
    std::fs::write(&pth, std::mem::take(&mut z)).unwrap();
    let out = d.join("w.cfd");
    refused(
        &["convert-weights", s(&pth), s(&out)],
        &["evil.pth"],
        &[&pth],
    );
    assert!(!out.exists());
    // Zip members that declare gigabytes from a few compressed bytes: refused before
    // inflating, in a .pth and in a .npz (PixelAccurateDepth predictions).
    let deflate_zeros = [0x63, 0x60, 0x18, 0x05, 0x00, 0x00];
    let bomb = d.join("bomb.pth");
    std::fs::write(
        &bomb,
        zip_entry(b"archive/data.pkl", &deflate_zeros, 8, 0xffff_0000),
    )
    .unwrap();
    refused(
        &["convert-weights", s(&bomb), s(&out)],
        &["bomb.pth", "decompression bomb"],
        &[&bomb],
    );
    let npz = d.join("bomb.npz");
    std::fs::write(
        &npz,
        zip_entry(b"arr_0.npy", &deflate_zeros, 8, 0xffff_0000),
    )
    .unwrap();
    refused(
        &["eval", "--pred", s(&npz), "--gt", s(&gt)],
        &["bomb.npz", "decompression bomb"],
        &[&npz],
    );
}

/// A PyTorch-style zip (`archive/data.pkl`) holding `pickle`, stored.
fn zip_with_pickle(pickle: &[u8]) -> Vec<u8> {
    zip_entry(b"archive/data.pkl", pickle, 0, pickle.len() as u32)
}

/// A single-entry zip written by hand (no zip writer dependency): `payload` stored under
/// `method` (0 stored, 8 deflate), its uncompressed size declared as `declared`.
fn zip_entry(name: &[u8], payload: &[u8], method: u16, declared: u32) -> Vec<u8> {
    let crc = crc32(payload);
    let m = method.to_le_bytes();
    let sizes = |out: &mut Vec<u8>| {
        out.extend_from_slice(&crc.to_le_bytes());
        out.extend_from_slice(&(payload.len() as u32).to_le_bytes());
        out.extend_from_slice(&declared.to_le_bytes());
        out.extend_from_slice(&(name.len() as u16).to_le_bytes());
    };
    let mut out = vec![0x50, 0x4b, 0x03, 0x04, 20, 0, 0, 0, m[0], m[1], 0, 0, 0, 0];
    sizes(&mut out);
    out.extend_from_slice(&0u16.to_le_bytes());
    out.extend_from_slice(name);
    out.extend_from_slice(payload);
    let cd = out.len() as u32;
    out.extend_from_slice(&[
        0x50, 0x4b, 0x01, 0x02, 20, 0, 20, 0, 0, 0, m[0], m[1], 0, 0, 0, 0,
    ]);
    sizes(&mut out);
    out.extend_from_slice(&[0; 12]);
    out.extend_from_slice(&0u32.to_le_bytes());
    out.extend_from_slice(name);
    let cd_len = out.len() as u32 - cd;
    out.extend_from_slice(&[0x50, 0x4b, 0x05, 0x06, 0, 0, 0, 0, 1, 0, 1, 0]);
    out.extend_from_slice(&cd_len.to_le_bytes());
    out.extend_from_slice(&cd.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    out
}

fn crc32(b: &[u8]) -> u32 {
    let mut c = !0u32;
    for &x in b {
        c ^= u32::from(x);
        for _ in 0..8 {
            c = if c & 1 != 0 {
                (c >> 1) ^ 0xedb8_8320
            } else {
                c >> 1
            };
        }
    }
    !c
}

#[test]
fn bench_rescores_fog_when_the_dataset_changes() {
    let dir = tempfile::tempdir().unwrap();
    let fs = generate(dir.path(), "fs", 2);
    let cfg = dir.path().join("b.toml");
    std::fs::write(
        &cfg,
        format!("seed = 1\n[[dataset]]\nname = \"fs\"\nroot = {:?}\nprotocol = \"sceneflow\"\nmetrics = [\"epe\"]\nmax_disp = 24\n\
         [[condition]]\nname = \"clean\"\n[[condition]]\nname = \"fog\"\nfog = {{ visibility = 30 }}\n\
         [[model]]\nname = \"SGM\"\nspec = \"sgm:disp=24\"\n", s(&fs)),
    )
    .unwrap();
    let bench = |cache: &str| {
        let out = dir.path().join(format!("out-{cache}"));
        ok(&[
            "bench",
            s(&cfg),
            "--out",
            s(&out),
            "--cache",
            s(&dir.path().join(cache)),
        ]);
        std::fs::read_to_string(out.join("table.csv")).unwrap()
    };
    let first = bench("cache");
    // Sample 000001 becomes a copy of 000000: images and ground truth.
    for view in ["left", "right"] {
        std::fs::copy(
            image_in(&fs, &fs, view, "000000"),
            image_in(&fs, &fs, view, "000001"),
        )
        .unwrap();
        let gt = |id: &str| fs.join("disparity").join(view).join(format!("{id}.pfm"));
        std::fs::copy(gt("000000"), gt("000001")).unwrap();
    }
    let cached = bench("cache");
    let fresh = bench("fresh-cache");
    assert_ne!(first, cached, "the tables follow the new data");
    assert_eq!(
        cached, fresh,
        "a warm cache serves exactly what an empty one computes"
    );
}

/// SHA-256 of every file below `dir`, by path: the folder's whole content.
fn tree(dir: &Path) -> Vec<(PathBuf, String)> {
    let mut v: Vec<_> = walk(dir)
        .into_iter()
        .map(|p| {
            let h = sha(&p);
            (p, h)
        })
        .collect();
    v.sort();
    v
}

#[test]
fn aux_never_replaces_what_it_did_not_write() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let fs = generate(d, "fs", 1);
    let other = generate(d, "other", 1);
    let p = d.join("p");
    sgm(&fs, &p);
    let before = tree(&p);
    // Into another model's predictions: refused before anything is written.
    let q = d.join("q");
    let joint = |out: &Path, aux: &Path| {
        fails(&[
            "predict",
            "--model",
            "sdnet",
            "--root",
            s(&fs),
            "--out",
            s(out),
            "--aux",
            s(aux),
        ])
    };
    let e = joint(&q, &p);
    assert!(
        e.contains("--aux") && e.contains("000000.pfm") && e.contains("--overwrite"),
        "{e}"
    );
    assert_eq!(tree(&p), before, "the SGM maps are unchanged");
    assert!(
        !q.exists(),
        "a refused run leaves no --out folder or ledger"
    );
    // Onto another dataset's ground truth.
    let gt_dir = other.join("disparity/left");
    let gt = tree(&gt_dir);
    let e = joint(&q, &gt_dir);
    assert!(e.contains("000000.pfm") && e.contains("no record"), "{e}");
    assert_eq!(tree(&gt_dir), gt);
    assert!(!gt_dir.join("provenance.csv").exists());
    // --aux equal to --out: both write <id>.pfm.
    let r = d.join("r");
    let e = joint(&r, &r);
    assert!(e.contains("--aux") && e.contains("--out too"), "{e}");
    assert!(!r.exists());
    // One pair: the estimate named after the left image would be --out itself.
    let (l, rt) = (
        left_image(&fs, "000000"),
        image_in(&fs, &fs, "right", "000000"),
    );
    let pair = d.join("pair");
    let out = pair.join("000000.pfm");
    refused(
        &[
            "predict",
            "--model",
            "sdnet",
            "--left",
            s(&l),
            "--right",
            s(&rt),
            "--out",
            s(&out),
            "--aux",
            s(&pair),
        ],
        &["--aux", "000000.pfm", "--out"],
        &[&l, &rt],
    );
    assert!(!out.exists());
}

#[test]
fn synth_and_dehaze_never_write_into_another_dataset() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let fs = generate(d, "fs", 1);
    let other = generate(d, "other", 2);
    let before = tree(&other);
    let img = left_image(&other, "000000");
    refused(
        &synth_args(s(&fs), s(&other), &[]),
        &["000000.png", "not recorded", "--overwrite"],
        &[&img],
    );
    assert_eq!(tree(&other), before, "the other dataset is unchanged");
    let left = other.join(pass(&other)).join("left");
    refused(
        &["dehaze", "--root", s(&fs), "--out", s(&left)],
        &["000000.png", "--overwrite"],
        &[&img],
    );
    assert_eq!(tree(&other), before);
    // Their own folders are theirs to resume and redo.
    let fog = d.join("fog");
    ok(&synth_args(s(&fs), s(&fog), &[]));
    ok(&synth_args(s(&fs), s(&fog), &["--seed", "2"]));
    let dh = d.join("dehazed");
    ok(&["dehaze", "--root", s(&fog), "--out", s(&dh)]);
    ok(&["dehaze", "--root", s(&fog), "--out", s(&dh)]);
}

#[test]
fn a_failed_fit_keeps_the_earlier_fit() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let fs = generate(d, "fs", 2);
    let fog = d.join("fog");
    ok(&synth_args(s(&fs), s(&fog), &["--seed", "1"]));
    let fit = d.join("fit");
    ok(&[
        "fit-fog",
        "--root",
        s(&fog),
        "--clean-root",
        s(&fs),
        "--out",
        s(&fit),
    ]);
    let (csv, json) = (fit.join("fitted.csv"), fit.join("fitted.json"));
    assert!(std::fs::read_to_string(&csv).unwrap().contains(",ok\n"));
    // No clean image and no depth of its own: every image fails, nothing is rewritten.
    refused(
        &["fit-fog", "--root", s(&fog), "--out", s(&fit)],
        &["no image", "could be fitted", "fit"],
        &[&csv, &json],
    );
    // --out a file: named.
    refused(
        &[
            "fit-fog",
            "--root",
            s(&fog),
            "--clean-root",
            s(&fs),
            "--out",
            s(&csv),
        ],
        &["fitted.csv", "--out", "not one"],
        &[&csv, &json],
    );
    // An image fitted against itself determines no fog: failed, never `ok`.
    let own = d.join("own");
    refused(
        &[
            "fit-fog",
            "--root",
            s(&fs),
            "--clean-root",
            s(&fs),
            "--out",
            s(&own),
        ],
        &["edge of the searched range"],
        &[&left_image(&fs, "000000")],
    );
    assert!(!own.exists());
    // Some images failed: the rows are written, the exit status says so.
    let one = generate(d, "one", 1);
    let part = d.join("part");
    let o = Command::new(bin())
        .args([
            "fit-fog",
            "--root",
            s(&fog),
            "--clean-root",
            s(&one),
            "--out",
            s(&part),
        ])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = std::fs::read_to_string(part.join("fitted.csv")).unwrap();
    assert!(text.contains(",ok\n") && text.contains("failed:"), "{text}");
    assert!(part.join("fitted.json").is_file());
}

#[test]
fn truncated_jpegs_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let fs = generate(d, "fs", 1);
    let jpg = d.join("whole.jpg");
    image::open(left_image(&fs, "000000"))
        .unwrap()
        .to_rgb8()
        .save(&jpg)
        .unwrap();
    let b = std::fs::read(&jpg).unwrap();
    let cut = d.join("cut.jpg");
    std::fs::write(&cut, &b[..b.len() * 2 / 3]).unwrap();
    let out = d.join("o.png");
    refused(
        &["dehaze", s(&cut), s(&out)],
        &["cut.jpg", "truncated JPEG"],
        &[&cut],
    );
    let pfm = d.join("o.pfm");
    refused(
        &[
            "predict",
            "--model",
            "sgm:disp=24",
            "--left",
            s(&cut),
            "--right",
            s(&jpg),
            "--out",
            s(&pfm),
        ],
        &["cut.jpg", "truncated JPEG"],
        &[&cut, &jpg],
    );
    assert!(!out.exists() && !pfm.exists());
    // The whole file still reads.
    ok(&["dehaze", s(&jpg), s(&out)]);
}

#[test]
fn config_like_files_are_read_bounded() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let fs = generate(d, "fs", 1);
    let fog = d.join("fog");
    let synth_preset = |preset: String| {
        let mut a: Vec<String> = ["synth", "--root", s(&fs), "--out", s(&fog), "--preset"]
            .map(String::from)
            .to_vec();
        a.push(preset);
        a
    };
    let zero = synth_preset("fitted:/dev/zero".into());
    let zero: Vec<&str> = zero.iter().map(String::as_str).collect();
    refused(&zero, &["/dev/zero", "not a regular file"], &[]);
    refused(
        &["train", "--config", "/dev/zero", "--out", s(&d.join("t"))],
        &["/dev/zero", "not a regular file"],
        &[],
    );
    refused(
        &["bench", "/dev/zero", "--out", s(&d.join("b"))],
        &["/dev/zero", "not a regular file"],
        &[],
    );
    refused(
        &["info", s(&fs), "--split", "/dev/zero"],
        &["/dev/zero", "not a regular file"],
        &[],
    );
    // A FIFO nobody writes to is refused at once, not waited on.
    let fifo = d.join("fitted.fifo");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let args = synth_preset(format!("fitted:{}", s(&fifo)));
    let mut child = Command::new(bin())
        .args(&args)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t = std::time::Instant::now();
    let status = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break st;
        }
        if t.elapsed().as_secs() > 60 {
            child.kill().unwrap();
            panic!("synth blocked on a FIFO");
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    let mut e = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut e).unwrap();
    assert!(!status.success() && e.contains("not a regular file"), "{e}");
    // Fitted rows no fit can report (β past the searched range, black airlight).
    let fitted = d.join("fitted.csv");
    for row in ["5.53,0,0,0", "0.05,0,0,0", "1e-7,0.8,0.8,0.8"] {
        std::fs::write(
            &fitted,
            format!("beta,airlight_r,airlight_g,airlight_b\n{row}\n"),
        )
        .unwrap();
        let a = synth_preset(format!("fitted:{}", s(&fitted)));
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        refused(&a, &["fitted.csv", "line 2"], &[&fitted]);
    }
    assert!(!image_in(&fs, &fog, "left", "000000").exists());
}

#[test]
fn output_names_up_to_name_max_are_written() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let fs = generate(d, "fs", 1);
    let (l, r) = (
        left_image(&fs, "000000"),
        image_in(&fs, &fs, "right", "000000"),
    );
    // 255 bytes, the most a name may have; its temporary name must fit too.
    let out = d.join(format!("{}.pfm", "d".repeat(251)));
    ok(&[
        "predict",
        "--model",
        "sgm:disp=24",
        "--left",
        s(&l),
        "--right",
        s(&r),
        "--out",
        s(&out),
    ]);
    assert!(out.is_file());
    assert_eq!(temporaries(d), Vec::<PathBuf>::new());
}

#[test]
fn bench_checks_its_out_folder_before_running() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let fs = generate(d, "fs", 1);
    let cfg = d.join("b.toml");
    std::fs::write(
        &cfg,
        format!(
            "[[dataset]]\nname = \"fs\"\nroot = {:?}\nprotocol = \"sceneflow\"\nmax_disp = 24\n\
         [[condition]]\nname = \"clean\"\n[[model]]\nname = \"SGM\"\nspec = \"sgm:disp=24\"\n",
            s(&fs)
        ),
    )
    .unwrap();
    let file = d.join("results.txt");
    std::fs::write(&file, b"not a folder").unwrap();
    let cache = d.join("cache");
    refused(
        &["bench", s(&cfg), "--out", s(&file), "--cache", s(&cache)],
        &["--out", "results.txt", "not one"],
        &[&cfg, &file],
    );
    assert!(!cache.exists(), "nothing ran before the check");
}

#[test]
fn fog_estimates_are_scored_only_for_the_fog_they_were_made_for() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let fs = generate(d, "fs", 1);
    let fog = d.join("fog");
    let fogged = |vis: &str| {
        ok(&[
            "synth",
            "--root",
            s(&fs),
            "--out",
            s(&fog),
            "--visibility",
            vis,
            "--write-transmission",
        ])
    };
    fogged("30");
    let est = d.join("est");
    ok(&[
        "predict",
        "--model",
        "sdnet",
        "--root",
        s(&fog),
        "--out",
        s(&d.join("p")),
        "--aux",
        s(&est),
    ]);
    let eval = [
        "eval",
        "--protocol",
        "fog",
        "--pred",
        s(&est),
        "--root",
        s(&fog),
    ];
    ok(&eval);
    // The root fogged again: the estimates were made for the earlier fog.
    fogged("60");
    refused(&eval, &["000000.pfm", "other images"], &[]);
    // Values no transmission or airlight can take.
    let hand = d.join("hand");
    std::fs::create_dir_all(&hand).unwrap();
    write_pfm(&hand.join("000000.pfm"), 96, 64, &[-3.0; 96 * 64], 1);
    std::fs::write(hand.join("000000.json"), "{\"airlight\": [0.8, 0.8, 0.8]}").unwrap();
    let eval = [
        "eval",
        "--protocol",
        "fog",
        "--pred",
        s(&hand),
        "--root",
        s(&fog),
    ];
    refused(&eval, &["000000.pfm", "-3", "outside [0, 1]"], &[]);
    write_pfm(&hand.join("000000.pfm"), 96, 64, &[0.5; 96 * 64], 1);
    std::fs::write(hand.join("000000.json"), "{\"airlight\": [5, -1, 0.8]}").unwrap();
    refused(&eval, &["000000.json", "outside [0, 1]"], &[]);
}

#[test]
fn a_frame_without_its_right_view_is_an_error_not_a_gap() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("weather");
    let frame = |kind: &str, i: usize, ext: &str| {
        root.join(format!(
            "foggy/{kind}-half-size/2018-10-25-07-37-26_2018-10-25-07-40-0{i}-000.{ext}"
        ))
    };
    for i in 0..3 {
        for kind in ["left-image", "right-image"] {
            let p = frame(kind, i, "jpg");
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            image::RgbImage::from_fn(24, 12, |x, y| {
                image::Rgb([90, (x * 9) as u8, (y * 17) as u8])
            })
            .save(&p)
            .unwrap();
        }
        let p = frame("disparity-map", i, "png");
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_pixel(24, 12, image::Luma([2560]))
            .save(&p)
            .unwrap();
    }
    ok(&["info", s(&root)]);
    std::fs::remove_file(frame("right-image", 1, "jpg")).unwrap();
    let left = frame("left-image", 1, "jpg");
    for args in [
        vec!["info", s(&root)],
        vec![
            "fit-fog",
            "--root",
            s(&root),
            "--out",
            s(&dir.path().join("fit")),
        ],
    ] {
        refused(
            &args,
            &[
                "2018-10-25-07-40-01-000",
                "without its right frame",
                "right-image-half-size",
            ],
            &[&left],
        );
    }
    assert!(!dir.path().join("fit").exists());
}

#[test]
fn split_files_naming_unknown_samples_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let fs = generate(dir.path(), "fs", 2);
    let split = dir.path().join("split.txt");
    std::fs::write(&split, "000000\n000007\n").unwrap();
    refused(
        &["info", s(&fs), "--split", s(&split)],
        &["split.txt", "000007", "name no sample"],
        &[&split],
    );
    std::fs::write(&split, "000001\n").unwrap();
    ok(&["info", s(&fs), "--split", s(&split)]);
}

/// Copies the files below `from` to `to` (a dataset to spoil without touching the original).
fn copy_tree(from: &Path, to: &Path) {
    for f in walk(from) {
        let dst = to.join(f.strip_prefix(from).unwrap());
        std::fs::create_dir_all(dst.parent().unwrap()).unwrap();
        std::fs::copy(&f, &dst).unwrap();
    }
}

#[test]
fn garbage_calibration_is_reported_as_unreadable_not_missing() {
    let dir = tempfile::tempdir().unwrap();
    let k = dir.path().join("kitti2015");
    copy_tree(&samples().join("kitti2015/training"), &k.join("training"));
    let calib = k.join("training/calib_cam_to_cam/000046.txt");
    std::fs::write(&calib, "P_rect_02: not numbers at all\n").unwrap();
    let before = sha(&calib);
    let o = ok(&["info", s(&k)]);
    let out = stdout(&o);
    assert!(
        out.contains("calibration     0 of 1 (1 unreadable") && out.contains("000046.txt"),
        "{out}"
    );
    assert_eq!(sha(&calib), before);
}

#[test]
fn another_familys_weights_and_empty_device_names_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let fs = generate(d, "fs", 1);
    let (l, r) = (
        left_image(&fs, "000000"),
        image_in(&fs, &fs, "right", "000000"),
    );
    let sd = repo().join("weights/sdnet-tiny-flyingshapes/sdnet.cfd");
    let spec = format!("cfdnet:{}", s(&sd));
    let out = d.join("d.pfm");
    let e = refused(
        &[
            "predict",
            "--model",
            &spec,
            "--left",
            s(&l),
            "--right",
            s(&r),
            "--out",
            s(&out),
        ],
        &["sdnet.cfd", "a fogbench joint file, not cfdnet"],
        &[&sd],
    );
    assert!(!e.contains("convert-weights"), "a misleading hint: {e}");
    assert!(!out.exists());
    let cfg = d.join("c.toml");
    std::fs::write(
        &cfg,
        "stage = \"student-c\"\nsteps = 1\nbatch = 1\niters = 1\n[data]\ncount = 1\nwidth = 96\nheight = 64\n[augment]\ncrop = [64, 96]\n",
    )
    .unwrap();
    let run = d.join("run");
    refused(
        &[
            "train",
            "--config",
            s(&cfg),
            "--out",
            s(&run),
            "--devices",
            ",",
        ],
        &["devices", "empty device name"],
        &[&cfg],
    );
    assert!(!run.join("model.cfd").exists());
}

#[test]
fn data_files_given_by_path_must_be_regular_files() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let fs = generate(d, "fs", 1);
    let img = left_image(&fs, "000000");
    let fifo = d.join("pipe.pfm");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let out = d.join("o.png");
    // Each would grow without end (/dev/zero) or block forever (a FIFO) if read as a file.
    for args in [
        vec!["dehaze", "/dev/zero", s(&out)],
        vec!["convert", s(&fifo), s(&d.join("c.pfm"))],
        vec![
            "synth",
            "--root",
            s(&fs),
            "--out",
            s(&d.join("fog")),
            "--params-list",
            s(&fifo),
        ],
        vec!["convert-weights", "/dev/zero", s(&d.join("w.cfd"))],
        vec![
            "predict",
            "--model",
            "cfdnet:/dev/zero",
            "--left",
            s(&img),
            "--right",
            s(&img),
            "--out",
            s(&d.join("p.pfm")),
        ],
    ] {
        let mut child = Command::new(bin())
            .args(&args)
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let t = std::time::Instant::now();
        let status = loop {
            if let Some(st) = child.try_wait().unwrap() {
                break st;
            }
            if t.elapsed().as_secs() > 60 {
                child.kill().unwrap();
                panic!("fogbench {args:?} did not return");
            }
            std::thread::sleep(std::time::Duration::from_millis(50));
        };
        let mut e = String::new();
        std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut e).unwrap();
        assert!(
            !status.success() && e.contains("not a regular file"),
            "fogbench {args:?}:\n{e}"
        );
    }
    assert!(!out.exists());
}

#[test]
fn a_run_is_not_resumed_after_its_fitted_fog_changed() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let fitted = d.join("fitted.csv");
    let rows = |beta: &str| {
        format!(
            "id,beta,beta_se,visibility_m,airlight_r,airlight_g,airlight_b,pixels,rms,method,status\n\
             a,{beta},0.001,60,0.8,0.8,0.8,100,0.01,with-clean,ok\n"
        )
    };
    std::fs::write(&fitted, rows("0.05")).unwrap();
    let cfg = d.join("c.toml");
    std::fs::write(
        &cfg,
        format!(
            "stage = \"student-c\"\nsteps = 2\nbatch = 1\niters = 1\ncheckpoint_every = 1\n\
             [data]\ncount = 1\nwidth = 96\nheight = 64\n[augment]\ncrop = [64, 96]\n\
             [fog]\npreset = \"fitted:{}\"\n",
            s(&fitted)
        ),
    )
    .unwrap();
    let run = d.join("run");
    ok(&["train", "--config", s(&cfg), "--out", s(&run)]);
    std::fs::write(&fitted, rows("0.08")).unwrap();
    let ck = run.join("checkpoint.cfd");
    refused(
        &["train", "--config", s(&cfg), "--out", s(&run), "--resume"],
        &["checkpoint.cfd", "different config"],
        &[&ck, &cfg, &fitted],
    );
}
