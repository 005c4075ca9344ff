//! SDNet, SSMDNet and FoggyStereo on the shared loop at a small size: a single FlyingShapes pair
//! is overfitted below 1 px while the fog estimate's error (transmission, or FoggyStereo's render
//! term) falls, and configs they cannot train on are refused with the file named.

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

/// The overfit runs one at a time: the backend's random generator is shared by the threads of
/// this test binary, so runs in parallel would interleave their weight draws and each run's
/// start would depend on the others' timing.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// One 64×128 scene under fixed fog: the full-resolution EPE of the last 10 steps falls below
/// 1 px, and the fog term `fog` (a column of the log) below `ratio` of its start.
fn overfit(network: &str, fog: &str, ratio: f32) {
    let _serial = ONE_AT_A_TIME
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    let dir = tempfile::tempdir().unwrap();
    let text = ONE_PAIR.replace("sdnet", network);
    let cfg = write(dir.path(), "o.toml", &text);
    let t = Trainer::new(&cfg, &dir.path().join("o"), &[]).unwrap();
    let (mut epes, mut trans) = (vec![], vec![]);
    t.run(Start::Fresh, None, &mut |l| {
        epes.push(l.get("epe").unwrap());
        trans.push(l.get(fog).unwrap());
    })
    .unwrap();
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
    let (epe_tail, t_tail) = (
        mean(&epes[epes.len() - 10..]),
        mean(&trans[trans.len() - 10..]),
    );
    println!(
        "{network}: EPE first {:.2}, last 10 {epe_tail:.3}; {fog} L1 first {:.3}, last 10 {t_tail:.4}",
        epes[0], trans[0]
    );
    assert!(epes[0] > 2.0, "the untrained network should be far off");
    assert!(epe_tail < 1.0, "EPE of the last 10 steps {epe_tail}");
    assert!(
        t_tail < ratio * trans[0],
        "{fog} L1 {} → {t_tail}",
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
    overfit("sdnet", "trans", 0.3);
}

#[test]
fn ssmdnet_overfits_one_foggy_flyingshapes_pair_below_one_pixel() {
    overfit("ssmdnet", "trans", 0.3);
}

#[test]
fn foggystereo_overfits_one_foggy_flyingshapes_pair_below_one_pixel() {
    // Its render term falls by about half in these 250 steps (1.41 → 0.70 here): it teaches
    // the extinction and airlight, which one pair under one fog pins down only loosely.
    overfit("foggystereo", "render", 0.6);
}

#[test]
fn a_loss_of_another_network_is_refused_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let text = ONE_PAIR.replace("sdnet", "foggystereo") + "[loss]\nrehaze = 1.0\n";
    let cfg = write(dir.path(), "l.toml", &text);
    let e = Trainer::new(&cfg, &dir.path().join("o"), &[])
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("l.toml") && e.contains("rehaze"), "{e}");
    // FoggyStereo's halvings need multiples of 32, not SDNet's 64.
    let text = ONE_PAIR
        .replace("sdnet", "foggystereo")
        .replace("crop = [64, 128]", "crop = [32, 96]");
    let cfg = write(dir.path(), "c.toml", &text);
    assert!(Trainer::new(&cfg, &dir.path().join("o"), &[]).is_ok());
}
