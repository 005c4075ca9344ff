//! An exported stereo network as a [`Matcher`]: the pair converted as the export expects,
//! padded, run by tract (one plan per padded size, kept), the disparity cropped back.

use crate::error::OnnxError;
use matcher::{MatchError, Matcher, OutputVersion, StereoInput};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use stereo_io::{DisparityMap, Image};
use tract_linalg::multithread::{Executor, multithread_tract_scope};
use tract_onnx::prelude::*;

/// The version of what this adapter does around the runtime (conversion, padding, cropping,
/// the output's reading): bumped when the bytes it gives for one model and pair change.
pub const ONNX_OUTPUT: OutputVersion = OutputVersion {
    family: "onnx",
    version: 1,
    golden: "7c142983e2ec128aa51888f566c6fe531338851b9dc7f9c172a24bb8b740de5b",
    file: file!(),
};

/// The values the network's inputs take.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputRange {
    /// 0–255 (RAFT-Stereo, IGEV-Stereo and most stereo exports).
    Bytes,
    /// 0–1.
    Unit,
    /// 0–1, then ImageNet's per-channel mean and deviation removed (torchvision backbones).
    ImageNet,
}

/// What the network's output holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputKind {
    /// The left view's disparity, positive.
    Disparity,
    /// The horizontal flow from left to right, negative disparity (RAFT-Stereo's `flow_up`).
    Flow,
}

/// How the pair goes in and the disparity comes out.
#[derive(Clone, Debug, PartialEq)]
pub struct OnnxOptions {
    /// Names of the left and right inputs; `None`: the graph's first two inputs.
    pub inputs: Option<(String, String)>,
    /// Name of the output; `None`: the one output at the padded input's size.
    pub output: Option<String>,
    /// What the inputs' values are.
    pub range: InputRange,
    /// What the output is.
    pub kind: OutputKind,
    /// Sides are padded (replicating the border, split evenly as RAFT-Stereo's padder does) to
    /// a multiple of this; 1: no padding.
    pub pad: usize,
}

impl Default for OnnxOptions {
    fn default() -> Self {
        OnnxOptions {
            inputs: None,
            output: None,
            range: InputRange::Bytes,
            kind: OutputKind::Disparity,
            pad: 32,
        }
    }
}

/// Plans kept at once (one per padded size).
const MAX_PLANS: usize = 8;

/// A plan for one padded size, with the position of the chosen output.
struct Plan {
    runnable: Arc<TypedRunnableModel>,
    output: usize,
}

/// An ONNX stereo network, loaded once and planned per input size.
pub struct OnnxMatcher {
    label: String,
    path: PathBuf,
    options: OnnxOptions,
    model: InferenceModel,
    /// The graph inputs taking the left and right views, by position.
    inputs: (usize, usize),
    /// Each input's declared dimensions (`None`: symbolic or absent), by position.
    declared: Vec<Option<Vec<Option<i64>>>>,
    /// The external-data files the model reads.
    external: Vec<PathBuf>,
    plans: Mutex<HashMap<(usize, usize), Arc<Plan>>>,
}

/// Runs `f` (a call into the runtime), turning a panic into an error: a malformed file the
/// checks did not foresee must not take the process down.
fn guarded<T>(
    path: &Path,
    stage: &str,
    f: impl FnOnce() -> TractResult<T>,
) -> Result<T, OnnxError> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => r.map_err(|e| runtime(path, stage, &e)),
        Err(p) => {
            let why = p
                .downcast_ref::<&str>()
                .map(|s| (*s).to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            Err(OnnxError::Runtime {
                path: path.to_path_buf(),
                stage: stage.to_string(),
                reason: format!("the runtime failed on this file ({why})"),
            })
        }
    }
}

fn runtime(path: &Path, stage: &str, e: &TractError) -> OnnxError {
    OnnxError::Runtime {
        path: path.to_path_buf(),
        stage: stage.to_string(),
        reason: format!("{e:#}"),
    }
}

