//! fogbench's CFDNet weight files (`.cfd`): one file holding what was trained (teacher or
//! student), its network configuration, the training step, and optionally the optimizer state
//! for an exact resume.
//!
//! Layout: the magic `FOGBENCH-CFDNET\n`, then three length-prefixed (u64 little-endian)
//! sections: JSON metadata, the weights (every tensor by module path, in path order, f32
//! little-endian), and burn's optimizer record (empty in exported weights); from format 2 on, a
//! trailing SHA-256 of everything before it, checked on every read, so a corrupted file is
//! refused instead of predicting garbage. Format 1 (no checksum) is still read. The weights
//! section depends on the values alone, so the same training gives byte-identical files; burn's
//! own record format stores each parameter's random id.

use crate::config::RaftStereoConfig;
use crate::error::CfdError;
use crate::model::RaftStereo;
use crate::paths::PathStack;
use crate::teacher::{ContextSource, Teacher};
use burn::module::{Module, ModuleMapper, ModuleVisitor, Param, ParamId};
use burn::optim::{ModuleOptimizer, OptimizerRecord};
use burn::prelude::*;
use burn::tensor::Bytes;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::Path;

const MAGIC: &[u8; 16] = b"FOGBENCH-CFDNET\n";
/// The format written: 2 adds the checksum trailer.
pub const FORMAT: u32 = 2;
const CHECKSUM_LEN: usize = 32;

/// Which network a file holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// Needs the clean and the foggy pair.
    Teacher,
    /// One pair, either domain (also plain RAFT-Stereo).
    Student,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Meta {
    pub format: u32,
    pub kind: Kind,
    /// The training stage that produced it (`teacher`, `student-dist-cont`, `raft-stereo`, …).
    pub stage: String,
    pub network: RaftStereoConfig,
    pub teacher_context: ContextSource,
    pub separate_converters: bool,
    /// Optimizer steps taken.
    pub step: usize,
    pub seed: u64,
    /// SHA-256 of the training config text, to refuse resuming under another config.
    pub config_sha256: String,
}

/// A network of either kind.
// Networks are built once and moved rarely; boxing would hide them from burn's Module derive.
#[allow(clippy::large_enum_variant)]
#[derive(Module, Debug)]
pub enum Network {
    Teacher(Teacher),
    Student(RaftStereo),
}

impl Network {
    /// An initialised network for `meta` (weights random until a record is applied), its
    /// parameter ids derived from their paths so that optimizer state survives a reload.
    pub fn init(meta: &Meta, device: &Device) -> Self {
        canonical_ids(match meta.kind {
            Kind::Teacher => Network::Teacher(Teacher::new(
                &meta.network,
                meta.teacher_context,
                meta.separate_converters,
                device,
            )),
            Kind::Student => Network::Student(RaftStereo::new(&meta.network, device)),
        })
    }
}

struct Ids(PathStack);

impl ModuleMapper for Ids {
    fn enter_module(&mut self, name: &str, container_type: &str) {
        self.0.enter(name, container_type)
    }
    fn exit_module(&mut self, _: &str, container_type: &str) {
        self.0.exit(container_type)
    }
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let digest = Sha256::digest(self.0.path().as_bytes());
        let id = u64::from_le_bytes(digest[..8].try_into().unwrap_or([0; 8]));
        let (_, value, mapper) = param.consume();
        Param::from_mapped_value(ParamId::from(id), value, mapper)
    }
}

/// Gives every parameter the id derived from its path (burn draws them at random).
pub fn canonical_ids<M: Module>(m: M) -> M {
    m.map(&mut Ids(PathStack::default()))
}

struct Collect {
    path: PathStack,
    out: Vec<(String, Vec<usize>, Vec<f32>)>,
}

impl ModuleVisitor for Collect {
    fn enter_module(&mut self, name: &str, container_type: &str) {
        self.path.enter(name, container_type)
    }
    fn exit_module(&mut self, _: &str, container_type: &str) {
        self.path.exit(container_type)
    }
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        let t = param.val();
        let dims = t.dims().to_vec();
        let data = t
            .into_data()
            .convert::<f32>()
            .try_into_vec::<f32>()
            .unwrap_or_default();
        self.out.push((self.path.path(), dims, data));
    }
}

