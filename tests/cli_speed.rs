//! The command surface of `fogbench speed`: the experiments as sub-commands with WxH sizes, the
//! old `bench-*` names as hidden aliases with a deprecation note, the hidden child protocol
//! (`--child SPEC`, one JSON line), and the top-level help's examples on lines of their own.

mod common;
use common::*;
use std::process::Command;

#[test]
fn sizes_are_width_by_height_and_old_names_are_deprecated_aliases() {
    let e = fails(&["speed", "joint", "--size", "512"]);
    assert!(e.contains("--size 512: WxH"), "{e}");
    assert!(!e.contains("deprecated"), "{e}");
    let e = fails(&["speed", "dehaze", "--size", "0x64"]);
    assert!(e.contains("--size 0x64: WxH, each 1 to 4096"), "{e}");
    // The old name still runs the experiment, says once what replaces it, reads sizes HxW.
    let e = fails(&["bench-joint", "--crop", "12"]);
    assert_eq!(e.matches("deprecated").count(), 1, "{e}");
    assert!(e.contains("`fogbench speed joint`"), "{e}");
    assert!(e.contains("--crop 12: HxW"), "{e}");
    // Hidden from the command list, which shows `speed` instead.
    let help = stdout(&ok(&["--help"]));
    assert!(help.contains("\n  speed "), "{help}");
    assert!(!help.contains("bench-"), "{help}");
    let help = stdout(&ok(&["speed", "--help"]));
    for e in ["synth", "eval", "sgm", "net", "cfdnet", "dehaze", "joint"] {
        assert!(help.contains(&format!("\n  {e} ")), "{e}: {help}");
    }
}

#[test]
fn help_examples_are_each_on_a_line_of_their_own() {
    let help = stdout(&ok(&["--help"]));
    let lines: Vec<&str> = help.lines().map(str::trim).collect();
    for example in [
        "fogbench generate flyingshapes --out fs --count 8 --size 320x192 --seed 1",
        "fogbench info fs",
    ] {
        assert!(
            lines.contains(&example),
            "{example:?} alone on a line:\n{help}"
        );
    }
}

#[test]
fn the_child_protocol_is_child_spec_and_one_json_line() {
    let sf = samples().join("sceneflow");
    let (l, r) = (
        sf.join("RGB_cleanpass/left/A-0032-0006.png"),
        sf.join("RGB_cleanpass/right/A-0032-0006.png"),
    );
    let spec = format!("{},{},32", s(&l), s(&r));
    let out = Command::new(bin())
        .args(["--threads", "1", "speed", "sgm", "--model", "bm"])
        .args(["--child", &spec])
        .output()
        .expect("fogbench runs");
    let out = succeeded(out, "speed sgm --child", &[]);
    let text = stdout(&out);
    assert_eq!(text.lines().count(), 1, "{text}");
    let v: serde_json::Value = serde_json::from_str(&text).expect("one JSON line");
    assert!(v.is_object(), "{v}");
}
