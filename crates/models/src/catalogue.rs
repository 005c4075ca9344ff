//! The model catalogue: every kind of model fogbench builds ([`Model`]), every dehazing stage's
//! network ([`stage_family`]) and every network `fogbench train` trains ([`Family`]), each fact
//! a method with one exhaustive match, so a new model is one variant and the compiler lists
//! every place it touches (the pattern of image-rs's `ImageFormat`). The parameter defaults
//! printed by `fogbench models` come from the models' own `Default`s.

use baselines::{BmParams, SgmParams};
use matcher::StageKind;

/// A model's kind: the name of a spec's last stage (`sgm` in `dcp+sgm:disp=128`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Model {
    /// Semi-global matching.
    Sgm,
    /// Block matching.
    Bm,
    /// A CFDNet student or teacher (`.cfd`).
    Cfdnet,
    /// RAFT-Stereo from official or converted weights.
    RaftStereo,
    /// SDNet, a joint dehaze-and-match network.
    Sdnet,
    /// SSMDNet, a joint dehaze-and-match network.
    Ssmdnet,
    /// FoggyStereo, a joint dehaze-and-match network.
    FoggyStereo,
    /// Predictions another program wrote.
    Preds,
    /// A command run per pair.
    Cmd,
    /// A stereo network exported to ONNX, run in-process on the CPU.
    Onnx,
}

impl Model {
    /// Every model, in the order `fogbench models` lists them.
    pub const ALL: [Model; 10] = [
        Model::Sgm,
        Model::Bm,
        Model::Cfdnet,
        Model::RaftStereo,
        Model::Sdnet,
        Model::Ssmdnet,
        Model::FoggyStereo,
        Model::Onnx,
        Model::Preds,
        Model::Cmd,
    ];

