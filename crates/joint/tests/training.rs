//! SDNet and SSMDNet on the shared loop at a small size: a single FlyingShapes pair is
//! overfitted below 1 px while the transmission error falls, and configs they cannot train on
//! are refused with the file named.

use joint::train::Trainer;
use std::path::Path;
use train::Start;

fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const ONE_PAIR: &str = r#"
network = "sdnet"
steps = 250
batch = 1
seed = 1
checkpoint_every = 1000
[model]
preset = "sdnet-tiny"
[optim]
lr = 1e-3
schedule = "constant"
[data]
count = 1
width = 128
height = 64
[augment]
crop = [64, 128]
jitter = 0.0
[fog]
visibility = 40.0
"#;

/// One 64×128 scene under fixed fog: the full-resolution EPE of the last 10 steps falls below
/// 1 px, and the transmission error to a fraction of its start.
fn overfit(network: &str) {
    let dir = tempfile::tempdir().unwrap();
    let text = ONE_PAIR.replace("sdnet", network);
    let cfg = write(dir.path(), "o.toml", &text);
    let t = Trainer::new(&cfg, &dir.path().join("o"), &[]).unwrap();
    let (mut epes, mut trans) = (vec![], vec![]);
    t.run(Start::Fresh, None, &mut |l| {
        epes.push(l.get("epe").unwrap());
        trans.push(l.get("trans").unwrap());
    })
    .unwrap();
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
    let (epe_tail, t_tail) = (
        mean(&epes[epes.len() - 10..]),
        mean(&trans[trans.len() - 10..]),
    );
    println!(
        "{network}: EPE first {:.2}, last 10 {epe_tail:.3}; transmission L1 first {:.3}, last 10 {t_tail:.4}",
        epes[0], trans[0]
    );
    assert!(epes[0] > 2.0, "the untrained network should be far off");
    assert!(epe_tail < 1.0, "EPE of the last 10 steps {epe_tail}");
    assert!(
        t_tail < 0.3 * trans[0],
        "transmission L1 {} → {t_tail}",
        trans[0]
    );
}

#[test]
fn configs_it_cannot_train_on_are_refused_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let no_fog = ONE_PAIR.replace("[fog]\nvisibility = 40.0\n", "");
    let cfg = write(dir.path(), "nofog.toml", &no_fog);
    let e = Trainer::new(&cfg, &out, &[]).err().unwrap().to_string();
    assert!(e.contains("nofog.toml") && e.contains("[fog]"), "{e}");
    let odd = ONE_PAIR.replace("crop = [64, 128]", "crop = [48, 128]");
    let cfg = write(dir.path(), "crop.toml", &odd);
    let e = Trainer::new(&cfg, &out, &[]).err().unwrap().to_string();
    assert!(
        e.contains("crop.toml") && e.contains("multiples of 64"),
        "{e}"
    );
    let cfg = write(dir.path(), "p.toml", ONE_PAIR);
    let e = Trainer::new(&cfg, &out, &["model.preset=\"ffa-tiny\"".into()])
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("p.toml") && e.contains("sdnet-tiny"), "{e}");
    let e = Trainer::new(&cfg, &out, &["model.widths=[8,16]".into()])
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("p.toml") && e.contains("widths"), "{e}");
}

#[test]
fn sdnet_overfits_one_foggy_flyingshapes_pair_below_one_pixel() {
    overfit("sdnet");
}

#[test]
fn ssmdnet_overfits_one_foggy_flyingshapes_pair_below_one_pixel() {
    overfit("ssmdnet");
}