/// The weights section: every float tensor (parameters and BatchNorm statistics) by path.
pub fn encode_weights<M: Module>(m: &M) -> Vec<u8> {
    let mut c = Collect {
        path: PathStack::default(),
        out: vec![],
    };
    m.visit(&mut c);
    c.out.sort_by(|a, b| a.0.cmp(&b.0));
    let mut b = Vec::new();
    b.extend_from_slice(&(c.out.len() as u32).to_le_bytes());
    for (path, dims, data) in c.out {
        b.extend_from_slice(&(path.len() as u32).to_le_bytes());
        b.extend_from_slice(path.as_bytes());
        b.push(dims.len() as u8);
        for d in dims {
            b.extend_from_slice(&(d as u64).to_le_bytes());
        }
        for v in data {
            b.extend_from_slice(&v.to_le_bytes());
        }
    }
    b
}

type Weights = BTreeMap<String, (Vec<usize>, Vec<f32>)>;

fn decode_weights(path: &Path, b: &[u8]) -> Result<Weights, CfdError> {
    let bad = || werr(path, "the weights section is truncated");
    let mut pos = 0usize;
    // Every length comes from the file: sums and products are checked (found by fuzzing:
    // fuzz/regressions/cfd; unchecked, they overflowed).
    let mut take = |n: usize| -> Result<&[u8], CfdError> {
        let end = pos.checked_add(n).ok_or_else(bad)?;
        let s = b.get(pos..end).ok_or_else(bad)?;
        pos = end;
        Ok(s)
    };
    let u32_ = |s: &[u8]| u32::from_le_bytes([s[0], s[1], s[2], s[3]]) as usize;
    let n = u32_(take(4)?);
    let mut out = BTreeMap::new();
    for _ in 0..n {
        let len = u32_(take(4)?);
        let name = String::from_utf8_lossy(take(len)?).into_owned();
        let rank = take(1)?[0] as usize;
        let mut dims = Vec::with_capacity(rank);
        for _ in 0..rank {
            let s = take(8)?;
            dims.push(u64::from_le_bytes(s.try_into().map_err(|_| bad())?) as usize);
        }
        let bytes = dims
            .iter()
            .try_fold(4usize, |acc, &d| acc.checked_mul(d))
            .ok_or_else(bad)?;
        let data = take(bytes)?
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        out.insert(name, (dims, data));
    }
    Ok(out)
}

struct Apply<'a> {
    path: PathStack,
    weights: &'a Weights,
    used: usize,
    problems: Vec<String>,
}

impl ModuleMapper for Apply<'_> {
    fn enter_module(&mut self, name: &str, container_type: &str) {
        self.path.enter(name, container_type)
    }
    fn exit_module(&mut self, _: &str, container_type: &str) {
        self.path.exit(container_type)
    }
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let p = self.path.path();
        let want: Vec<usize> = param.lazy_shape().dims::<D>().to_vec();
        match self.weights.get(&p) {
            None => self.problems.push(format!("{p} missing")),
            Some((dims, _)) if *dims != want => self
                .problems
                .push(format!("{p}: file {dims:?}, network {want:?}")),
            Some((dims, data)) => {
                self.used += 1;
                let td = TensorData::new(data.clone(), dims.clone());
                return param.map(|old| Tensor::from_data(td, &old.device()));
            }
        }
        param
    }
}

fn apply_weights<M: Module>(m: M, w: &Weights, path: &Path) -> Result<M, CfdError> {
    let mut a = Apply {
        path: PathStack::default(),
        weights: w,
        used: 0,
        problems: vec![],
    };
    let m = m.map(&mut a);
    if a.used != w.len() && a.problems.is_empty() {
        a.problems.push(format!(
            "{} tensor(s) in the file match nothing",
            w.len() - a.used
        ));
    }
    if !a.problems.is_empty() {
        return Err(werr(
            path,
            format!(
                "weights do not fit the stored configuration: {}",
                a.problems.join("; ")
            ),
        ));
    }
    Ok(m)
}

/// A file read back: its metadata, the network and the optimizer record if it has one.
pub struct Loaded {
    pub meta: Meta,
    pub network: Network,
    pub optimizer: Option<OptimizerRecord>,
}