    /// Its name in a spec.
    pub fn name(self) -> &'static str {
        match self {
            Model::Sgm => "sgm",
            Model::Bm => "bm",
            Model::Cfdnet => "cfdnet",
            Model::RaftStereo => "raft-stereo",
            Model::Sdnet => "sdnet",
            Model::Ssmdnet => "ssmdnet",
            Model::FoggyStereo => "foggystereo",
            Model::Preds => "preds",
            Model::Cmd => "cmd",
            Model::Onnx => "onnx",
        }
    }

    /// The model called `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }

    /// The parameters it takes besides `scale` (which every model but `preds` takes).
    pub fn keys(self) -> &'static [&'static str] {
        match self {
            Model::Sgm => &[
                "paths",
                "disp",
                "window",
                "cost",
                "p1",
                "p2",
                "adaptive",
                "uniq",
                "lr",
                "speckle",
                "speckle_range",
                "median",
                "subpixel",
            ],
            Model::Bm => &["disp", "radius", "cost", "uniq"],
            Model::Cfdnet | Model::RaftStereo => &["iters", "device", "strict"],
            Model::Sdnet | Model::Ssmdnet | Model::FoggyStereo => &["device"],
            Model::Preds => &[],
            Model::Cmd => &["timeout", "ext", "files"],
            Model::Onnx => &["left", "right", "output", "range", "flow", "pad"],
        }
    }

    /// Whether it runs on a burn device (`device=` moves it; `predict --device` and `bench
    /// --device` set it).
    pub fn is_network(self) -> bool {
        match self {
            Model::Cfdnet
            | Model::RaftStereo
            | Model::Sdnet
            | Model::Ssmdnet
            | Model::FoggyStereo => true,
            Model::Sgm | Model::Bm | Model::Preds | Model::Cmd | Model::Onnx => false,
        }
    }

    /// Whether `scale=` applies (the model runs on a resized pair): not to `preds:`, whose
    /// files are at the input's size.
    pub fn rescalable(self) -> bool {
        match self {
            Model::Preds => false,
            Model::Sgm
            | Model::Bm
            | Model::Cfdnet
            | Model::RaftStereo
            | Model::Sdnet
            | Model::Ssmdnet
            | Model::FoggyStereo
            | Model::Cmd
            | Model::Onnx => true,
        }
    }

    /// Whether `fogbench export` writes it as ONNX; the reason where it does not.
    pub fn exportable(self) -> Result<(), &'static str> {
        match self {
            Model::Cfdnet
            | Model::RaftStereo
            | Model::Sdnet
            | Model::Ssmdnet
            | Model::FoggyStereo => Ok(()),
            Model::Sgm | Model::Bm => Err("a classical matcher, not a network"),
            Model::Preds | Model::Cmd => Err("a model defined outside fogbench"),
            Model::Onnx => Err("already an ONNX file"),
        }
    }

    /// The network family `fogbench train` trains its weights as (`network = …` in a config);
    /// RAFT-Stereo is CFDNet's teacher network and trains as `cfdnet`.
    pub fn trained_as(self) -> Option<Family> {
        match self {
            Model::Cfdnet | Model::RaftStereo => Some(Family::Cfdnet),
            Model::Sdnet => Some(Family::Sdnet),
            Model::Ssmdnet => Some(Family::Ssmdnet),
            Model::FoggyStereo => Some(Family::FoggyStereo),
            Model::Sgm | Model::Bm | Model::Preds | Model::Cmd | Model::Onnx => None,
        }
    }

    /// The spec's shape with every parameter and its default, for `fogbench models`.
    pub fn usage(self) -> String {
        match self {
            Model::Sgm => {
                let d = SgmParams::default();
                let paths: Vec<String> = std::iter::once(d.paths)
                    .chain([5, 3, 8, 4].into_iter().filter(|p| *p != d.paths))
                    .map(|p| p.to_string())
                    .collect();
                let cost = match d.cost {
                    baselines::sgm::cost::CostKind::Census => "census|adcensus",
                    baselines::sgm::cost::CostKind::AdCensus { .. } => "adcensus|census",
                };
                format!(
                    "sgm[:paths={},disp={},window={}x{},cost={cost},p1={},p2={},adaptive={},\
                     uniq={},lr={},speckle={},speckle_range={},median={},subpixel={}]",
                    paths.join("|"),
                    d.max_disp,
                    d.census.0,
                    d.census.1,
                    d.p1,
                    d.p2,
                    u8::from(d.adaptive_p2),
                    d.uniqueness,
                    d.lr_max_diff,
                    d.speckle_size,
                    d.speckle_range,
                    u8::from(d.median),
                    u8::from(d.subpixel),
                )
            }
            Model::Bm => {
                let d = BmParams::default();
                let cost = match d.cost {
                    baselines::bm::BmCost::Sad => "sad|census",
                    baselines::bm::BmCost::Census => "census|sad",
                };
                format!(
                    "bm[:disp={},radius={},cost={cost},uniq={}]",
                    d.max_disp, d.radius, d.uniqueness
                )
            }
            Model::Cfdnet => "cfdnet:WEIGHTS[,iters=N,scale=1,device=cpu|ndarray|wgpu|cuda]".into(),
            Model::RaftStereo => "raft-stereo:PATH[,iters=32,device=cpu,strict=1]".into(),
            Model::Sdnet | Model::Ssmdnet | Model::FoggyStereo => {
                format!("{}:WEIGHTS[,device=cpu]", self.name())
            }
            Model::Preds => "preds:DIR".into(),
            Model::Cmd => "cmd[timeout=S,ext=E,files=F,…]:COMMAND".into(),
            Model::Onnx => {
                "onnx:MODEL.onnx[,left=NAME,right=NAME,output=NAME,range=255|1|imagenet,flow=0|1,pad=32]"
                    .into()
            }
        }
    }

    /// The short form of [`Model::usage`] for error messages.
    pub fn short(self) -> &'static str {
        match self {
            Model::Sgm => "sgm",
            Model::Bm => "bm",
            Model::Cfdnet => "cfdnet:WEIGHTS",
            Model::RaftStereo => "raft-stereo:PATH",
            Model::Sdnet => "sdnet:WEIGHTS",
            Model::Ssmdnet => "ssmdnet:WEIGHTS",
            Model::FoggyStereo => "foggystereo:WEIGHTS",
            Model::Preds => "preds:DIR",
            Model::Cmd => "cmd[timeout=S,ext=E,files=F,…]:COMMAND",
            Model::Onnx => "onnx:MODEL.onnx",
        }
    }

    /// What it is, one line.
    pub fn summary(self) -> &'static str {
        match self {
            Model::Sgm => "semi-global matching (Hirschmüller 2008) on census costs",
            Model::Bm => "block matching, winner-takes-all",
            Model::Cfdnet => {
                "a CFDNet student or teacher trained by `fogbench train` (.cfd); a teacher needs the clean pair too; `cfdnet` alone is the shipped small student, `cfdnet:teacher` its teacher"
            }
            Model::RaftStereo => {
                "RAFT-Stereo from an official .pth (configuration read off its keys) or a converted .cfd"
            }
            Model::Sdnet => {
                "SDNet (Song et al. 2018, as the DSSMD code re-implements it) trained by `fogbench train`: joint disparity, transmission and airlight; `sdnet` alone is the shipped tiny one"
            }
            Model::Ssmdnet => {
                "SSMDNet (Song et al. 2020, as the DSSMD code re-implements it) trained by `fogbench train`: joint disparity, transmission and airlight; `ssmdnet` alone is the shipped tiny one"
            }
            Model::FoggyStereo => {
                "FoggyStereo (Yao & Yu 2022, re-implemented from its supplement) trained by `fogbench train`: cost and fog volumes, disparity, extinction and airlight; `foggystereo` alone is the shipped tiny one"
            }
            Model::Preds => "predictions from another program: DIR/<sample id>.{pfm,png,npy,exr}",
            Model::Cmd => {
                "runs COMMAND per pair with {left} {right} {out} substituted (default timeout 600 s, out .pfm); files= lists what it reads (modules, weights) so caches notice edits"
            }
            Model::Onnx => {
                "a stereo network exported to ONNX, run in-process on the CPU: inputs left, right (default: the first two) as NCHW floats in 0–255, 0–1 or ImageNet-normalised, both padded to a multiple of pad; output (default: the one output at the input's size) a disparity, or with flow=1 a horizontal flow (negative disparity, RAFT-Stereo's flow_up); docs/onnx.md"
            }
        }
    }
}

