//! Reading an ONNX file as untrusted input: everything the runtime would trust is checked
//! first, so a hostile or broken file is a clear error, never a panic, an escape from its
//! folder or an allocation of more memory than there is.
//!
//! Checked, in every graph and subgraph: each tensor's declared size against the bytes that
//! back it (inline or external) and against the memory available; external data only as a
//! relative path inside the model's folder, within its file; data types the runtime loads;
//! operators the runtime implements; and the output sizes of the operators that make tensors
//! from a constant shape (ConstantOfShape, Expand, Tile, Range, Resize) against memory.

use crate::error::OnnxError;
use prost::Message;
use std::collections::{BTreeSet, HashMap};
use std::path::{Component, Path, PathBuf};
use tract_onnx::pb::tensor_proto::DataType;
use tract_onnx::pb::{GraphProto, ModelProto, NodeProto, TensorProto};

/// How deep subgraphs (If, Loop, Scan bodies) may nest: a bound on recursion.
const MAX_DEPTH: usize = 32;

/// A model file that passed the checks.
#[derive(Debug)]
pub struct Checked {
    /// The model, ready for the runtime.
    pub proto: ModelProto,
    /// The external-data files its tensors read (resolved, sorted): what its output depends
    /// on besides the model file.
    pub external: Vec<PathBuf>,
}

