//! Hostile and broken ONNX files: each a clear error naming the file and the problem, before
//! anything large is allocated or anything outside the model's folder is read.

mod common;
use common::*;
use onnx::{OnnxError, OnnxMatcher, OnnxOptions};
use prost::Message;
use tract_onnx::pb::{ModelProto, StringStringEntryProto, TensorProto};

fn open_bytes(dir: &std::path::Path, bytes: &[u8]) -> Result<OnnxMatcher, OnnxError> {
    let p = dir.join("net.onnx");
    std::fs::write(&p, bytes).unwrap();
    OnnxMatcher::open("onnx:net.onnx", &p, OnnxOptions::default())
}

fn refusal(bytes: &[u8]) -> String {
    let dir = tempfile::tempdir().unwrap();
    match open_bytes(dir.path(), bytes) {
        Ok(_) => panic!("accepted"),
        Err(e) => {
            let s = e.to_string();
            assert!(s.contains("net.onnx"), "names the file: {s}");
            s
        }
    }
}

/// `red_channel_model` with one more initializer `t` (unused by any node).
fn with_initializer(t: TensorProto) -> Vec<u8> {
    let mut m = ModelProto::decode(red_channel_model().as_slice()).unwrap();
    m.graph.as_mut().unwrap().initializer.push(t);
    m.encode_to_vec()
}

#[test]
fn a_truncated_file_is_not_an_onnx_model() {
    let bytes = red_channel_model();
    for cut in [bytes.len() / 2, bytes.len() - 3, 1] {
        let e = refusal(&bytes[..cut]);
        assert!(e.contains("not an ONNX model"), "{cut}: {e}");
    }
    let e = refusal(b"");
    assert!(e.contains("no graph"), "{e}");
}

#[test]
fn a_tensor_declared_larger_than_its_data_is_refused_before_it_is_allocated() {
    // 2^20 × 2^20 floats (4 TiB) backed by 4 bytes.
    let e = refusal(&with_initializer(floats(
        "huge",
        &[1 << 20, 1 << 20],
        &[1.0],
    )));
    assert!(e.contains("\"huge\"") && e.contains("holds 4 bytes"), "{e}");
    // Declared in typed fields: 10^12 values, 3 given.
    let t = TensorProto {
        name: "typed".into(),
        data_type: 1,
        dims: vec![1_000_000, 1_000_000],
        float_data: vec![1.0, 2.0, 3.0],
        ..Default::default()
    };
    let e = refusal(&with_initializer(t));
    assert!(e.contains("\"typed\"") && e.contains("holds 3"), "{e}");
    let e = refusal(&with_initializer(floats("neg", &[-4], &[1.0])));
    assert!(e.contains("negative dimension"), "{e}");
}

#[test]
fn a_node_that_would_make_a_tensor_larger_than_memory_is_refused() {
    let bytes = model(
        vec![
            node("ConstantOfShape", &["shape"], &["big"], vec![]),
            node("Sub", &["left", "right"], &["disp"], vec![]),
        ],
        vec![ints("shape", &[1 << 20, 1 << 20, 1 << 20])],
        vec![dynamic("left", 3), dynamic("right", 3)],
        vec![output("disp"), output("big")],
    );
    let e = refusal(&bytes);
    assert!(e.contains("ConstantOfShape") && e.contains("memory"), "{e}");
}

#[test]
fn unknown_operators_are_named() {
    let bytes = model(
        vec![
            node("FooBar", &["left", "right"], &["x"], vec![]),
            node("Sub", &["x", "right"], &["disp"], vec![]),
        ],
        vec![],
        vec![dynamic("left", 3), dynamic("right", 3)],
        vec![output("disp")],
    );
    let e = refusal(&bytes);
    assert!(e.contains("does not implement: FooBar"), "{e}");
}

