//! Names to models.

use crate::catalogue::{self, Family, Model};
use crate::external::{CommandModel, Predictions};
use baselines::bm::BmCost;
use baselines::sgm::cost::CostKind;
use baselines::{BlockMatching, BmParams, DcpParams, Dehazer, Sgm, SgmParams};
use matcher::{Matcher, ModelSpec, SpecError, StageKind};
use std::path::PathBuf;
use std::time::Duration;

/// Why a model spec did not give a model.
#[derive(Debug, thiserror::Error)]
pub enum ModelsError {
    /// The name does not parse.
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// The name parses but names no model the registry knows.
    #[error("unknown model {name:?}; known: {}", crate::catalogue::known_names())]
    Unknown {
        /// The model's name as parsed.
        name: String,
    },
    /// A parameter is unknown, malformed or out of range.
    #[error("model {model}: {reason}")]
    Build {
        /// The canonical spec.
        model: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A learned dehazing stage whose weights could not be opened as the dehazer it names.
    #[error("model {model}: {source}")]
    Dehazer {
        /// The canonical spec.
        model: String,
        /// The dehazer's error.
        #[source]
        source: Box<dehaze::DehazeError>,
    },
    /// The model's files could not be loaded (the source says why: a missing file, a bad header).
    #[error("model {model}")]
    Load {
        /// The canonical spec.
        model: String,
        /// The loader's error.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

impl ModelsError {
    /// The message with its causes (`model X: FILE: cannot open: …`), for callers that keep
    /// errors as text; each cause once, as many already quote their source.
    pub fn with_causes(&self) -> String {
        stereo_io::error::with_causes(self)
    }
}

fn load_err(spec: &ModelSpec, e: impl std::error::Error + Send + Sync + 'static) -> ModelsError {
    ModelsError::Load {
        model: spec.canonical(),
        source: Box::new(e),
    }
}

/// Parses `s` as a [`ModelSpec`] and builds it ([`build`]).
pub fn build_str(s: &str) -> Result<Box<dyn Matcher>, ModelsError> {
    build(&ModelSpec::parse(s)?)
}

fn bad(spec: &ModelSpec, reason: impl Into<String>) -> ModelsError {
    ModelsError::Build {
        model: spec.canonical(),
        reason: reason.into(),
    }
}

fn flag(spec: &ModelSpec, key: &str, default: bool) -> Result<bool, ModelsError> {
    match spec.params.get(key).map(String::as_str) {
        None => Ok(default),
        Some("1" | "true" | "yes") => Ok(true),
        Some("0" | "false" | "no") => Ok(false),
        Some(v) => Err(bad(spec, format!("{key}={v}: expected 0 or 1"))),
    }
}

fn sgm(spec: &ModelSpec) -> Result<Sgm, ModelsError> {
    spec.check_keys(Model::Sgm.keys())?;
    let d = SgmParams::default();
    let paths: usize = spec.get("paths", d.paths)?;
    if ![8, 4, 5, 3].contains(&paths) {
        return Err(bad(
            spec,
            "paths must be 5 or 3 (one pass, a few MB), or 8 or 4 (two sweeps over a 5·W·H·D-byte volume)",
        ));
    }
    let window = match spec.params.get("window") {
        None => d.census,
        Some(v) => {
            let (a, b) = v
                .split_once('x')
                .ok_or_else(|| bad(spec, "window takes WxH, e.g. 7x7"))?;
            let (a, b): (usize, usize) = (
                a.parse().map_err(|_| bad(spec, "bad window width"))?,
                b.parse().map_err(|_| bad(spec, "bad window height"))?,
            );
            if a % 2 == 0 || b % 2 == 0 || a * b - 1 > 64 {
                return Err(bad(
                    spec,
                    "census window sides must be odd with at most 65 pixels",
                ));
            }
            (a, b)
        }
    };
    let cost = match spec.params.get("cost").map(String::as_str) {
        None | Some("census") => CostKind::Census,
        Some("adcensus") => CostKind::AdCensus {
            lambda_census: 30.0,
            lambda_ad: 10.0,
        },
        Some(v) => return Err(bad(spec, format!("cost={v}: census or adcensus"))),
    };
    let p = SgmParams {
        max_disp: spec.get("disp", d.max_disp)?,
        paths,
        census: window,
        cost,
        p1: spec.get("p1", d.p1)?,
        p2: spec.get("p2", d.p2)?,
        adaptive_p2: flag(spec, "adaptive", d.adaptive_p2)?,
        uniqueness: spec.get("uniq", d.uniqueness)?,
        lr_max_diff: spec.get("lr", d.lr_max_diff)?,
        subpixel: flag(spec, "subpixel", d.subpixel)?,
        speckle_size: spec.get("speckle", d.speckle_size)?,
        speckle_range: spec.get("speckle_range", d.speckle_range)?,
        median: flag(spec, "median", d.median)?,
    };
    if p.max_disp < 2 || p.uniqueness >= 100 {
        return Err(bad(spec, "disp must be ≥ 2 and uniq < 100"));
    }
    Ok(Sgm::new(p))
}

fn bm(spec: &ModelSpec) -> Result<BlockMatching, ModelsError> {
    spec.check_keys(Model::Bm.keys())?;
    let d = BmParams::default();
    let cost = match spec.params.get("cost").map(String::as_str) {
        None | Some("sad") => BmCost::Sad,
        Some("census") => BmCost::Census,
        Some(v) => return Err(bad(spec, format!("cost={v}: sad or census"))),
    };
    let p = BmParams {
        max_disp: spec.get("disp", d.max_disp)?,
        radius: spec.get("radius", d.radius)?,
        cost,
        uniqueness: spec.get("uniq", d.uniqueness)?,
    };
    if p.max_disp < 2 || p.uniqueness >= 100 {
        return Err(bad(spec, "disp must be ≥ 2 and uniq < 100"));
    }
    Ok(BlockMatching { params: p })
}

/// The weights `NAME:ARG` names: the file ARG, else the shipped weights `NAME` (ARG absent) or
/// `NAME:ARG` (`cfdnet:teacher`) stand for.
pub(crate) fn weights(
    spec: &ModelSpec,
    name: &str,
    arg: Option<&str>,
) -> Result<PathBuf, ModelsError> {
    if let Some(a) = arg
        && std::path::Path::new(a).exists()
    {
        return Ok(PathBuf::from(a));
    }
    let key = match arg {
        Some(a) => format!("{name}:{a}"),
        None => name.to_string(),
    };
    match (assets::shipped(&key), arg) {
        (Some(s), _) => assets::path(s.file).map_err(|e| load_err(spec, e)),
        (None, Some(a)) => Ok(PathBuf::from(a)),
        (None, None) => Err(bad(
            spec,
            format!("{name}:PATH needs the weights (fogbench ships none for {name})"),
        )),
    }
}

fn network(spec: &ModelSpec, model: Model) -> Result<Box<dyn Matcher>, ModelsError> {
    spec.check_keys(model.keys())?;
    let path = weights(spec, &spec.name, spec.arg.as_deref())?;
    let iters: Option<usize> = match spec.params.get("iters") {
        Some(_) => Some(spec.get("iters", 0usize)?),
        None => None,
    };
    if iters == Some(0) {
        return Err(bad(spec, "iters must be at least 1"));
    }
    let device: String = spec.get("device", "cpu".to_string())?;
    let strict: u8 = spec.get("strict", 1u8)?;
    let m =
        cfdnet::inference::NetMatcher::open(&spec.canonical(), &path, iters, &device, strict != 0)
            .map_err(|e| load_err(spec, e))?;
    Ok(Box::new(m))
}

/// `sdnet:W`, `ssmdnet:W`, `foggystereo:W`: a joint dehaze-and-match network.
fn joint_network(spec: &ModelSpec, model: Model) -> Result<Box<dyn Matcher>, ModelsError> {
    spec.check_keys(model.keys())?;
    let path = weights(spec, &spec.name, spec.arg.as_deref())?;
    let device: String = spec.get("device", "cpu".to_string())?;
    let m = joint::inference::JointMatcher::open(&spec.canonical(), &path, &device)
        .map_err(|e| load_err(spec, e))?;
    if m.config.name() != spec.name {
        return Err(bad(
            spec,
            format!(
                "{} holds {}, not {}",
                path.display(),
                m.config.name(),
                spec.name
            ),
        ));
    }
    Ok(Box::new(m))
}

/// A learned dehazing stage (`ffa:W,device=…`, `aod:tiny`) opened: its weights (a file, or
/// the shipped ones a name stands for) must hold the network the stage names. `spec` is the
/// whole model, for errors.
fn open_stage(
    spec: &ModelSpec,
    stage: &ModelSpec,
    family: Family,
) -> Result<dehaze::inference::Dehazer, ModelsError> {
    let label = stage.name.as_str();
    if stage.arg.is_none() {
        return Err(bad(spec, format!("{label}: needs the dehazer's weights")));
    }
    let path = weights(spec, &stage.name, stage.arg.as_deref())?;
    let device: String = stage.get("device", "cpu".to_string())?;
    dehaze::inference::Dehazer::open_as(&path, &device, family.name())
        .map_err(|e| dehazer_err(spec, e))
}

/// A dehazing stage on its own: one image in, the dehazed image out.
pub type DehazeFn =
    Box<dyn Fn(&stereo_io::Image) -> Result<stereo_io::Image, dehaze::DehazeError> + Send + Sync>;

fn dehazer_err(spec: &ModelSpec, source: dehaze::DehazeError) -> ModelsError {
    ModelsError::Dehazer {
        model: spec.canonical(),
        source: Box::new(source),
    }
}

/// One dehazing stage given on its own (`dcp`, `ffa:W`, `ffa:tiny,device=wgpu`, `aod:W`), as
/// `fogbench dehaze --model` takes it: shipped names resolve as in `ffa:tiny+MODEL`.
pub fn dehazer_stage(text: &str) -> Result<DehazeFn, ModelsError> {
    let stage = ModelSpec::parse_stage(text)?;
    let Some(kind) = StageKind::from_name(&stage.name) else {
        return Err(bad(
            &stage,
            format!(
                "not a dehazing stage (known: {})",
                StageKind::ALL.map(StageKind::name).join(", ")
            ),
        ));
    };
    stage.check_keys(catalogue::stage_keys(kind))?;
    if !kind.takes_weights() && stage.arg.is_some() {
        return Err(bad(&stage, format!("{} takes no argument", kind.name())));
    }
    stage_fn(&stage, &stage, kind)
}

/// The function that runs stage `kind` (`stage` its spec, `spec` the whole model for errors).
fn stage_fn(spec: &ModelSpec, stage: &ModelSpec, kind: StageKind) -> Result<DehazeFn, ModelsError> {
    Ok(match catalogue::stage_family(kind) {
        None => Box::new(|img: &stereo_io::Image| {
            Ok(baselines::dcp::dehaze(img, &DcpParams::default()).image)
        }),
        Some(family) => {
            let d = open_stage(spec, stage, family)?;
            Box::new(move |img: &stereo_io::Image| d.dehaze(img))
        }
    })
}

/// The dehazer in front of a model (`dcp+…`, `ffa:W+…`, `aod:W+…`), for scoring its images;
/// `None` when the model dehazes nothing.
pub fn dehazer(spec: &str) -> Result<Option<DehazeFn>, ModelsError> {
    let spec = ModelSpec::parse(spec)?;
    let Some(first) = spec.stages.first() else {
        return Ok(None);
    };
    let st = ModelSpec::parse_stage(first)?;
    let Some(kind) = StageKind::from_name(&st.name) else {
        return Ok(None);
    };
    stage_fn(&spec, &st, kind).map(Some)
}

/// `MODEL,scale=F`: the model run at F times the input's resolution, its disparity rescaled
/// to the input's (matcher::Rescaled). Any model but `preds:`, whose files are at full size.
fn rescaled(spec: &ModelSpec) -> Result<Box<dyn Matcher>, ModelsError> {
    let scale: f64 = spec.get("scale", 1.0)?;
    if !(scale > 0.0 && scale <= 4.0) {
        return Err(bad(spec, format!("scale={scale}: a factor in (0, 4]")));
    }
    if Model::from_name(&spec.name).is_some_and(|m| !m.rescalable()) {
        return Err(bad(
            spec,
            "scale= cannot apply to preds: (the files are already at the input's size)",
        ));
    }
    let mut inner = spec.clone();
    inner.params.remove("scale");
    Ok(Box::new(matcher::Rescaled {
        label: spec.canonical(),
        scale,
        inner: build(&inner)?,
    }))
}

/// The model `spec` names, with its stages in front, ready to match.
pub fn build(spec: &ModelSpec) -> Result<Box<dyn Matcher>, ModelsError> {
    if let Some((first, rest)) = spec.stages.split_first() {
        let inner = ModelSpec {
            stages: rest.to_vec(),
            ..spec.clone()
        };
        let stage = ModelSpec::parse_stage(first).ok();
        let Some((st, kind)) = stage.and_then(|st| StageKind::from_name(&st.name).map(|k| (st, k)))
        else {
            return Err(bad(
                spec,
                format!(
                    "unknown pre-processing stage {first:?} (known: {})",
                    StageKind::ALL
                        .map(|k| catalogue::stage_usage(k).0.trim_end_matches("+MODEL"))
                        .join(", ")
                ),
            ));
        };
        st.check_keys(catalogue::stage_keys(kind))?;
        return match catalogue::stage_family(kind) {
            None => Ok(Box::new(Dehazer {
                params: DcpParams::default(),
                inner: build(&inner)?,
            })),
            Some(family) => {
                let inner = build(&inner)?;
                let dehazer = open_stage(spec, &st, family)?;
                Ok(Box::new(dehaze::inference::DehazeThenMatch {
                    label: first.clone(),
                    dehazer,
                    inner,
                }))
            }
        };
    }
    if spec.params.contains_key("scale") {
        return rescaled(spec);
    }
    let Some(model) = Model::from_name(&spec.name) else {
        return Err(ModelsError::Unknown {
            name: spec.name.clone(),
        });
    };
    match model {
        Model::Sgm => Ok(Box::new(sgm(spec)?)),
        Model::Bm => Ok(Box::new(bm(spec)?)),
        Model::Cfdnet | Model::RaftStereo => network(spec, model),
        Model::Sdnet | Model::Ssmdnet | Model::FoggyStereo => joint_network(spec, model),
        Model::Preds => {
            spec.check_keys(model.keys())?;
            Ok(Box::new(Predictions {
                dir: PathBuf::from(spec.arg.clone().unwrap_or_default()),
            }))
        }
        Model::Cmd => command(spec),
        Model::Onnx => onnx_network(spec),
    }
}

/// `onnx:MODEL.onnx[,left=…,right=…,output=…,range=…,flow=…,pad=…]`.
fn onnx_network(spec: &ModelSpec) -> Result<Box<dyn Matcher>, ModelsError> {
    spec.check_keys(Model::Onnx.keys())?;
    let Some(file) = spec.arg.as_deref() else {
        return Err(bad(spec, "onnx:MODEL.onnx needs the model file"));
    };
    let inputs = match (spec.params.get("left"), spec.params.get("right")) {
        (Some(l), Some(r)) => Some((l.clone(), r.clone())),
        (None, None) => None,
        _ => return Err(bad(spec, "left= and right= name the two inputs together")),
    };
    let range = match spec.params.get("range").map(String::as_str) {
        None | Some("255") => onnx::InputRange::Bytes,
        Some("1") => onnx::InputRange::Unit,
        Some("imagenet") => onnx::InputRange::ImageNet,
        Some(v) => return Err(bad(spec, format!("range={v}: 255, 1 or imagenet"))),
    };
    let kind = match flag(spec, "flow", false)? {
        true => onnx::OutputKind::Flow,
        false => onnx::OutputKind::Disparity,
    };
    let pad: usize = spec.get("pad", 32usize)?;
    if pad == 0 || pad > 1024 {
        return Err(bad(
            spec,
            format!("pad={pad}: a multiple from 1 (none) to 1024"),
        ));
    }
    let options = onnx::OnnxOptions {
        inputs,
        output: spec.params.get("output").cloned(),
        range,
        kind,
        pad,
    };
    let m = onnx::OnnxMatcher::open(&spec.canonical(), std::path::Path::new(file), options)
        .map_err(|e| load_err(spec, e))?;
    Ok(Box::new(m))
}

/// `cmd[timeout=S,ext=E,files=F]:COMMAND`.
fn command(spec: &ModelSpec) -> Result<Box<dyn Matcher>, ModelsError> {
    spec.check_keys(Model::Cmd.keys())?;
    let declared: Vec<PathBuf> = spec
        .params
        .get("files")
        .map(|f| f.split(',').map(|p| PathBuf::from(p.trim())).collect())
        .unwrap_or_default();
    if let Some(missing) = declared.iter().find(|p| !p.is_file()) {
        return Err(bad(
            spec,
            format!("files: {} is not a file", missing.display()),
        ));
    }
    let timeout: f64 = spec.get("timeout", 600.0)?;
    let ext: String = spec.get("ext", "pfm".to_string())?;
    if !["pfm", "npy", "png", "exr"].contains(&ext.as_str()) {
        return Err(bad(
            spec,
            format!("ext={ext}: the command's output must be pfm, npy, png or exr"),
        ));
    }
    // A week bounds it: past that a Duration stops being representable anyway.
    if !(timeout > 0.0 && timeout <= 604_800.0) {
        return Err(bad(
            spec,
            "timeout must be positive seconds, at most 604800 (a week)",
        ));
    }
    Ok(Box::new(CommandModel {
        template: spec.arg.clone().unwrap_or_default(),
        timeout: Duration::from_secs_f64(timeout),
        out_ext: ext,
        declared,
    }))
}
