//! Training runs at a small size: reproducibility from the seed, exact resume, config errors,
//! every stage trains, and a single FlyingShapes pair is overfitted below 1 px.

use cfdnet::train::{Start, StepLog, Trainer};
use std::path::Path;

fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const BASE: &str = r#"
batch = 1
seed = 3
iters = 3
checkpoint_every = 4
[model]
preset = "tiny"
[data]
count = 6
width = 96
height = 64
[augment]
crop = [48, 96]
[fog]
visibility = "20:60"
"#;

fn run(cfg: &Path, out: &Path, resume: bool, stop: Option<usize>) -> Vec<StepLog> {
    let t = Trainer::new(cfg, out, &[]).unwrap();
    let mut logs = vec![];
    let start = if resume { Start::Resume } else { Start::Fresh };
    t.run(start, stop, &mut |l| logs.push(l.clone())).unwrap();
    logs
}

/// (step, total, disp_clean, disp_fog, dist, cont) of each step.
type Losses = Vec<(
    usize,
    f32,
    Option<f32>,
    Option<f32>,
    Option<f32>,
    Option<f32>,
)>;

fn losses(l: &[StepLog]) -> Losses {
    l.iter()
        .map(|s| {
            (
                s.step,
                s.total,
                s.get("disp_clean"),
                s.get("disp_fog"),
                s.get("dist"),
                s.get("cont"),
            )
        })
        .collect()
}

fn log_losses(path: &Path) -> Vec<String> {
    // Every column but the timing.
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.rsplit_once(',').unwrap().0.to_string())
        .collect()
}

#[test]
fn same_seed_same_first_20_losses_and_resume_continues_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = write(
        dir.path(),
        "c.toml",
        &format!("stage = \"student-cont\"\nsteps = 20\n{BASE}"),
    );
    let a = run(&cfg, &dir.path().join("a"), false, None);
    let b = run(&cfg, &dir.path().join("b"), false, None);
    assert_eq!(a.len(), 20);
    assert_eq!(losses(&a), losses(&b));
    assert!(
        a.iter()
            .all(|s| s.get("cont").is_some() && s.get("dist").is_none())
    );
    // Interrupted after 7 steps (checkpoint at 4 and at the interruption), then resumed.
    let c_out = dir.path().join("c");
    let first = run(&cfg, &c_out, false, Some(7));
    assert_eq!(first.len(), 7);
    assert!(
        !c_out.join("model.cfd").exists(),
        "no final weights before the end"
    );
    let rest = run(&cfg, &c_out, true, None);
    assert_eq!(rest.first().unwrap().step, 8);
    let joined: Vec<StepLog> = first.into_iter().chain(rest).collect();
    assert_eq!(losses(&joined), losses(&a));
    assert_eq!(
        log_losses(&c_out.join("log.csv")),
        log_losses(&dir.path().join("a/log.csv"))
    );
    // The exported weights are identical too.
    let same = |x: &Path, y: &Path| std::fs::read(x).unwrap() == std::fs::read(y).unwrap();
    assert!(same(
        &c_out.join("model.cfd"),
        &dir.path().join("a/model.cfd")
    ));
    assert!(same(
        &dir.path().join("b/model.cfd"),
        &dir.path().join("a/model.cfd")
    ));
}