impl OnnxMatcher {
    /// Reads, checks and parses `path`; `label` names it in tables and caches.
    pub fn open(label: &str, path: &Path, options: OnnxOptions) -> Result<Self, OnnxError> {
        if options.pad == 0 {
            return Err(OnnxError::Interface {
                path: path.to_path_buf(),
                reason: "pad must be at least 1 (1: no padding)".into(),
            });
        }
        let checked = crate::check::read_model(path)?;
        let proto = checked.proto;
        let dir = path
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let parsed = guarded(path, "loading", || {
            tract_onnx::onnx().parse(&proto, dir.to_str())
        })?;
        if !parsed.unresolved_inputs.is_empty() {
            return Err(OnnxError::Interface {
                path: path.to_path_buf(),
                reason: format!("unresolved inputs {:?}", parsed.unresolved_inputs),
            });
        }
        let model = parsed.model;
        let names: Vec<String> = model
            .input_outlets()
            .map_err(|e| runtime(path, "loading", &e))?
            .iter()
            .map(|o| model.node(o.node).name.clone())
            .collect();
        let interface = |reason: String| OnnxError::Interface {
            path: path.to_path_buf(),
            reason,
        };
        let inputs = match &options.inputs {
            None if names.len() == 2 => (0, 1),
            None => {
                return Err(interface(format!(
                    "a stereo network takes two inputs (left, right); the file declares {} ({}); name them with left=…,right=…",
                    names.len(),
                    names.join(", ")
                )));
            }
            Some((l, r)) => {
                let find = |n: &str| {
                    names.iter().position(|x| x == n).ok_or_else(|| {
                        interface(format!(
                            "no input {n:?}: the file declares {}",
                            names.join(", ")
                        ))
                    })
                };
                if names.len() != 2 {
                    return Err(interface(format!(
                        "the network takes {} inputs ({}); only two-input networks run here",
                        names.len(),
                        names.join(", ")
                    )));
                }
                (find(l)?, find(r)?)
            }
        };
        if inputs.0 == inputs.1 {
            return Err(interface("left and right name the same input".into()));
        }
        let declared = names.iter().map(|n| declared_dims(&proto, n)).collect();
        Ok(OnnxMatcher {
            label: label.to_string(),
            path: path.to_path_buf(),
            options,
            model,
            inputs,
            declared,
            external: checked.external,
            plans: Mutex::new(HashMap::new()),
        })
    }

    /// The plan for padded inputs of `h`×`w`, made once.
    fn plan(&self, h: usize, w: usize) -> Result<Arc<Plan>, OnnxError> {
        if let Some(p) = self.plans.lock().ok().and_then(|m| m.get(&(h, w)).cloned()) {
            return Ok(p);
        }
        let stage = format!("preparing {w}×{h}");
        for (i, side) in [(self.inputs.0, "left"), (self.inputs.1, "right")] {
            if let Some(Some(dims)) = self.declared.get(i) {
                let want = [1, 3, h as i64, w as i64];
                let fits =
                    dims.len() == 4 && dims.iter().zip(want).all(|(d, w)| d.is_none_or(|d| d == w));
                if !fits {
                    let shown: Vec<String> = dims
                        .iter()
                        .map(|d| d.map_or_else(|| "?".to_string(), |d| d.to_string()))
                        .collect();
                    return Err(OnnxError::Interface {
                        path: self.path.clone(),
                        reason: format!(
                            "the {side} input is declared [{}]; this pair needs [1, 3, {h}, {w}] (NCHW, padded to a multiple of {}): export with dynamic sides, or give pairs of the declared size",
                            shown.join(", "),
                            self.options.pad
                        ),
                    });
                }
            }
        }
        let fact = f32::fact([1, 3, h, w]);
        let mut model = self.model.clone();
        let (l, r) = self.inputs;
        let typed = guarded(&self.path, &stage, move || {
            model.set_input_fact(l, fact.clone().into())?;
            model.set_input_fact(r, fact.into())?;
            model.into_typed()
        })?;
        // Every tensor the plan will make, against memory, before any is made.
        for node in typed.nodes() {
            for o in &node.outputs {
                if let Some(shape) = o.fact.shape.as_concrete() {
                    let n = shape.iter().fold(1u64, |a, &d| a.saturating_mul(d as u64));
                    stereo_io::memory::ensure_fits(
                        n.saturating_mul(8),
                        &format!("{}: node {:?} at {w}×{h}", self.path.display(), node.name),
                    )
                    .map_err(|e| OnnxError::Refused {
                        path: self.path.clone(),
                        reason: e.to_string(),
                    })?;
                }
            }
        }
        let optimized = guarded(&self.path, &stage, move || typed.into_optimized())?;
        let output = self.choose_output(&optimized, h, w)?;
        let runnable = guarded(&self.path, &stage, move || optimized.into_runnable())?;
        let plan = Arc::new(Plan { runnable, output });
        if let Ok(mut m) = self.plans.lock() {
            // A dataset of many sizes keeps the latest few plans, not one per size.
            if m.len() >= MAX_PLANS {
                m.clear();
            }
            m.insert((h, w), plan.clone());
        }
        Ok(plan)
    }

