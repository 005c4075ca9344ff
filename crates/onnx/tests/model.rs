//! `onnx:` end to end in the library: inputs as the export expects them, padding and its crop,
//! the output's choice and sign, each against values derived by hand from the pair.

mod common;
use common::*;
use matcher::{Matcher, StereoInput};
use onnx::{InputRange, OnnxMatcher, OnnxOptions, OutputKind};
use stereo_io::Image;

/// A pair of `w`×`h` whose every pixel differs: red x/w, green y/h, blue fixed; the right
/// view's colours are a quarter darker.
fn pair(w: usize, h: usize) -> (Image, Image) {
    let mut l = Vec::new();
    let mut r = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let px = [x as f32 / w as f32, y as f32 / h as f32, 0.3];
            l.extend(px);
            r.extend(px.map(|v| 0.75 * v));
        }
    }
    (Image::from_vec(w, h, 3, l), Image::from_vec(w, h, 3, r))
}

fn open(bytes: &[u8], options: OnnxOptions) -> (tempfile::TempDir, OnnxMatcher) {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("net.onnx");
    std::fs::write(&p, bytes).unwrap();
    let m = OnnxMatcher::open("onnx:net.onnx", &p, options).unwrap();
    (dir, m)
}

#[test]
fn padding_is_cropped_away_and_the_full_size_output_is_chosen() {
    // 50×30 pads to 64×32 (7 columns left, 7 right, 1 row above, 1 below): a crop off by one
    // would show as a red value of the wrong column.
    let (l, r) = pair(50, 30);
    for range in [InputRange::Bytes, InputRange::Unit, InputRange::ImageNet] {
        let options = OnnxOptions {
            range,
            ..OnnxOptions::default()
        };
        let (_d, m) = open(&red_channel_model(), options);
        let d = m.predict(&StereoInput::new(&l, &r)).unwrap();
        assert_eq!((d.width, d.height), (50, 30));
        for y in [0, 13, 29] {
            for x in [0, 1, 25, 49] {
                let red = x as f32 / 50.0;
                let want = match range {
                    InputRange::Bytes => red * 255.0,
                    InputRange::Unit => red,
                    InputRange::ImageNet => (red - 0.485) / 0.229,
                };
                let got = d.data[y * 50 + x];
                assert!(
                    (got - want).abs() < 1e-5,
                    "{range:?} ({x},{y}): {got} vs {want}"
                );
            }
        }
    }
}

#[test]
fn left_and_right_go_where_they_are_named_and_a_flow_is_negated() {
    let (l, r) = pair(40, 24);
    // mean over channels of (left − right) = 0.25 × mean(left's colours), in 0–255.
    let want = |x: usize, y: usize| 0.25 * 255.0 * (x as f32 / 40.0 + y as f32 / 24.0 + 0.3) / 3.0;
    let cases = [
        (None, OutputKind::Disparity, 1.0),
        (Some(("right", "left")), OutputKind::Disparity, -1.0),
        (None, OutputKind::Flow, -1.0),
    ];
    for (names, kind, sign) in cases {
        let options = OnnxOptions {
            inputs: names.map(|(a, b): (&str, &str)| (a.to_string(), b.to_string())),
            kind,
            pad: 8,
            ..OnnxOptions::default()
        };
        let (_d, m) = open(&difference_model(), options);
        let d = m.predict(&StereoInput::new(&l, &r)).unwrap();
        for (x, y) in [(0, 0), (39, 23), (17, 5)] {
            let got = d.data[y * 40 + x];
            assert!(
                (got - sign * want(x, y)).abs() < 1e-3,
                "{names:?} {kind:?} ({x},{y}): {got}"
            );
        }
    }
}

#[test]
fn an_output_named_but_not_a_full_size_disparity_is_refused_naming_the_shapes() {
    let (l, r) = pair(40, 24);
    for (output, want) in [
        ("half", ["\"half\"", "[1, 1, 16, 32]"]),
        ("nope", ["no output \"nope\"", "disp"]),
    ] {
        let options = OnnxOptions {
            output: Some(output.into()),
            ..OnnxOptions::default()
        };
        let (_d, m) = open(&red_channel_model(), options);
        let e = m
            .predict(&StereoInput::new(&l, &r))
            .unwrap_err()
            .to_string();
        assert!(want.iter().all(|w| e.contains(w)), "{e}");
    }
}

#[test]
fn plans_are_kept_per_size_and_sizes_do_not_mix() {
    let (_d, m) = open(&red_channel_model(), OnnxOptions::default());
    for (w, h) in [(40, 24), (70, 33), (40, 24)] {
        let (l, r) = pair(w, h);
        let d = m.predict(&StereoInput::new(&l, &r)).unwrap();
        assert_eq!((d.width, d.height), (w, h));
        let x = w - 1;
        assert!((d.data[x] - 255.0 * x as f32 / w as f32).abs() < 1e-4);
    }
}

#[test]
fn interfaces_that_do_not_say_which_output_or_size_is_meant_are_refused() {
    let (l, r) = pair(40, 24);
    let err = |bytes: Vec<u8>, options: OnnxOptions| {
        let (_d, m) = open(&bytes, options);
        m.predict(&StereoInput::new(&l, &r))
            .unwrap_err()
            .to_string()
    };
    // A fixed-size export given another size: both sizes named.
    let sized = model(
        vec![node("Sub", &["left", "right"], &["disp"], vec![])],
        vec![],
        vec![
            fixed("left", &[1, 3, 64, 128]),
            fixed("right", &[1, 3, 64, 128]),
        ],
        vec![output("disp")],
    );
    let e = err(sized, OnnxOptions::default());
    assert!(
        e.contains("declared [1, 3, 64, 128]") && e.contains("[1, 3, 32, 64]"),
        "{e}"
    );
    // Two outputs at full size: which one is the disparity is not guessed.
    let two = model(
        vec![
            node("Sub", &["left", "right"], &["d"], vec![]),
            node("ReduceMean", &["d"], &["a"], vec![ints_attr("axes", &[1])]),
            node("Neg", &["a"], &["b"], vec![]),
        ],
        vec![],
        vec![dynamic("left", 3), dynamic("right", 3)],
        vec![output("a"), output("b")],
    );
    let e = err(two.clone(), OnnxOptions::default());
    assert!(
        e.contains("several outputs") && e.contains("output=…"),
        "{e}"
    );
    let options = OnnxOptions {
        output: Some("b".into()),
        ..OnnxOptions::default()
    };
    let (_d, m) = open(&two, options);
    m.predict(&StereoInput::new(&l, &r)).unwrap();
    // A two-plane output is a flow: read as a disparity only with flow=1.
    let flow = model(
        vec![node(
            "Slice",
            &["left", "s0", "s2", "ax"],
            &["flow"],
            vec![],
        )],
        vec![ints("s0", &[0]), ints("s2", &[2]), ints("ax", &[1])],
        vec![dynamic("left", 3), dynamic("right", 3)],
        vec![output("flow")],
    );
    let e = err(flow.clone(), OnnxOptions::default());
    assert!(e.contains("two planes") && e.contains("flow=1"), "{e}");
    let options = OnnxOptions {
        kind: OutputKind::Flow,
        ..OnnxOptions::default()
    };
    let (_d, m) = open(&flow, options);
    let d = m.predict(&StereoInput::new(&l, &r)).unwrap();
    assert!(
        (d.data[39] + 255.0 * 39.0 / 40.0).abs() < 1e-3,
        "the red plane, negated"
    );
}