#[test]
fn external_data_outside_the_models_folder_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let inner = dir.path().join("model");
    std::fs::create_dir(&inner).unwrap();
    std::fs::write(dir.path().join("secret.bin"), [0u8; 16]).unwrap();
    std::fs::write(inner.join("w.bin"), [0u8; 16]).unwrap();
    let external = |location: &str, length: Option<&str>| {
        let mut entries = vec![StringStringEntryProto {
            key: "location".into(),
            value: location.into(),
        }];
        if let Some(l) = length {
            entries.push(StringStringEntryProto {
                key: "length".into(),
                value: l.into(),
            });
        }
        with_initializer(TensorProto {
            name: "w".into(),
            data_type: 1,
            dims: vec![4],
            data_location: Some(1),
            external_data: entries,
            ..Default::default()
        })
    };
    let absolute = dir.path().join("secret.bin");
    let cases = [
        ("../secret.bin", None, "not a relative path inside"),
        (
            absolute.to_str().unwrap(),
            None,
            "not a relative path inside",
        ),
        ("w.bin", Some("4096"), "past the end"),
        ("absent.bin", None, "absent.bin"),
    ];
    for (location, length, want) in cases {
        let p = inner.join("net.onnx");
        std::fs::write(&p, external(location, length)).unwrap();
        let e = OnnxMatcher::open("onnx:net.onnx", &p, OnnxOptions::default())
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.contains(want), "{location}: {e}");
    }
    // Inside the folder and of the declared size, it loads, and the data file is one of the
    // files its cache key hashes.
    let p = inner.join("net.onnx");
    std::fs::write(&p, external("w.bin", None)).unwrap();
    let m = OnnxMatcher::open("onnx:net.onnx", &p, OnnxOptions::default()).unwrap();
    let files = matcher::Matcher::files(&m);
    assert_eq!(files.len(), 2, "{files:?}");
    assert_eq!(files[1], inner.join("w.bin").canonicalize().unwrap());
}

#[test]
fn a_network_that_is_not_two_inputs_names_what_it_declares() {
    let bytes = model(
        vec![
            node("Sub", &["a", "b"], &["x"], vec![]),
            node("Sub", &["x", "c"], &["disp"], vec![]),
        ],
        vec![],
        vec![dynamic("a", 3), dynamic("b", 3), dynamic("c", 3)],
        vec![output("disp")],
    );
    let e = refusal(&bytes);
    assert!(e.contains("declares 3 (a, b, c)"), "{e}");
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("net.onnx");
    std::fs::write(&p, difference_model()).unwrap();
    let options = OnnxOptions {
        inputs: Some(("l".into(), "right".into())),
        ..OnnxOptions::default()
    };
    let e = OnnxMatcher::open("x", &p, options)
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("no input \"l\"") && e.contains("left, right"),
        "{e}"
    );
    let e = OnnxMatcher::open("x", &dir.path().join("absent.onnx"), OnnxOptions::default())
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("absent.onnx: cannot read"), "{e}");
}

/// Corrupted copies of valid models (bytes flipped, runs zeroed, cuts), a deterministic
/// stand-in for the fuzz target: each is opened and run on a small pair, and may fail but
/// never panic.
#[test]
fn corrupted_models_fail_without_panicking() {
    let dir = tempfile::tempdir().unwrap();
    let img = stereo_io::Image::from_vec(12, 10, 3, vec![0.5; 12 * 10 * 3]);
    let mut state = 12_345u64;
    let mut next = |n: usize| {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 33) as usize % n.max(1)
    };
    let mut opened = 0;
    for base in [red_channel_model(), difference_model()] {
        for _ in 0..300 {
            let mut b = base.clone();
            match next(3) {
                0 => {
                    for _ in 0..1 + next(4) {
                        let i = next(b.len());
                        b[i] ^= 1 << next(8);
                    }
                }
                1 => {
                    let i = next(b.len());
                    let n = (1 + next(8)).min(b.len() - i);
                    b[i..i + n].fill(0xff);
                }
                _ => b.truncate(next(b.len())),
            }
            let p = dir.path().join("net.onnx");
            std::fs::write(&p, &b).unwrap();
            let run = std::panic::catch_unwind(|| {
                if let Ok(m) = OnnxMatcher::open("x", &p, OnnxOptions::default()) {
                    let _ = matcher::Matcher::predict(&m, &matcher::StereoInput::new(&img, &img));
                    return true;
                }
                false
            });
            match run {
                Ok(o) => opened += usize::from(o),
                Err(_) => panic!("a corrupted model panicked: {b:?}"),
            }
        }
    }
    // Some corruptions (in names, in the producer string) leave a working model.
    assert!(opened > 0);
}