    /// The output that holds the disparity at `h`×`w`.
    fn choose_output(&self, model: &TypedModel, h: usize, w: usize) -> Result<usize, OnnxError> {
        let outlets = model
            .output_outlets()
            .map_err(|e| runtime(&self.path, "outputs", &e))?;
        let described: Vec<(String, Option<Vec<usize>>)> = outlets
            .iter()
            .map(|o| {
                let name = model
                    .outlet_label(*o)
                    .map_or_else(|| model.node(o.node).name.clone(), str::to_string);
                let shape = model
                    .outlet_fact(*o)
                    .ok()
                    .and_then(|f| f.shape.as_concrete().map(<[usize]>::to_vec));
                (name, shape)
            })
            .collect();
        let list = || {
            described
                .iter()
                .map(|(n, s)| format!("{n} {s:?}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let interface = |reason: String| OnnxError::Interface {
            path: self.path.clone(),
            reason,
        };
        let full = |s: &Option<Vec<usize>>| {
            s.as_ref()
                .is_some_and(|s| s.len() >= 2 && s[s.len() - 2..] == [h, w] && disparity_plane(s))
        };
        let chosen = match &self.options.output {
            Some(name) => {
                let i = described
                    .iter()
                    .position(|(n, _)| n == name)
                    .ok_or_else(|| {
                        interface(format!("no output {name:?}: the file has {}", list()))
                    })?;
                if !full(&described[i].1) {
                    return Err(interface(format!(
                        "output {name:?} is {:?}; expected the disparity at the padded input's size, [1, 1, {h}, {w}] (or [1, {h}, {w}], [{h}, {w}], or a flow [1, 2, {h}, {w}])",
                        described[i].1
                    )));
                }
                Ok(i)
            }
            None => {
                let at_size: Vec<usize> = (0..described.len())
                    .filter(|&i| full(&described[i].1))
                    .collect();
                match at_size.as_slice() {
                    [i] => Ok(*i),
                    [] => Err(interface(format!(
                        "no output is a disparity at the padded input's size {w}×{h} ([1, 1, {h}, {w}] or [1, 2, {h}, {w}]); the file has {}; choose one with output=…",
                        list()
                    ))),
                    _ => Err(interface(format!(
                        "several outputs are at the padded input's size ({}); choose the disparity with output=…",
                        list()
                    ))),
                }
            }
        }?;
        let two_planes = described[chosen]
            .1
            .as_ref()
            .is_some_and(|s| s.len() == 4 && s[1] == 2);
        if two_planes && self.options.kind != OutputKind::Flow {
            return Err(interface(format!(
                "output {:?} has two planes: a flow (RAFT-Stereo's flow_up, negative disparity); pass flow=1",
                described[chosen].0
            )));
        }
        Ok(chosen)
    }

    /// The padded, converted NCHW tensor of `img`.
    fn tensor(&self, img: &Image, h: usize, w: usize, top: usize, left: usize) -> Tensor {
        const MEAN: [f32; 3] = [0.485, 0.456, 0.406];
        const STD: [f32; 3] = [0.229, 0.224, 0.225];
        let (iw, ih) = (img.width, img.height);
        let mut data = vec![0f32; 3 * h * w];
        for c in 0..3 {
            let src_c = if img.channels == 1 { 0 } else { c };
            for y in 0..h {
                let sy = y.saturating_sub(top).min(ih - 1);
                let row = &mut data[(c * h + y) * w..(c * h + y + 1) * w];
                for (x, v) in row.iter_mut().enumerate() {
                    let sx = x.saturating_sub(left).min(iw - 1);
                    let u = img.data[(sy * iw + sx) * img.channels + src_c];
                    *v = match self.options.range {
                        InputRange::Bytes => u * 255.0,
                        InputRange::Unit => u,
                        InputRange::ImageNet => (u - MEAN[c]) / STD[c],
                    };
                }
            }
        }
        // The shape and the data agree by construction.
        Tensor::from_shape(&[1, 3, h, w], &data).unwrap_or_else(|_| Tensor::default())
    }
}

/// The dimensions graph input `name` declares (`None` per symbolic side); `None` when it
/// declares no shape.
fn declared_dims(proto: &tract_onnx::pb::ModelProto, name: &str) -> Option<Vec<Option<i64>>> {
    use tract_onnx::pb::tensor_shape_proto::dimension::Value as Dim;
    use tract_onnx::pb::type_proto::Value;
    let input = proto
        .graph
        .as_ref()?
        .input
        .iter()
        .find(|i| i.name == name)?;
    let Some(Value::TensorType(t)) = input.r#type.as_ref()?.value.as_ref() else {
        return None;
    };
    let shape = t.shape.as_ref()?;
    Some(
        shape
            .dim
            .iter()
            .map(|d| match d.value {
                Some(Dim::DimValue(v)) => Some(v),
                _ => None,
            })
            .collect(),
    )
}

/// Whether a shape is one disparity plane (or a flow's two): [H, W], [1, H, W], [1, 1|2, H, W].
fn disparity_plane(s: &[usize]) -> bool {
    match s.len() {
        2 => true,
        3 => s[0] == 1,
        4 => s[0] == 1 && (s[1] == 1 || s[1] == 2),
        _ => false,
    }
}

/// The padded size of `n`: the next multiple of `m`.
fn padded(n: usize, m: usize) -> usize {
    n.div_ceil(m) * m
}

impl Matcher for OnnxMatcher {
    fn name(&self) -> String {
        self.label.clone()
    }