/// The network a dehazing stage runs (`None` for the dark-channel prior, which is no network).
pub fn stage_family(stage: StageKind) -> Option<Family> {
    match stage {
        StageKind::Dcp => None,
        StageKind::Ffa => Some(Family::FfaNet),
        StageKind::Aod => Some(Family::AodNet),
    }
}

/// The parameters a stage takes.
pub fn stage_keys(stage: StageKind) -> &'static [&'static str] {
    match stage {
        StageKind::Dcp => &[],
        StageKind::Ffa | StageKind::Aod => &["device"],
    }
}

/// A stage's spec shape and what it is, for `fogbench models`.
pub fn stage_usage(stage: StageKind) -> (&'static str, &'static str, &'static str) {
    match stage {
        StageKind::Dcp => (
            "dcp+MODEL",
            "dcp+MODEL",
            "dark-channel-prior dehazing (He et al. 2009) of both views, then MODEL",
        ),
        StageKind::Ffa => (
            "ffa:WEIGHTS+MODEL",
            "ffa:WEIGHTS[,device=cpu]+MODEL",
            "FFA-Net (Qin et al. 2020) trained by `fogbench train` dehazes both views, then MODEL (`ffa:tiny` is the shipped one)",
        ),
        StageKind::Aod => (
            "aod:WEIGHTS+MODEL",
            "aod:WEIGHTS[,device=cpu]+MODEL",
            "AOD-Net (Li et al. 2017) trained by `fogbench train` dehazes both views, then MODEL (`aod:tiny` is the shipped one)",
        ),
    }
}

/// A network `fogbench train` trains: the `network` key of a training config.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Family {
    /// CFDNet (and RAFT-Stereo, its teacher): crates/cfdnet.
    Cfdnet,
    /// AOD-Net: crates/dehaze.
    AodNet,
    /// FFA-Net: crates/dehaze.
    FfaNet,
    /// SDNet: crates/joint.
    Sdnet,
    /// SSMDNet: crates/joint.
    Ssmdnet,
    /// FoggyStereo: crates/joint.
    FoggyStereo,
}

