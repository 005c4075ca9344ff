//! Learned dehazers end to end: `train` with `network = "aod-net"` / `"ffa-net"` (validation,
//! best weights, curves), `dehaze --model aod:W`, `predict --model aod:W+MODEL`, and their
//! errors. (That the composition hands MODEL exactly the dehazed views is a test of
//! `crates/dehaze`.)

mod common;
use common::*;
use std::path::Path;

const CFG: &str = r#"
steps = 6
batch = 2
seed = 3
checkpoint_every = 4
[data]
count = 3
width = 64
height = 48
seed = 5
[augment]
crop = [32, 32]
[fog]
visibility = "20:60"
[validate]
every = 3
[validate.data]
count = 2
width = 64
height = 48
seed = 77
"#;

/// `eval --protocol dehaze` of `dehazed` against `clean`: its output and its JSON report.
fn score_dehazed(dir: &Path, dehazed: &Path, clean: &Path) -> (std::process::Output, String) {
    let j = dir.join("q.json");
    let args = [
        "eval",
        "--protocol",
        "dehaze",
        "--pred",
        s(dehazed),
        "--root",
        s(clean),
        "--json",
        s(&j),
    ];
    let o = ok(&args);
    (o, std::fs::read_to_string(&j).unwrap())
}

#[test]
fn aod_net_trains_dehazes_and_composes_with_a_stereo_model() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("aod.toml");
    std::fs::write(&cfg, format!("network = \"aod-net\"\n{CFG}")).unwrap();
    let out = dir.path().join("aod");
    let o = ok(&["train", "--config", s(&cfg), "--out", s(&out)]);
    let text = stdout(&o);
    assert!(
        text.contains("trained aod-net (6 steps") && text.contains("best validation at step"),
        "{text}"
    );
    let log = std::fs::read_to_string(out.join("log.csv")).unwrap();
    let header = log.lines().next().unwrap();
    assert_eq!(header, "step,lr,total,l1,mse,psnr,val_psnr,val_ssim,ms");
    // Steps 3 and 6 validated: PSNR in dB and SSIM at most 1.
    for l in log
        .lines()
        .filter(|l| l.starts_with("3,") || l.starts_with("6,"))
    {
        let f: Vec<f64> = l
            .split(',')
            .map(|x| x.parse().unwrap_or(f64::NAN))
            .collect();
        assert!(
            f[6] > 0.0 && f[6] < 60.0 && f[7] > -1.0 && f[7] <= 1.0,
            "{l}"
        );
    }
    for f in ["model.cfd", "best.cfd", "checkpoint.cfd", "training.png"] {
        assert!(out.join(f).is_file(), "{f}");
    }

    // One pair, dehazed view by view, then SGM; and the composition in one model.
    let fs = dir.path().join("fs");
    ok(&[
        "generate",
        "flyingshapes",
        "--out",
        s(&fs),
        "--count",
        "1",
        "--size",
        "64x48",
        "--seed",
        "9",
    ]);
    let (l, r) = (
        fs.join("RGB_cleanpass/left/000000.png"),
        fs.join("RGB_cleanpass/right/000000.png"),
    );
    let w = format!("aod:{}", s(&out.join("model.cfd")));
    let (dl, dr) = (dir.path().join("dl.png"), dir.path().join("dr.png"));
    ok(&["dehaze", "--model", &w, s(&l), s(&dl)]);
    ok(&["dehaze", "--model", &w, s(&r), s(&dr)]);
    let img = stereo_io::read_image(&dl).unwrap();
    assert_eq!((img.width, img.height, img.channels), (64, 48, 3));
    let b = dir.path().join("b.pfm");
    let composed = format!("{w}+sgm:disp=16");
    ok(&[
        "predict",
        "--model",
        &composed,
        "--left",
        s(&l),
        "--right",
        s(&r),
        "--out",
        s(&b),
    ]);
    let d = stereo_io::read_disparity(&b, None).unwrap();
    assert_eq!((d.width, d.height), (64, 48));

    // A dataset's left views dehazed and scored against the clean ones: PSNR and SSIM of the
    // files as `metrics` computes them.
    let dd = dir.path().join("dehazed");
    ok(&["dehaze", "--model", &w, "--root", s(&fs), "--out", s(&dd)]);
    let (o, json) = score_dehazed(dir.path(), &dd, &fs);
    let (got, clean) = (
        stereo_io::read_image(&dd.join("000000.png")).unwrap(),
        stereo_io::read_image(&l).unwrap(),
    );
    let want = metrics::quality::psnr(&got, &clean).unwrap();
    assert!(
        json.contains(&format!("\"psnr\": {want}")),
        "{json} vs {want}"
    );
    assert!(stdout(&o).contains("| 1 |"), "{}", stdout(&o));
    let e = fails(&[
        "dehaze",
        "--model",
        &w,
        "--root",
        s(&fs),
        "--out",
        s(&fs.join("x")),
    ]);
    assert!(e.contains("inside --root"), "{e}");

    // The wrong kind of weights, and a dehazer with no stereo model after it.
    let e = fails(&[
        "dehaze",
        "--model",
        &format!("ffa:{}", s(&out.join("model.cfd"))),
        s(&l),
        s(&dl),
    ]);
    assert!(e.contains("holds aod-net, not ffa-net"), "{e}");
    let e = fails(&[
        "predict",
        "--model",
        &w,
        "--left",
        s(&l),
        "--right",
        s(&r),
        "--out",
        s(&b),
    ]);
    assert!(e.contains("aod:WEIGHTS+MODEL"), "{e}");
}

