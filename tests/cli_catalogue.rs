//! The model catalogue from the command line: the two places that used to pick models by a
//! list of their own (`dehaze --model` ignored shipped names; `predict --device` refused bare
//! shipped networks), and `fogbench models` printing every model the catalogue holds.

mod common;
use common::*;

#[test]
fn dehaze_takes_shipped_dehazer_names_as_every_model_spec_does() {
    let dir = tempfile::tempdir().unwrap();
    generate_flyingshapes(&dir.path().join("fs"), 1, "64x48", 3);
    let input = walk(&dir.path().join("fs"))
        .into_iter()
        .find(|p| {
            p.to_string_lossy().contains("RGB_cleanpass")
                && p.extension().is_some_and(|e| e == "png")
        })
        .expect("a FlyingShapes view");
    let (by_name, by_file) = (dir.path().join("name.png"), dir.path().join("file.png"));
    let shipped = repo().join("weights/ffa-tiny-flyingshapes/ffa.cfd");
    ok(&["dehaze", "--model", "ffa:tiny", s(&input), s(&by_name)]);
    ok(&[
        "dehaze",
        "--model",
        &format!("ffa:{},device=cpu", s(&shipped)),
        s(&input),
        s(&by_file),
    ]);
    assert_eq!(
        std::fs::read(&by_name).unwrap(),
        std::fs::read(&by_file).unwrap(),
        "ffa:tiny is the shipped file"
    );
    let e = fails(&[
        "dehaze",
        "--model",
        "ffa:tiny,iters=3",
        s(&input),
        s(&by_name),
    ]);
    assert!(e.contains("iters"), "{e}");
    let e = fails(&["dehaze", "--model", "sgm", s(&input), s(&by_name)]);
    assert!(e.contains("not a dehazing stage"), "{e}");
}

fn walk(d: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut out = vec![];
    for e in std::fs::read_dir(d).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out.sort();
    out
}

#[test]
fn predict_device_moves_a_bare_shipped_network() {
    let dir = tempfile::tempdir().unwrap();
    let fs = dir.path().join("fs");
    generate_flyingshapes(&fs, 1, "64x48", 5);
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    ok(&[
        "predict",
        "--model",
        "sdnet",
        "--root",
        s(&fs),
        "--out",
        s(&a),
    ]);
    ok(&[
        "predict",
        "--model",
        "sdnet",
        "--device",
        "cpu",
        "--root",
        s(&fs),
        "--out",
        s(&b),
    ]);
    let files = walk(&a);
    assert!(!files.is_empty());
    for f in files {
        let rel = f.strip_prefix(&a).unwrap();
        if rel.extension().is_some_and(|e| e == "pfm") {
            assert_eq!(
                std::fs::read(&f).unwrap(),
                std::fs::read(b.join(rel)).unwrap()
            );
        }
    }
    // Without the wgpu feature the refusal is about the build, not about what sdnet is.
    if !cfg!(feature = "wgpu") {
        let e = fails(&[
            "predict",
            "--model",
            "sdnet",
            "--device",
            "wgpu",
            "--root",
            s(&fs),
            "--out",
            s(&dir.path().join("c")),
        ]);
        assert!(!e.contains("not a network") && e.contains("wgpu"), "{e}");
    }
    let e = fails(&[
        "predict",
        "--model",
        "sgm",
        "--device",
        "wgpu",
        "--root",
        s(&fs),
        "--out",
        s(&dir.path().join("d")),
    ]);
    assert!(
        e.contains("not a network (cfdnet, raft-stereo, sdnet"),
        "{e}"
    );
}

#[test]
fn models_lists_every_kind_and_stage() {
    let o = stdout(&ok(&["models"]));
    for name in [
        "sgm[:paths=5|3|8|4,disp=192,window=7x7,cost=census|adcensus,p1=6,p2=40,adaptive=0,uniq=5,lr=1,speckle=100,speckle_range=2,median=1,subpixel=1]",
        "bm[:disp=192,radius=4,cost=sad|census,uniq=10]",
        "\ncfdnet:WEIGHTS",
        "\nraft-stereo:PATH",
        "\nsdnet:WEIGHTS",
        "\nssmdnet:WEIGHTS",
        "\nfoggystereo:WEIGHTS",
        "\ndcp+MODEL",
        "\nffa:WEIGHTS",
        "\naod:WEIGHTS",
        "\npreds:DIR",
        "\ncmd[",
    ] {
        assert!(o.contains(name), "{name} missing from\n{o}");
    }
}
