//! The network's parts at the `tiny` configuration: shapes of every module, gradients reaching
//! the converter and the extractor, the frozen teacher, save/load round trips.

use burn::module::{Module, ModuleVisitor, Param};
use burn::optim::GradientsParams;
use burn::prelude::*;
use cfdnet::checkpoint::{self, Kind, Meta, Network};
use cfdnet::corr::CorrPyramid;
use cfdnet::model::normalize;
use cfdnet::paths::PathStack;
use cfdnet::student::{LossWeights, Stage, Target, student_losses};
use cfdnet::teacher::{ContextSource, Quad, Teacher};
use cfdnet::{ConverterKind, RaftStereo, RaftStereoConfig};

fn images(b: usize, h: usize, w: usize, salt: f32, dev: &Device) -> Tensor<4> {
    let n = b * 3 * h * w;
    let v: Vec<f32> = (0..n)
        .map(|i| 127.5 + 120.0 * ((i as f32 * 0.37 + salt).sin() * (i as f32 * 0.011).cos()))
        .collect();
    Tensor::from_data(TensorData::new(v, [b, 3, h, w]), dev)
}

fn quad(b: usize, h: usize, w: usize, dev: &Device) -> Quad {
    Quad {
        clean_left: images(b, h, w, 0.0, dev),
        clean_right: images(b, h, w, 0.5, dev),
        fog_left: images(b, h, w, 0.0, dev).mul_scalar(0.5).add_scalar(100.0),
        fog_right: images(b, h, w, 0.5, dev).mul_scalar(0.5).add_scalar(100.0),
    }
}

fn tiny() -> RaftStereoConfig {
    RaftStereoConfig::preset("tiny").unwrap()
}

#[test]
fn every_module_has_the_documented_shapes() {
    let dev = Device::flex();
    for (preset, h, w) in [("tiny", 64, 96), ("cfdnet", 64, 64), ("realtime", 64, 64)] {
        let cfg = RaftStereoConfig::preset(preset).unwrap();
        let net = RaftStereo::new(&cfg, &dev);
        let f = cfg.factor();
        let (hl, wl) = (h / f, w / f);
        let l = normalize(images(2, h, w, 0.0, &dev));
        let r = normalize(images(2, h, w, 1.0, &dev));
        let (ctx, feats) = net.encode(l.clone(), r);
        assert_eq!(
            feats.raw.dims(),
            [4, cfg.feature_dim, hl, wl],
            "{preset} features"
        );
        assert_eq!(feats.converted.dims(), feats.raw.dims());
        assert_eq!(ctx.net.len(), cfg.n_gru_layers);
        for (lvl, (n, b)) in ctx.net.iter().zip(&ctx.bias).enumerate() {
            let s = [
                2,
                cfg.hidden_dims[lvl],
                hl.div_ceil(1 << lvl),
                wl.div_ceil(1 << lvl),
            ];
            assert_eq!(n.dims(), s, "{preset} level {lvl}");
            assert_eq!((b.z.dims(), b.r.dims(), b.q.dims()), (s, s, s));
        }
        let f1 = feats.converted.clone().narrow(0, 0, 2);
        let f2 = feats.converted.narrow(0, 2, 2);
        let p = CorrPyramid::new(f1.clone(), f2.clone(), cfg.corr_levels, cfg.corr_radius);
        let coords: Tensor<3> = Tensor::zeros([2, hl, wl], &dev);
        assert_eq!(p.lookup(coords).dims(), [2, cfg.corr_planes(), hl, wl]);
        let out = net.refine(f1, f2, ctx, 3, false);
        assert_eq!(out.disparities.len(), 3);
        for d in &out.disparities {
            assert_eq!(d.dims(), [2, 1, h, w], "{preset} output");
        }
        assert_eq!(out.low.dims(), [2, 1, hl, wl]);
        let test = net.forward(
            images(2, h, w, 0.0, &dev),
            images(2, h, w, 1.0, &dev),
            3,
            true,
        );
        assert_eq!(
            test.disparities.len(),
            1,
            "test mode upsamples the last iteration only"
        );
    }
}