/// Writes `network = "ffa-net"`, the shared settings and `model` as `dir/ffa.toml`, then runs
/// `train` on it: its output, or its error when `fail`.
fn train_ffa(dir: &Path, model: &str, steps: usize, fail: bool) -> String {
    let cfg = dir.join("ffa.toml");
    let text = format!("network = \"ffa-net\"\n{CFG}\n[model]\n{model}\n")
        .replace("steps = 6", &format!("steps = {steps}"));
    std::fs::write(&cfg, text).unwrap();
    let out = dir.join("o");
    let args = ["train", "--config", s(&cfg), "--out", s(&out)];
    if fail {
        fails(&args)
    } else {
        stdout(&ok(&args))
    }
}

#[test]
fn ffa_net_config_mistakes_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let e = train_ffa(dir.path(), "preset = \"aod-net\"", 6, true);
    assert!(
        e.contains("ffa.toml") && e.contains("is not a ffa-net"),
        "{e}"
    );
    let e = train_ffa(dir.path(), "preset = \"ffa-tiny\"\nblocks = 0", 6, true);
    assert!(e.contains("ffa.toml") && e.contains("blocks = 0"), "{e}");
    // A tiny FFA-Net trains two steps.
    let o = train_ffa(dir.path(), "preset = \"ffa-tiny\"\nblocks = 1", 2, false);
    assert!(o.contains("trained ffa-net (2 steps"), "{o}");
}

/// `fogbench bench` scores the dehazing of every model with a dehazing stage: PSNR / SSIM of its
/// dehazed left views, the same as dehazing the fogged images and `eval --protocol dehaze`.
#[test]
fn bench_reports_dehazing_quality() {
    let dir = tempfile::tempdir().unwrap();
    let fs = dir.path().join("fs");
    ok(&[
        "generate",
        "flyingshapes",
        "--out",
        s(&fs),
        "--count",
        "2",
        "--size",
        "64x48",
        "--seed",
        "3",
    ]);
    let cfg = dir.path().join("b.toml");
    std::fs::write(
        &cfg,
        format!(
            "title = \"d\"\n[[dataset]]\nname = \"fs\"\nroot = \"{}\"\nprotocol = \"sceneflow\"\n\
             [[condition]]\nname = \"clean\"\n[[condition]]\nname = \"fog\"\nfog = {{ visibility = 30 }}\n\
             [[model]]\nname = \"SGM\"\nspec = \"sgm:disp=16\"\n\
             [[model]]\nname = \"DCP+SGM\"\nspec = \"dcp+sgm:disp=16\"\n",
            s(&fs)
        ),
    )
    .unwrap();
    let (out, cache) = (dir.path().join("o"), dir.path().join("c"));
    ok(&["bench", s(&cfg), "--out", s(&out), "--cache", s(&cache)]);
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    let section = report
        .split("## Dehazing quality")
        .nth(1)
        .expect("a dehazing section")
        .split("\n## ")
        .next()
        .unwrap();
    let row = section
        .lines()
        .find(|l| l.starts_with("| DCP+SGM |"))
        .expect("DCP row");
    assert!(
        !section.lines().any(|l| l.starts_with("| SGM |")),
        "{section}"
    );
    let psnr: f64 = row
        .split('|')
        .nth(2)
        .unwrap()
        .split('/')
        .next()
        .unwrap()
        .trim()
        .parse()
        .unwrap();
    // The same from the fogged copy in the cache, through the CLI (8-bit PNGs in between).
    let fogdir = std::fs::read_dir(cache.join("fog"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.join("calib.txt").exists() || p.is_dir())
        .unwrap();
    let dd = dir.path().join("dcp");
    ok(&["dehaze", "--root", s(&fogdir), "--out", s(&dd)]);
    let (_, json) = score_dehazed(dir.path(), &dd, &fs);
    let want: f64 = json
        .split("\"psnr\": ")
        .nth(1)
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((psnr - want).abs() < 0.05, "bench {psnr} vs eval {want}");
}
