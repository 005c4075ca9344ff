//! Golden tests of the output versions: each model family's output on one fixed small pair,
//! hashed and compared with the hash its `OutputVersion` constant holds. A change that alters a
//! family's bytes fails here with the constant to bump, so caches keyed on the versions never
//! serve maps of older code. Inputs are tiny and networks run few iterations: a few seconds.

use matcher::{Matcher, OutputVersion, StereoInput};
use stereo_io::hash::sha256_hex;
use stereo_io::{DisparityMap, Image};

/// A deterministic texture (an LCG per pixel, smoothed a little so matchers find structure).
fn texture(w: usize, h: usize, seed: u32) -> Image {
    let mut state = seed;
    let mut noise = vec![0.0f32; w * h];
    for v in &mut noise {
        state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        *v = (state >> 8) as f32 / (1u32 << 24) as f32;
    }
    let mut data = Vec::with_capacity(w * h * 3);
    for y in 0..h {
        for x in 0..w {
            let n = |dx: usize| noise[y * w + (x + dx).min(w - 1)];
            let v = (n(0) + n(1)) / 2.0;
            data.extend([v, 0.5 * v + 0.25, 1.0 - v]);
        }
    }
    Image::from_vec(w, h, 3, data)
}

/// The fixed pair: the right view is the left one shifted by 5 pixels, both lightly fogged
/// (so dehazers have something to remove); with the clean pair behind them.
fn pair() -> ((Image, Image), (Image, Image)) {
    let (w, h, shift) = (64, 32, 5);
    let wide = texture(w + shift, h, 7);
    let crop = |x0: usize| {
        let mut d = Vec::with_capacity(w * h * 3);
        for y in 0..h {
            d.extend_from_slice(
                &wide.data[(y * wide.width + x0) * 3..(y * wide.width + x0 + w) * 3],
            );
        }
        Image::from_vec(w, h, 3, d)
    };
    let (l, r) = (crop(shift), crop(0));
    let fog = |i: &Image| {
        let d = i.data.iter().map(|v| 0.6 * v + 0.4 * 0.9).collect();
        Image::from_vec(i.width, i.height, 3, d)
    };
    ((fog(&l), fog(&r)), (l, r))
}

fn disp_bytes(d: &DisparityMap) -> Vec<u8> {
    d.data.iter().flat_map(|v| v.to_le_bytes()).collect()
}

fn image_bytes(i: &Image) -> Vec<u8> {
    i.data.iter().flat_map(|v| v.to_le_bytes()).collect()
}

fn check(v: OutputVersion, bytes: &[u8]) {
    if let Err(e) = v.check(&sha256_hex(bytes)) {
        panic!("{e}");
    }
}

/// The model `spec`'s disparity (and fog estimates, if it makes them) on the fixed pair.
fn output_of(spec: &str) -> (Box<dyn Matcher>, Vec<u8>) {
    let m = models::build_str(spec).unwrap_or_else(|e| panic!("{spec}: {}", e.with_causes()));
    let ((fl, fr), (cl, cr)) = pair();
    let mut input = StereoInput::new(&fl, &fr);
    input.max_disp = Some(16);
    input.clean = Some((&cl, &cr));
    let (d, fog) = m
        .predict_with_fog(&input)
        .unwrap_or_else(|e| panic!("{spec}: {e}"));
    let mut bytes = disp_bytes(&d);
    if let Some(f) = fog {
        bytes.extend(f.transmission.as_ref().map(disp_bytes).unwrap_or_default());
        for a in f.airlight.unwrap_or([f32::NAN; 3]) {
            bytes.extend(a.to_le_bytes());
        }
    }
    (m, bytes)
}

/// Checks the one family `spec` declares, and that it declares exactly `family`.
fn golden(spec: &str, family: OutputVersion) {
    let (m, bytes) = output_of(spec);
    assert_eq!(m.output_versions(), vec![family], "{spec}'s versions");
    check(family, &bytes);
}

#[test]
fn sgm_output_is_its_version() {
    golden("sgm:disp=16", baselines::sgm::SGM_OUTPUT);
}

#[test]
fn sgm_eight_paths_and_adcensus_are_covered_too() {
    // The golden pins the default path; the two-sweep and AD-census code share SGM's version.
    let (_, a) = output_of("sgm:disp=16,paths=8,cost=adcensus");
    let (_, b) = output_of("sgm:disp=16");
    assert_ne!(a, b, "another SGM setting gives another map");
    let mut both = a;
    both.extend(b);
    let v = OutputVersion {
        golden: SGM_VARIANTS_GOLDEN,
        file: file!(),
        ..baselines::sgm::SGM_OUTPUT
    };
    check(v, &both);
}

