//! Which crate writes a model as ONNX (`fogbench export`): the spec's network and weights
//! resolved as every command resolves them, then the network's own exporter.

use crate::catalogue::Model;
use crate::training::BoxError;
use matcher::{ModelSpec, StageKind};
use std::path::PathBuf;

/// An exported network.
pub struct Exported {
    /// The ONNX model's bytes.
    pub bytes: Vec<u8>,
    /// The iterations unrolled in it (`None`: a network without iterations).
    pub iters: Option<usize>,
    /// The weights it was written from.
    pub weights: PathBuf,
    /// The ONNX operator set it declares.
    pub opset: i64,
    /// Its inputs and outputs, in words.
    pub interface: &'static str,
}

const STEREO: &str = "inputs left, right [1, 3, H, W] RGB 0-255 (H, W multiples of 32), output disparity [1, 1, H, W]";
const JOINT: &str = "inputs left, right [1, 3, H, W] RGB 0-1 (H, W multiples of 64, FoggyStereo 32; onnx:FILE,range=1,pad=64,output=disparity), outputs disparity, transmission [1, 1, H, W], airlight [1, 1]";
const DEHAZER: &str = "input hazy [1, 3, H, W] RGB 0-1, output dehazed [1, 3, H, W] RGB 0-1";

/// The network `spec` names (`cfdnet`, `cfdnet:realistic`, `cfdnet:W.cfd`,
/// `raft-stereo:W.pth[,iters=N]`, `sdnet`, `ssmdnet:W`, `foggystereo`, a dehazer `ffa:W`, `aod:realistic`) as
/// ONNX, its inputs
/// `size` = (height, width) or dynamic.
pub fn export(spec: &str, size: Option<(usize, usize)>) -> Result<Exported, BoxError> {
    // A dehazer alone (`ffa:W`) is a stage, which a model spec only takes before a model.
    let head = spec.split([':', ',', '+']).next().unwrap_or_default();
    if let Some(kind) = StageKind::from_name(head)
        && !spec.contains('+')
    {
        let s = ModelSpec::parse_stage(spec)?;
        let Some(family) = crate::catalogue::stage_family(kind) else {
            return Err(format!("{spec}: {} is no network", kind.name()).into());
        };
        s.check_keys(&[])?;
        if s.arg.is_none() {
            return Err(format!("{spec}: needs the dehazer's weights ({}:W)", kind.name()).into());
        }
        let weights = crate::registry::weights(&s, &s.name, s.arg.as_deref())?;
        let bytes = dehaze::export::export_file(&weights, family.name(), size)?;
        return Ok(Exported {
            bytes,
            iters: None,
            weights,
            opset: onnx::export::OPSET,
            interface: DEHAZER,
        });
    }
    let s = ModelSpec::parse(spec)?;
    if !s.stages.is_empty() {
        return Err(format!(
            "{spec}: export writes one network (NAME:W), not a pipeline of stages"
        )
        .into());
    }
    let model = Model::from_name(&s.name)
        .ok_or_else(|| format!("{spec}: unknown model (fogbench models lists them)"))?;
    model
        .exportable()
        .map_err(|why| format!("{spec}: cannot export {}: {why}", model.name()))?;
    let weights = crate::registry::weights(&s, &s.name, s.arg.as_deref())?;
    if matches!(model, Model::Sdnet | Model::Ssmdnet | Model::FoggyStereo) {
        s.check_keys(&[])?;
        let holds = joint::inference::JointMatcher::open(spec, &weights, "cpu")?
            .config
            .name();
        if holds != s.name {
            return Err(format!(
                "{spec}: {} holds {holds}, not {}",
                weights.display(),
                s.name
            )
            .into());
        }
        return Ok(Exported {
            bytes: joint::export::export_file(&weights, size)?,
            iters: None,
            weights,
            opset: onnx::export::OPSET,
            interface: JOINT,
        });
    }
    s.check_keys(&["iters"])?;
    let iters: Option<usize> = match s.params.get("iters") {
        Some(_) => Some(s.get("iters", 0usize)?),
        None => None,
    };
    if iters == Some(0) {
        return Err(format!("{spec}: iters must be at least 1").into());
    }
    let (bytes, iters) = cfdnet::export::export_file(&weights, iters, size)?;
    Ok(Exported {
        bytes,
        iters: Some(iters),
        weights,
        opset: onnx::export::OPSET,
        interface: STEREO,
    })
}