fn werr(path: &Path, reason: impl Into<String>) -> CfdError {
    CfdError::Weights {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

fn section(out: &mut Vec<u8>, b: &[u8]) {
    out.extend_from_slice(&(b.len() as u64).to_le_bytes());
    out.extend_from_slice(b);
}

/// Writes `network` (in inference form) with `meta` and, for resumable checkpoints, the
/// optimizer state; atomically (temporary name, then rename).
pub fn save(
    path: &Path,
    meta: &Meta,
    network: Network,
    optimizer: Option<&ModuleOptimizer>,
) -> Result<(), CfdError> {
    let json = serde_json::to_vec_pretty(meta).map_err(|e| werr(path, e.to_string()))?;
    let model = encode_weights(&network);
    let optim = match optimizer {
        Some(o) => o
            .to_record()
            .into_bytes()
            .map_err(|e| werr(path, format!("encoding the optimizer state: {e:?}")))?
            .to_vec(),
        None => vec![],
    };
    let mut out = Vec::with_capacity(16 + json.len() + model.len() + optim.len() + 24);
    out.extend_from_slice(MAGIC);
    section(&mut out, &json);
    section(&mut out, &model);
    section(&mut out, &optim);
    if meta.format >= 2 {
        let sum = Sha256::digest(&out);
        out.extend_from_slice(&sum);
    }
    stereo_io::write_atomic(path, |f| f.write_all(&out)).map_err(CfdError::Io)
}

/// Reads only the metadata.
pub fn read_meta(path: &Path) -> Result<Meta, CfdError> {
    let bytes = std::fs::read(path).map_err(|e| werr(path, e.to_string()))?;
    Ok(split(path, &bytes)?.0)
}

fn split<'a>(path: &Path, bytes: &'a [u8]) -> Result<(Meta, &'a [u8], &'a [u8]), CfdError> {
    if bytes.len() < 16 || &bytes[..16] != MAGIC {
        return Err(werr(
            path,
            "not a fogbench CFDNet weight file (a PyTorch .pth needs `fogbench convert-weights` or the raft-stereo: model)",
        ));
    }
    let mut pos = 16;
    let mut take = || -> Result<&'a [u8], CfdError> {
        let len = bytes
            .get(pos..pos + 8)
            .map(|b| u64::from_le_bytes(b.try_into().unwrap_or([0; 8])))
            .ok_or_else(|| werr(path, "truncated file"))?;
        let end = usize::try_from(len)
            .ok()
            .and_then(|l| (pos + 8).checked_add(l))
            .filter(|&e| e <= bytes.len())
            .ok_or_else(|| werr(path, "truncated file (a section runs past its end)"))?;
        let s = &bytes[pos + 8..end];
        pos = end;
        Ok(s)
    };
    let (j, m, o) = (take()?, take()?, take()?);
    let meta: Meta = serde_json::from_slice(j).map_err(|e| werr(path, format!("metadata: {e}")))?;
    match meta.format {
        1 => {
            if pos != bytes.len() {
                return Err(werr(path, "trailing bytes after the last section"));
            }
        }
        2 => {
            let trailer = bytes.get(pos..).unwrap_or_default();
            if trailer.len() != CHECKSUM_LEN {
                return Err(werr(
                    path,
                    "truncated or extended file: no 32-byte checksum after the last section",
                ));
            }
            if Sha256::digest(&bytes[..pos]).as_slice() != trailer {
                return Err(werr(
                    path,
                    "checksum mismatch: the file is corrupted (damaged on disk or in transfer); \
                     re-download or re-train it",
                ));
            }
        }
        f => {
            return Err(werr(
                path,
                format!("format {f} is newer than this fogbench"),
            ));
        }
    }
    meta.network.validate().map_err(|e| werr(path, e))?;
    Ok((meta, m, o))
}

/// Reads a file and builds its network on `device`.
pub fn load(path: &Path, device: &Device) -> Result<Loaded, CfdError> {
    let bytes = std::fs::read(path).map_err(|e| werr(path, e.to_string()))?;
    let (meta, m, o) = split(path, &bytes)?;
    let weights = decode_weights(path, m)?;
    let network = apply_weights(Network::init(&meta, device), &weights, path)?;
    let optimizer = if o.is_empty() {
        None
    } else {
        Some(
            OptimizerRecord::from_bytes(Bytes::from_bytes_vec(o.to_vec()))
                .map_err(|e| werr(path, format!("optimizer state: {e:?}")))?,
        )
    };
    Ok(Loaded {
        meta,
        network,
        optimizer,
    })
}