    fn files(&self) -> Vec<PathBuf> {
        std::iter::once(self.path.clone())
            .chain(self.external.iter().cloned())
            .collect()
    }

    fn output_versions(&self) -> Vec<OutputVersion> {
        vec![ONNX_OUTPUT]
    }

    fn predict(&self, input: &StereoInput) -> Result<DisparityMap, MatchError> {
        input.check_sizes()?;
        let (iw, ih) = (input.left.width, input.left.height);
        let (w, h) = (padded(iw, self.options.pad), padded(ih, self.options.pad));
        let (left, top) = ((w - iw) / 2, (h - ih) / 2);
        let fail = |e: OnnxError| MatchError::Failed {
            model: self.label.clone(),
            source: Box::new(e),
        };
        let plan = self.plan(h, w).map_err(fail)?;
        let mut feed: Vec<Option<TValue>> = vec![None, None];
        feed[self.inputs.0] = Some(self.tensor(input.left, h, w, top, left).into());
        feed[self.inputs.1] = Some(self.tensor(input.right, h, w, top, left).into());
        let feed: TVec<TValue> = feed.into_iter().flatten().collect();
        // On rayon's global pool, the one `--threads` sizes: tract's matrix products split
        // their output panels over it (each value is still one thread's sum, so the bytes do
        // not depend on the thread count).
        let outputs = guarded(&self.path, "running", || {
            multithread_tract_scope(Executor::RayonGlobal, || plan.runnable.run(feed))
        })
        .map_err(fail)?;
        let out = outputs.get(plan.output).ok_or_else(|| MatchError::Model {
            model: self.label.clone(),
            reason: format!("{}: the chosen output is missing", self.path.display()),
        })?;
        let view = out
            .to_plain_array_view::<f32>()
            .map_err(|e| fail(runtime(&self.path, "reading the output", &e)))?;
        let flat: Vec<f32> = view.iter().copied().collect();
        // The first plane: the disparity, or a flow's horizontal component.
        let sign = match self.options.kind {
            OutputKind::Disparity => 1.0,
            OutputKind::Flow => -1.0,
        };
        let mut data = Vec::with_capacity(iw * ih);
        for y in 0..ih {
            let row = &flat[(y + top) * w + left..(y + top) * w + left + iw];
            data.extend(row.iter().map(|&v| sign * v));
        }
        Ok(DisparityMap {
            width: iw,
            height: ih,
            data,
        })
    }
}
