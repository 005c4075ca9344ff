//! Writes tiny valid `.cfd` seeds (student and teacher, ~64 KB each) for the `cfd` fuzz
//! target. Built by `cargo +nightly fuzz build --features burn`; run
//! `target/x86_64-unknown-linux-gnu/release/tiny_cfd seeds/cfd`.
use cfdnet::checkpoint::{self, Kind, Meta, Network};
use cfdnet::teacher::{ContextSource, Teacher};
use cfdnet::{ConverterKind, RaftStereo, RaftStereoConfig};
use std::path::PathBuf;

fn main() {
    let out = PathBuf::from(std::env::args().nth(1).expect("usage: tiny_cfd <out-dir>"));
    std::fs::create_dir_all(&out).unwrap();
    let dev = cfdnet::device::device("cpu").unwrap();
    let base = RaftStereoConfig::preset("tiny")
        .unwrap()
        .with_hidden_dims(vec![4, 4])
        .with_encoder_dims(vec![4, 4, 4])
        .with_feature_dim(4)
        .with_motion_dim(4)
        .with_head_dim(4)
        .with_corr_levels(1)
        .with_corr_radius(1)
        .with_iters(1);
    let variants = [
        ("student-none", base.clone().with_converter(ConverterKind::None), Kind::Student),
        ("student-paper", base.clone().with_converter_reduction(2), Kind::Student),
        ("teacher", base.clone().with_converter_reduction(2), Kind::Teacher),
    ];
    for (name, cfg, kind) in variants {
        cfg.validate().unwrap();
        let meta = Meta {
            format: 1,
            kind,
            stage: "fuzz-seed".into(),
            network: cfg.clone(),
            teacher_context: ContextSource::Fog,
            separate_converters: true,
            step: 0,
            seed: 1,
            config_sha256: "x".into(),
        };
        let net = match kind {
            Kind::Student => Network::Student(RaftStereo::new(&cfg, &dev)),
            Kind::Teacher => Network::Teacher(Teacher::new(&cfg, ContextSource::Fog, true, &dev)),
        };
        let p = out.join(format!("{name}.cfd"));
        checkpoint::save(&p, &meta, net, None).unwrap();
        let l = checkpoint::load(&p, &dev).unwrap();
        assert_eq!(l.meta, meta);
        println!("{} {} bytes", p.display(), std::fs::metadata(&p).unwrap().len());
    }
}