#[test]
fn config_mistakes_are_errors_naming_file_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let cases = [
        (
            "stage = \"student-c\"\nstepz = 3\n",
            "unknown field `stepz`",
        ),
        ("stage = \"pupil\"\n", "stage = \"pupil\""),
        (
            "stage = \"student-c\"\n[model]\nhiden_dims = [8]\n",
            "unknown key model.hiden_dims",
        ),
        (
            "stage = \"student-c\"\n[model]\npreset = \"huge\"\n",
            "model.preset = \"huge\"",
        ),
        ("stage = \"student-dist\"\n", "give teacher"),
        (
            "stage = \"student-c\"\n[optim]\nschedule = \"warm\"\n",
            "unknown variant `warm`",
        ),
        (
            "stage = \"student-c\"\n[augment]\ncrop = [50, 96]\n",
            "multiple of 8",
        ),
        (
            "stage = \"student-c\"\n[fog]\nvisibility = 30\nbeta = 0.1\n",
            "beta or visibility",
        ),
    ];
    for (text, want) in cases {
        let p = write(dir.path(), "bad.toml", text);
        let msg = match Trainer::new(&p, &out, &[]) {
            Err(e) => e.to_string(),
            Ok(t) => t
                .run(Start::Fresh, Some(1), &mut |_| {})
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default(),
        };
        assert!(msg.contains(want), "{text:?}: {msg}");
        if !want.contains("beta") {
            assert!(
                msg.contains("bad.toml"),
                "{text:?} should name the file: {msg}"
            );
        }
    }
    // A foggy stage without fog.
    let p = write(
        dir.path(),
        "nofog.toml",
        "stage = \"student-f\"\nsteps = 1\n[data]\ncount = 1\nwidth = 96\nheight = 64\n[augment]\ncrop = [48, 96]\n",
    );
    let e = Trainer::new(&p, &out, &[])
        .unwrap()
        .run(Start::Fresh, None, &mut |_| {})
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("[fog]"), "{e}");
}

#[test]
fn teacher_and_every_student_variant_train_from_a_config() {
    let dir = tempfile::tempdir().unwrap();
    let t_cfg = write(
        dir.path(),
        "t.toml",
        &format!("stage = \"teacher\"\nsteps = 2\n{BASE}"),
    );
    let t = run(&t_cfg, &dir.path().join("teacher"), false, None);
    assert!(
        t.iter()
            .all(|s| s.total.is_finite() && s.get("disp_clean").is_none())
    );
    let meta = cfdnet::checkpoint::read_meta(&dir.path().join("teacher/model.cfd")).unwrap();
    assert_eq!(
        (meta.kind, meta.step),
        (cfdnet::checkpoint::Kind::Teacher, 2)
    );
    for stage in [
        "student-c",
        "student-f",
        "student-mix",
        "student-dist",
        "student-cont",
        "student-dist-cont",
        "raft-stereo",
    ] {
        let text =
            format!("stage = \"{stage}\"\nsteps = 1\nteacher = \"teacher/model.cfd\"\n{BASE}");
        let cfg = write(dir.path(), &format!("{stage}.toml"), &text);
        let l = run(&cfg, &dir.path().join(stage), false, None);
        let s = &l[0];
        let has = |x: Option<f32>| x.is_some_and(f32::is_finite);
        let (disp_clean, disp_fog, dist, cont) = (
            s.get("disp_clean"),
            s.get("disp_fog"),
            s.get("dist"),
            s.get("cont"),
        );
        let want = match stage {
            "student-c" | "raft-stereo" => (true, false, false, false),
            "student-f" => (false, true, false, false),
            "student-mix" => (true, true, false, false),
            "student-dist" => (true, true, true, false),
            "student-cont" => (true, true, false, true),
            _ => (true, true, true, true),
        };
        assert_eq!(
            (has(disp_clean), has(disp_fog), has(dist), has(cont)),
            want,
            "{stage}"
        );
        let sum = disp_clean.unwrap_or(0.0)
            + disp_fog.unwrap_or(0.0)
            + 0.1 * dist.unwrap_or(0.0)
            + 0.1 * cont.unwrap_or(0.0);
        assert!(
            (sum - s.total).abs() < 1e-3 * s.total.abs().max(1.0),
            "{stage}: {sum} vs {}",
            s.total
        );
    }
}

