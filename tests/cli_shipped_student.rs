//! The shipped CFDNet student beats SGM on fresh FlyingShapes scenes: a seed and a size that
//! no training config, validation set or benchmark config uses, clean and in fog, scored as
//! a user would score them (`predict`, then `eval --protocol sceneflow`).

mod common;
use common::*;
use std::path::{Path, PathBuf};

const STUDENT: &str = "weights/cfdnet-small-flyingshapes/student.cfd";

/// EPE of `model` on the views under `images` (FlyingShapes layout) against `fs`'s GT.
fn epe(model: &str, images: &Path, fs: &Path, out: &Path, count: usize) -> f64 {
    std::fs::create_dir_all(out).unwrap();
    for i in 0..count {
        let id = format!("{i:06}");
        let view = |side: &str| images.join(format!("RGB_cleanpass/{side}/{id}.png"));
        let pred = out.join(format!("{id}.pfm"));
        ok(&[
            "predict",
            "--model",
            model,
            "--left",
            s(&view("left")),
            "--right",
            s(&view("right")),
            "--out",
            s(&pred),
        ]);
    }
    sceneflow_epe(out, fs, count)
}

#[test]
fn the_shipped_student_beats_sgm_on_fresh_scenes() {
    let dir = tempfile::tempdir().unwrap();
    let fs: PathBuf = dir.path().join("fs");
    let count = 3;
    generate_flyingshapes(&fs, count, "416x240", 9301);
    let foggy = dir.path().join("foggy");
    ok(&[
        "synth",
        "--root",
        s(&fs),
        "--out",
        s(&foggy),
        "--visibility",
        "40",
        "--airlight",
        "0.9",
        "--seed",
        "3",
    ]);
    let student = format!("cfdnet:{}", s(&repo().join(STUDENT)));
    for (name, images) in [("clean", &fs), ("visibility 40 m", &foggy)] {
        let net = epe(
            &student,
            images,
            &fs,
            &dir.path().join(format!("n-{name}")),
            count,
        );
        let sgm = epe(
            "sgm:paths=8,disp=128",
            images,
            &fs,
            &dir.path().join(format!("s-{name}")),
            count,
        );
        eprintln!("{name}: shipped student EPE {net:.3} px, SGM {sgm:.3} px");
        assert!(
            net < sgm,
            "{name}: the shipped student's EPE {net:.3} px is not below SGM's {sgm:.3} px"
        );
    }
}