/// Reads and checks `path`.
pub fn read_model(path: &Path) -> Result<Checked, OnnxError> {
    let refused = |reason: String| OnnxError::Refused {
        path: path.to_path_buf(),
        reason,
    };
    let size = std::fs::metadata(path)
        .map_err(|source| OnnxError::Read {
            path: path.to_path_buf(),
            source,
        })?
        .len();
    // The decoded proto holds about the file's bytes once more.
    stereo_io::memory::ensure_fits(size.saturating_mul(2), &path.display().to_string())
        .map_err(|e| refused(e.to_string()))?;
    let bytes = std::fs::read(path).map_err(|source| OnnxError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let proto = ModelProto::decode(bytes.as_slice()).map_err(|e| OnnxError::Decode {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    let graph = proto.graph.as_ref().ok_or_else(|| OnnxError::Decode {
        path: path.to_path_buf(),
        reason: "the file holds no graph".into(),
    })?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    let known: BTreeSet<String> = tract_onnx::onnx().op_register.0.keys().cloned().collect();
    let mut unknown = BTreeSet::new();
    let mut budget = Budget::default();
    let outer = BTreeSet::new();
    check_graph(graph, dir, &known, &mut unknown, &mut budget, &outer, 0).map_err(refused)?;
    if !unknown.is_empty() {
        return Err(refused(format!(
            "operators the runtime does not implement: {}",
            unknown.into_iter().collect::<Vec<_>>().join(", ")
        )));
    }
    stereo_io::memory::ensure_fits(budget.bytes, "the model's weights")
        .map_err(|e| refused(e.to_string()))?;
    Ok(Checked {
        proto,
        external: budget.external.into_iter().collect(),
    })
}

/// The bytes the model's tensors will take once loaded, and the external files they read.
#[derive(Default)]
struct Budget {
    bytes: u64,
    external: BTreeSet<PathBuf>,
}

/// Checks graph `g`, whose nodes may also read the names `outer` (an enclosing graph's).
fn check_graph(
    g: &GraphProto,
    dir: &Path,
    known: &BTreeSet<String>,
    unknown: &mut BTreeSet<String>,
    budget: &mut Budget,
    outer: &BTreeSet<&str>,
    depth: usize,
) -> Result<(), String> {
    if depth > MAX_DEPTH {
        return Err(format!("subgraphs nest deeper than {MAX_DEPTH}"));
    }
    if !g.sparse_initializer.is_empty() {
        return Err("sparse initializers are not supported".into());
    }
    let mut constants: HashMap<&str, &TensorProto> = HashMap::new();
    for t in &g.initializer {
        check_tensor(t, dir, budget)?;
        constants.insert(&t.name, t);
    }
    for n in &g.node {
        let op = &n.op_type;
        let standard = n.domain.is_empty() || n.domain == "ai.onnx";
        if !known.contains(op.as_str()) || !(standard || n.domain == "ai.onnx.ml") {
            unknown.insert(if standard {
                op.clone()
            } else {
                format!("{}.{op}", n.domain)
            });
        }
        for a in &n.attribute {
            for t in a.t.iter().chain(&a.tensors) {
                check_tensor(t, dir, budget)?;
            }
            if !a.sparse_tensors.is_empty() || a.sparse_tensor.is_some() {
                return Err(format!(
                    "node {:?}: sparse tensors are not supported",
                    n.name
                ));
            }
            for sub in a.g.iter().chain(&a.graphs) {
                let mut seen: BTreeSet<&str> = outer.clone();
                seen.extend(defined(g));
                check_graph(sub, dir, known, unknown, budget, &seen, depth + 1)?;
            }
        }
        if op == "Constant"
            && let (Some(out), Some(t)) = (
                n.output.first(),
                n.attribute
                    .iter()
                    .find(|a| a.name == "value")
                    .and_then(|a| a.t.as_ref()),
            )
        {
            constants.insert(out, t);
        }
        check_shape_op(n, &constants)?;
    }
    // Every value read must be made somewhere: the runtime does not check the graph's outputs.
    let made = defined(g);
    for o in &g.output {
        if !made.contains(o.name.as_str()) && !outer.contains(o.name.as_str()) {
            return Err(format!("graph output {:?} is made by no node", o.name));
        }
    }
    Ok(())
}

/// The names a graph defines: its inputs, initializers and node outputs.
fn defined(g: &GraphProto) -> BTreeSet<&str> {
    g.input
        .iter()
        .map(|i| i.name.as_str())
        .chain(g.initializer.iter().map(|t| t.name.as_str()))
        .chain(
            g.node
                .iter()
                .flat_map(|n| n.output.iter().map(String::as_str)),
        )
        .collect()
}

/// Bytes of one element of a data type the runtime loads; `None` for the others (strings,
/// complex numbers, bfloat16, 8-bit floats), which are refused.
fn element_bytes(data_type: i32) -> Option<u64> {
    match DataType::try_from(data_type).ok()? {
        DataType::Uint8 | DataType::Int8 | DataType::Bool => Some(1),
        DataType::Uint16 | DataType::Int16 | DataType::Float16 => Some(2),
        DataType::Float | DataType::Int32 | DataType::Uint32 => Some(4),
        DataType::Double | DataType::Int64 | DataType::Uint64 => Some(8),
        _ => None,
    }
}

/// Checks one tensor's size against its data; counts it in `budget`.
fn check_tensor(t: &TensorProto, dir: &Path, budget: &mut Budget) -> Result<(), String> {
    let name = &t.name;
    let Some(elem) = element_bytes(t.data_type) else {
        return Err(format!(
            "tensor {name:?}: data type {} is not supported",
            t.data_type
        ));
    };
    let mut count: u64 = 1;
    for &d in &t.dims {
        let d = u64::try_from(d).map_err(|_| format!("tensor {name:?}: negative dimension {d}"))?;
        count = count
            .checked_mul(d)
            .ok_or_else(|| format!("tensor {name:?}: dimensions {:?} overflow", t.dims))?;
    }
    let bytes = count
        .checked_mul(elem)
        .ok_or_else(|| format!("tensor {name:?}: dimensions {:?} overflow", t.dims))?;
    let external = t.data_location == Some(1);
    if !t.raw_data.is_empty() {
        if t.raw_data.len() as u64 != bytes {
            return Err(format!(
                "tensor {name:?}: declares {:?} ({bytes} bytes) but holds {} bytes",
                t.dims,
                t.raw_data.len()
            ));
        }
    } else if external {
        budget.external.insert(check_external(t, dir, bytes)?);
    } else {
        let held = (t.float_data.len()
            + t.int32_data.len()
            + t.int64_data.len()
            + t.double_data.len()
            + t.uint64_data.len()) as u64;
        if !t.string_data.is_empty() {
            return Err(format!("tensor {name:?}: string data is not supported"));
        }
        if held != count {
            return Err(format!(
                "tensor {name:?}: declares {:?} ({count} values) but holds {held}",
                t.dims
            ));
        }
    }
    budget.bytes = budget.bytes.saturating_add(bytes);
    Ok(())
}

/// An external tensor: a relative path inside `dir`, its range inside that file, `bytes` long;
/// the file, resolved.
fn check_external(t: &TensorProto, dir: &Path, bytes: u64) -> Result<PathBuf, String> {
    let name = &t.name;
    let entry = |key: &str| {
        t.external_data
            .iter()
            .find(|e| e.key == key)
            .map(|e| e.value.as_str())
    };
    let location = entry("location")
        .ok_or_else(|| format!("tensor {name:?}: external data has no location"))?;
    let rel = Path::new(location);
    if rel
        .components()
        .any(|c| !matches!(c, Component::Normal(_) | Component::CurDir))
    {
        return Err(format!(
            "tensor {name:?}: external data {location:?} is not a relative path inside the model's folder"
        ));
    }
    let file = dir.join(rel);
    let resolved = file
        .canonicalize()
        .map_err(|e| format!("tensor {name:?}: external data {}: {e}", file.display()))?;
    let root = dir
        .canonicalize()
        .map_err(|e| format!("{}: {e}", dir.display()))?;
    if !resolved.starts_with(&root) {
        return Err(format!(
            "tensor {name:?}: external data {location:?} resolves outside the model's folder"
        ));
    }
    let size = std::fs::metadata(&resolved)
        .map_err(|e| format!("tensor {name:?}: external data {}: {e}", resolved.display()))?
        .len();
    let number = |key: &str| -> Result<Option<u64>, String> {
        entry(key)
            .map(|v| {
                v.parse::<u64>()
                    .map_err(|_| format!("tensor {name:?}: external {key} {v:?} is not a number"))
            })
            .transpose()
    };
    let offset = number("offset")?.unwrap_or(0);
    let length = number("length")?.unwrap_or(size.saturating_sub(offset));
    if offset.checked_add(length).is_none_or(|end| end > size) {
        return Err(format!(
            "tensor {name:?}: external range {offset}+{length} lies past the end of {location:?} ({size} bytes)"
        ));
    }
    if length != bytes {
        return Err(format!(
            "tensor {name:?}: declares {:?} ({bytes} bytes) but its external data is {length} bytes",
            t.dims
        ));
    }
    Ok(resolved)
}

/// The integer values of a constant tensor (an initializer or a Constant node's value).
fn ints(t: &TensorProto) -> Option<Vec<i64>> {
    let dt = DataType::try_from(t.data_type).ok()?;
    if !t.int64_data.is_empty() {
        return Some(t.int64_data.clone());
    }
    if !t.int32_data.is_empty() {
        return Some(t.int32_data.iter().map(|&v| i64::from(v)).collect());
    }
    match dt {
        DataType::Int64 => Some(
            t.raw_data
                .chunks_exact(8)
                .map(|c| i64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
                .collect(),
        ),
        DataType::Int32 => Some(
            t.raw_data
                .chunks_exact(4)
                .map(|c| i64::from(i32::from_le_bytes(c.try_into().unwrap_or([0; 4]))))
                .collect(),
        ),
        _ => None,
    }
}

/// The floating-point values of a constant tensor.
fn floats(t: &TensorProto) -> Option<Vec<f64>> {
    if !t.float_data.is_empty() {
        return Some(t.float_data.iter().map(|&v| f64::from(v)).collect());
    }
    if !t.double_data.is_empty() {
        return Some(t.double_data.clone());
    }
    match DataType::try_from(t.data_type).ok()? {
        DataType::Float => Some(
            t.raw_data
                .chunks_exact(4)
                .map(|c| f64::from(f32::from_le_bytes(c.try_into().unwrap_or([0; 4]))))
                .collect(),
        ),
        DataType::Double => Some(
            t.raw_data
                .chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
                .collect(),
        ),
        _ => ints(t).map(|v| v.into_iter().map(|x| x as f64).collect()),
    }
}

/// Elements in a tensor of these dimensions (saturating; negatives count as 1: the runtime's
/// "copy this dimension" markers).
fn elements(dims: &[i64]) -> u64 {
    dims.iter().fold(1u64, |n, &d| {
        n.saturating_mul(u64::try_from(d).unwrap_or(1))
    })
}

/// Operators that make a tensor whose size a constant input sets: refused when that tensor
/// could not fit in memory (8 bytes an element, the widest type).
fn check_shape_op(n: &NodeProto, constants: &HashMap<&str, &TensorProto>) -> Result<(), String> {
    let input = |i: usize| {
        n.input
            .get(i)
            .and_then(|name| constants.get(name.as_str()))
            .copied()
    };
    let count = match n.op_type.as_str() {
        "ConstantOfShape" | "Expand" => {
            let i = usize::from(n.op_type == "Expand");
            input(i).and_then(ints).map(|d| elements(&d))
        }
        "Tile" => input(1).and_then(ints).map(|d| elements(&d)),
        "Range" => match (
            input(0).and_then(floats),
            input(1).and_then(floats),
            input(2).and_then(floats),
        ) {
            (Some(s), Some(l), Some(d)) if !s.is_empty() && !l.is_empty() && !d.is_empty() => {
                let steps = ((l[0] - s[0]) / d[0]).ceil();
                Some(if steps.is_finite() && steps > 0.0 {
                    steps.min(u64::MAX as f64) as u64
                } else if steps.is_finite() {
                    0
                } else {
                    u64::MAX
                })
            }
            _ => None,
        },
        "Resize" | "Upsample" => {
            // Sizes given outright, or scales (whose product bounds the growth).
            let sizes = input(3).and_then(ints).filter(|v| !v.is_empty());
            let scales = input(if n.op_type == "Upsample" { 1 } else { 2 })
                .and_then(floats)
                .filter(|v| !v.is_empty());
            match (sizes, scales) {
                (Some(s), _) => Some(elements(&s)),
                (None, Some(sc)) => {
                    let growth = sc.iter().fold(1.0f64, |g, &s| g * s.abs().max(1.0));
                    // A growth past 2^20 of whatever the input is cannot be meant.
                    (growth > f64::from(1u32 << 20)).then_some(u64::MAX)
                }
                _ => None,
            }
        }
        _ => None,
    };
    if let Some(count) = count {
        stereo_io::memory::ensure_fits(
            count.saturating_mul(8),
            &format!("node {:?} ({})", n.name, n.op_type),
        )
        .map_err(|e| e.to_string())?;
    }
    Ok(())
}