#[test]
fn both_converters_keep_shapes_and_differ_from_identity() {
    let dev = Device::flex();
    for kind in [ConverterKind::Paper, ConverterKind::Ffa] {
        let c = cfdnet::converter::Converter::new(kind, 16, 8, &dev).unwrap();
        let x = images(1, 5, 7, 0.2, &dev)
            .narrow(1, 0, 1)
            .repeat_dim(1, 16)
            .div_scalar(255.0);
        let y = c.forward(x.clone());
        assert_eq!(y.dims(), [1, 16, 5, 7]);
        let d: f32 = (y - x).abs().max().into_scalar();
        assert!(d > 1e-4, "{kind:?} should change the features");
    }
    assert!(cfdnet::converter::Converter::new(ConverterKind::None, 16, 8, &dev).is_none());
}

/// Collects which parameters have a gradient, by module path.
struct HasGrad<'a> {
    grads: &'a GradientsParams,
    path: PathStack,
    with: Vec<String>,
    without: Vec<String>,
}

impl ModuleVisitor for HasGrad<'_> {
    fn enter_module(&mut self, name: &str, container_type: &str) {
        self.path.enter(name, container_type);
    }
    fn exit_module(&mut self, _: &str, container_type: &str) {
        self.path.exit(container_type);
    }
    fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
        let name = self.path.path();
        match self.grads.get::<D>(p.id) {
            Some(g) if g.clone().abs().sum().into_scalar::<f32>() > 0.0 => self.with.push(name),
            _ => self.without.push(name),
        }
    }
}

/// (parameters with a gradient, parameters without), by module path.
fn grad_paths(student: &RaftStereo, grads: &GradientsParams) -> (Vec<String>, Vec<String>) {
    let mut hg = HasGrad {
        grads,
        path: PathStack::default(),
        with: vec![],
        without: vec![],
    };
    student.visit(&mut hg);
    (hg.with, hg.without)
}

/// The student's loss terms on the synthetic quad at size (b, h, w), two iterations.
fn losses_at(
    student: &RaftStereo,
    v: cfdnet::student::Variant,
    fused: Tensor<4>,
    (b, h, w): (usize, usize, usize),
    dev: &Device,
) -> cfdnet::student::LossTerms {
    let q = quad(b, h, w, dev);
    let t = target(b, h, w, dev);
    student_losses(student, &q, &t, v, Some(fused), &LossWeights::default(), 2)
}

fn teacher_weights(t: &Teacher) -> Vec<f32> {
    let w = &t.net.fnet.as_ref().unwrap().conv2.weight;
    w.val().into_data().try_to_vec().unwrap()
}

fn target(b: usize, h: usize, w: usize, dev: &Device) -> Target {
    Target {
        disp: Tensor::ones([b, 1, h, w], dev).mul_scalar(3.0),
        valid: Tensor::ones([b, 1, h, w], dev),
    }
}

#[test]
fn student_gradients_reach_converter_and_extractor_and_never_the_teacher() {
    let dev = Device::flex();
    dev.seed(5);
    let (b, h, w) = (1, 32, 64);
    let teacher = Teacher::new(&tiny(), ContextSource::Clean, false, &dev);
    let before = teacher_weights(&teacher);
    // The teacher runs on the plain device; its features reach the student as constants.
    let fused = teacher.fused_features(&quad(b, h, w, &dev));
    assert!(!fused.is_require_grad());
    let ad = dev.clone().autodiff();
    let student = RaftStereo::new(&tiny(), &dev).fork(&ad).train();
    let Stage::Student(v) = Stage::parse("student-dist-cont").unwrap() else {
        unreachable!()
    };
    let fused = Tensor::from_data(fused.into_data(), &ad);
    let terms = losses_at(&student, v, fused, (b, h, w), &ad);
    assert!(
        terms.dist.is_some()
            && terms.cont.is_some()
            && terms.disp_clean.is_some()
            && terms.disp_fog.is_some()
    );
    let mut raw = terms.total.backward();
    let grads = GradientsParams::from_module(&mut raw, &student);
    let (with, without) = grad_paths(&student, &grads);
    for must in [
        "converter.pa.weight",
        "converter.ca.weight",
        "converter.conv.weight",
        "fnet.trunk.conv1.weight",
        "cnet.trunk.conv1.weight",
        "update_block.gru08.convz.weight",
    ] {
        assert!(
            with.iter().any(|p| p == must),
            "no gradient reached {must}; without: {:?}",
            without
        );
    }
    // The teacher's parameters are not in the graph at all: no gradient exists for any of them.
    let tgrads = GradientsParams::from_module(&mut raw, &teacher);
    assert!(tgrads.is_empty());
    let after = teacher_weights(&teacher);
    assert_eq!(before, after);
}