/// Overfitting one 48×96 crop of one FlyingShapes scene: the last iteration's EPE falls below
/// 1 px within 300 steps (no augmentation, clean pairs, lr 1e-3 constant).
#[test]
fn overfits_one_flyingshapes_pair_below_one_pixel() {
    let dir = tempfile::tempdir().unwrap();
    let text = r#"
stage = "student-c"
steps = 300
batch = 1
seed = 1
iters = 4
checkpoint_every = 1000
[model]
preset = "tiny"
[optim]
lr = 1e-3
schedule = "constant"
[data]
count = 1
width = 96
height = 48
[augment]
crop = [48, 96]
jitter = 0.0
"#;
    let cfg = write(dir.path(), "o.toml", text);
    let t = Trainer::new(&cfg, &dir.path().join("o"), &[]).unwrap();
    let mut first_below = None;
    let mut epes = vec![];
    t.run(Start::Fresh, None, &mut |l| {
        let epe = l.get("epe").unwrap();
        epes.push(epe);
        if epe < 1.0 && first_below.is_none() {
            first_below = Some(l.step);
        }
    })
    .unwrap();
    let tail: f32 = epes[epes.len() - 10..].iter().sum::<f32>() / 10.0;
    println!(
        "EPE first {:.2}, below 1 px at step {first_below:?}, mean of last 10 {tail:.3}",
        epes[0]
    );
    assert!(epes[0] > 2.0, "the untrained network should be far off");
    assert!(tail < 1.0, "EPE of the last 10 steps {tail}");
}

/// `[validate]`: scores at every `every` steps and at the end, `best.cfd` of the best one,
/// `training.png`, the same after an interruption, and the clean score equal to an independent
/// evaluation of the final weights.
#[test]
fn validation_scores_the_held_out_set_and_keeps_the_best_step() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!(
        "stage = \"student-mix\"\nsteps = 7\n{BASE}\n[validate]\nevery = 3\niters = 2\n\
         [validate.data]\ncount = 2\nwidth = 64\nheight = 48\nseed = 99\n"
    );
    let cfg = write(dir.path(), "v.toml", &text);
    let out = dir.path().join("v");
    let t = Trainer::new(&cfg, &out, &[]).unwrap();
    let mut logs = vec![];
    let s = t
        .run(Start::Fresh, None, &mut |l| logs.push(l.clone()))
        .unwrap();
    let validated: Vec<usize> = logs
        .iter()
        .filter(|l| l.validated())
        .map(|l| l.step)
        .collect();
    assert_eq!(validated, vec![3, 6, 7]);
    let key = |l: &StepLog| (l.get("val_epe_clean").unwrap() + l.get("val_epe_fog").unwrap()) / 2.0;
    let best = logs
        .iter()
        .filter(|l| l.validated())
        .min_by(|a, b| key(a).total_cmp(&key(b)))
        .unwrap();
    let (best_step, best_scores) = s.best.clone().unwrap();
    assert_eq!((best_step, &best_scores), (best.step, &best.val));
    assert!(
        best.get("val_bad3_fog")
            .is_some_and(|b| (0.0..=100.0).contains(&b))
    );
    let meta = cfdnet::checkpoint::read_meta(&out.join("best.cfd")).unwrap();
    assert_eq!(meta.step, best_step);
    assert!(
        std::fs::read(out.join("training.png"))
            .unwrap()
            .starts_with(b"\x89PNG")
    );

    // Independently: the final weights on the two clean held-out scenes, 2 iterations.
    let m = cfdnet::inference::NetMatcher::open("m", &out.join("model.cfd"), Some(2), "cpu", true)
        .unwrap();
    let scene = flyingshapes::scene::SceneConfig::for_size(64, 48);
    let (mut sum, mut n) = (0.0f64, 0usize);
    for i in 0..2 {
        let p = flyingshapes::render_pair(&scene, 99, i);
        let d =
            matcher::Matcher::predict(&m, &matcher::StereoInput::new(&p.left, &p.right)).unwrap();
        for (a, g) in d.data.iter().zip(&p.disp_left.data) {
            sum += f64::from((a - g).abs());
            n += 1;
        }
    }
    let clean = logs.last().unwrap().get("val_epe_clean").unwrap();
    assert!(
        ((sum / n as f64) as f32 - clean).abs() < 1e-4,
        "{clean} vs {}",
        sum / n as f64
    );

    // Interrupted after 6 steps and resumed: the same best step and scores (those of steps 3
    // and 6 read back from the log).
    let out2 = dir.path().join("v2");
    let t2 = Trainer::new(&cfg, &out2, &[]).unwrap();
    t2.run(Start::Fresh, Some(6), &mut |_| {}).unwrap();
    let s2 = t2.run(Start::Resume, None, &mut |_| {}).unwrap();
    assert_eq!(s2.best, s.best);
}