impl Family {
    /// Every family, in the order errors list them.
    pub const ALL: [Family; 6] = [
        Family::Cfdnet,
        Family::AodNet,
        Family::FfaNet,
        Family::Sdnet,
        Family::Ssmdnet,
        Family::FoggyStereo,
    ];

    /// Its `network = …` value, which is also the name its weight files record.
    pub fn name(self) -> &'static str {
        match self {
            Family::Cfdnet => "cfdnet",
            Family::AodNet => "aod-net",
            Family::FfaNet => "ffa-net",
            Family::Sdnet => "sdnet",
            Family::Ssmdnet => "ssmdnet",
            Family::FoggyStereo => "foggystereo",
        }
    }

    /// The family called `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|f| f.name() == name)
    }
}

/// Every name the catalogue knows, for errors: the models, then the stages.
pub fn known_names() -> String {
    let models = Model::ALL.iter().map(|m| m.short());
    let stages = StageKind::ALL.iter().map(|s| stage_usage(*s).0);
    models.chain(stages).collect::<Vec<_>>().join(", ")
}

/// One line per model and stage for `fogbench models`: its spec with parameters and
/// defaults, and what it is.
pub fn describe() -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = Vec::new();
    for m in Model::ALL {
        if m == Model::Preds {
            // The stages and `scale=` read best between the matchers and the outside models.
            for s in StageKind::ALL {
                let (_, usage, what) = stage_usage(s);
                out.push((usage.into(), what.into()));
            }
        }
        out.push((m.usage(), m.summary().into()));
        if m == Model::Preds {
            out.push((
                "MODEL[,scale=F]".into(),
                "any model but preds: run at F × the input's resolution, its disparity rescaled to the input's (RAFT-Stereo's practice on Middlebury; how to choose F: docs/cfdnet.md, Inference beyond the trained range)".into(),
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `key=first-alternative` for every parameter in a usage line's brackets.
    fn printed_defaults(usage: &str) -> Vec<String> {
        let inner = usage
            .split_once("[:")
            .and_then(|(_, r)| r.strip_suffix(']'))
            .expect("a bracketed parameter list");
        inner
            .split(',')
            .map(|kv| {
                let (k, v) = kv.split_once('=').expect("key=value");
                format!("{k}={}", v.split('|').next().unwrap())
            })
            .collect()
    }

    #[test]
    fn printed_defaults_are_the_models_own() {
        // Spelling every printed default out must build the same model as the bare name.
        for m in [Model::Sgm, Model::Bm] {
            let usage = m.usage();
            let defaults = printed_defaults(&usage);
            assert_eq!(defaults.len(), m.keys().len(), "{usage}: every key printed");
            let id = |s: &str| crate::identity(s, Some(crate::build_str(s).unwrap().as_ref()));
            let spelled = format!("{}:{}", m.name(), defaults.join(","));
            assert_eq!(id(m.name()), id(&spelled), "{spelled}");
        }
    }

    #[test]
    fn every_name_round_trips_and_builds_or_names_what_it_needs() {
        for m in Model::ALL {
            assert_eq!(Model::from_name(m.name()), Some(m));
            // An unknown key is refused by every model, naming the key.
            let spec = match m {
                Model::Preds => "preds[zz=1]:/tmp".to_string(),
                Model::Cmd => "cmd[zz=1]:true".to_string(),
                _ => format!("{}:zz=1", m.name()),
            };
            let e = crate::build_str(&spec).err().map(|e| e.to_string());
            assert!(
                e.as_deref().is_some_and(|e| e.contains("zz")),
                "{spec}: {e:?}"
            );
        }
        for f in Family::ALL {
            assert_eq!(Family::from_name(f.name()), Some(f));
        }
        for s in StageKind::ALL {
            assert_eq!(StageKind::from_name(s.name()), Some(s));
            assert_eq!(stage_family(s).is_some(), s.takes_weights());
        }
        // Every network trains as some family; nothing else does.
        for m in Model::ALL {
            assert_eq!(m.is_network(), m.trained_as().is_some(), "{m:?}");
        }
        let known = known_names();
        for m in Model::ALL {
            assert!(known.contains(m.short()), "{known}");
        }
    }
}