#[test]
fn distillation_alone_moves_only_the_features_side() {
    // With only the distillation term, the GRU gets no gradient: it sits after the features.
    let dev = Device::flex();
    dev.seed(6);
    let ad = dev.clone().autodiff();
    let (b, h, w) = (1, 32, 64);
    let student = RaftStereo::new(&tiny(), &dev).fork(&ad).train();
    let v = cfdnet::student::Variant {
        clean: false,
        fog: false,
        dist: true,
        cont: false,
    };
    let fused: Tensor<4> = Tensor::zeros([2 * b, tiny().feature_dim, h / 8, w / 8], &ad);
    let terms = losses_at(&student, v, fused, (b, h, w), &ad);
    let grads = GradientsParams::from_grads(terms.total.backward(), &student);
    let (with, without) = grad_paths(&student, &grads);
    assert!(with.iter().any(|p| p == "fnet.trunk.conv1.weight"));
    assert!(
        without
            .iter()
            .any(|p| p == "update_block.gru08.convz.weight")
    );
    assert!(without.iter().any(|p| p == "cnet.trunk.conv1.weight"));
}

#[test]
fn save_load_gives_identical_outputs_for_student_and_teacher() {
    let dev = Device::flex();
    dev.seed(7);
    let dir = tempfile::tempdir().unwrap();
    let cfg = tiny();
    let meta = |kind| Meta {
        format: 1,
        kind,
        stage: "test".into(),
        network: cfg.clone(),
        teacher_context: ContextSource::Fog,
        separate_converters: true,
        step: 3,
        seed: 7,
        config_sha256: "x".into(),
    };
    let q = quad(1, 32, 64, &dev);
    let s = RaftStereo::new(&cfg, &dev);
    let want = s
        .forward(q.fog_left.clone(), q.fog_right.clone(), 3, true)
        .disparities[0]
        .clone();
    let p = dir.path().join("s.cfd");
    checkpoint::save(&p, &meta(Kind::Student), Network::Student(s), None).unwrap();
    let l = checkpoint::load(&p, &dev).unwrap();
    assert_eq!(l.meta, meta(Kind::Student));
    let Network::Student(s2) = l.network else {
        panic!()
    };
    let got = s2
        .forward(q.fog_left.clone(), q.fog_right.clone(), 3, true)
        .disparities[0]
        .clone();
    assert_eq!(want.into_data(), got.into_data());

    let t = Teacher::new(&cfg, ContextSource::Fog, true, &dev);
    assert!(t.fog_converter.is_some());
    let want = t.forward(&q, 2, true).refined.disparities[0].clone();
    let p = dir.path().join("t.cfd");
    checkpoint::save(&p, &meta(Kind::Teacher), Network::Teacher(t), None).unwrap();
    let Network::Teacher(t2) = checkpoint::load(&p, &dev).unwrap().network else {
        panic!()
    };
    assert_eq!(t2.context, ContextSource::Fog);
    assert_eq!(
        want.into_data(),
        t2.forward(&q, 2, true).refined.disparities[0]
            .clone()
            .into_data()
    );

    // A truncated or foreign file is refused with its name.
    let bytes = std::fs::read(&p).unwrap();
    std::fs::write(&p, &bytes[..bytes.len() / 2]).unwrap();
    let e = checkpoint::load(&p, &dev).err().unwrap().to_string();
    assert!(e.contains("t.cfd") && e.contains("truncated"), "{e}");
    std::fs::write(&p, b"PK\x03\x04 something else").unwrap();
    let e = checkpoint::load(&p, &dev).err().unwrap().to_string();
    assert!(e.contains("not a fogbench CFDNet weight file"), "{e}");
}