/// SGM's eight-path AD-census map with the default map: kept here, beside the test, as it is
/// a second hash under [`baselines::sgm::SGM_OUTPUT`]'s version (bump that one when it changes).
const SGM_VARIANTS_GOLDEN: &str =
    "d1a4bea73c6d6232b5f78505791e566829956c5e152a457540b975789e3b0429";

#[test]
fn bm_output_is_its_version() {
    golden("bm:disp=16,radius=2", baselines::bm::BM_OUTPUT);
}

#[test]
fn dcp_output_is_its_version() {
    let d = models::dehazer("dcp+sgm").unwrap().unwrap();
    let ((fl, _), _) = pair();
    check(baselines::dcp::DCP_OUTPUT, &image_bytes(&d(&fl).unwrap()));
    let m = models::build_str("dcp+sgm").unwrap();
    assert_eq!(
        m.output_versions(),
        vec![baselines::dcp::DCP_OUTPUT, baselines::sgm::SGM_OUTPUT]
    );
}

#[test]
fn ffa_and_aod_outputs_are_their_versions() {
    let ((fl, _), _) = pair();
    for (spec, v) in [
        ("ffa:tiny+sgm", dehaze::inference::FFA_OUTPUT),
        ("aod:tiny+sgm", dehaze::inference::AOD_OUTPUT),
    ] {
        let d = models::dehazer(spec).unwrap().unwrap();
        check(v, &image_bytes(&d(&fl).unwrap()));
        let m = models::build_str(spec).unwrap();
        assert_eq!(m.output_versions(), vec![v, baselines::sgm::SGM_OUTPUT]);
    }
}

#[test]
fn cfdnet_student_output_is_the_raft_stereo_version() {
    golden("cfdnet:iters=2", cfdnet::inference::RAFT_STEREO_OUTPUT);
}

#[test]
fn cfdnet_teacher_output_is_its_version() {
    golden(
        "cfdnet:teacher,iters=2",
        cfdnet::inference::CFDNET_TEACHER_OUTPUT,
    );
}

#[test]
fn joint_outputs_are_their_versions() {
    golden("sdnet", joint::inference::SDNET_OUTPUT);
    golden("ssmdnet", joint::inference::SSMDNET_OUTPUT);
    golden("foggystereo", joint::inference::FOGGYSTEREO_OUTPUT);
}

#[test]
fn rescale_output_is_its_version() {
    // The inner model reports the left view's first channel, so only the resampling is hashed.
    struct Grey;
    impl Matcher for Grey {
        fn name(&self) -> String {
            "grey".into()
        }
        fn output_versions(&self) -> Vec<OutputVersion> {
            vec![]
        }
        fn predict(&self, i: &StereoInput) -> Result<DisparityMap, matcher::MatchError> {
            let v = i.left.data.iter().step_by(3).copied().collect();
            Ok(DisparityMap::from_vec(i.left.width, i.left.height, v))
        }
    }
    let m = matcher::Rescaled {
        label: "grey,scale=0.5".into(),
        scale: 0.5,
        inner: Box::new(Grey),
    };
    let ((fl, fr), _) = pair();
    let d = m.predict(&StereoInput::new(&fl, &fr)).unwrap();
    check(matcher::RESCALE_OUTPUT, &disp_bytes(&d));
    assert_eq!(m.output_versions(), vec![matcher::RESCALE_OUTPUT]);
}

#[test]
fn commands_and_predictions_declare_none_and_families_are_distinct() {
    assert!(
        models::build_str("cmd:true")
            .unwrap()
            .output_versions()
            .is_empty()
    );
    assert!(
        models::build_str("preds:/tmp")
            .unwrap()
            .output_versions()
            .is_empty()
    );
    let all = [
        baselines::sgm::SGM_OUTPUT,
        baselines::bm::BM_OUTPUT,
        baselines::dcp::DCP_OUTPUT,
        dehaze::inference::FFA_OUTPUT,
        dehaze::inference::AOD_OUTPUT,
        cfdnet::inference::RAFT_STEREO_OUTPUT,
        cfdnet::inference::CFDNET_TEACHER_OUTPUT,
        joint::inference::SDNET_OUTPUT,
        joint::inference::SSMDNET_OUTPUT,
        joint::inference::FOGGYSTEREO_OUTPUT,
        matcher::RESCALE_OUTPUT,
    ];
    let mut names: Vec<_> = all.iter().map(|v| v.family).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), all.len(), "two families share a name");
    assert!(all.iter().all(|v| v.version >= 1 && v.golden.len() == 64));
}
