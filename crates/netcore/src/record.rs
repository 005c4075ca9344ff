//! The weight-file container: a 16-byte magic naming the family (`FOGBENCH-CFDNET\n`,
//! `FOGBENCH-DEHAZE\n`), then three length-prefixed (u64 little-endian) sections: JSON metadata,
//! the weights (every float tensor by module path, in path order, f32 little-endian), and burn's
//! optimizer record (empty in exported weights); optionally a trailing SHA-256 of everything
//! before it. The weights section depends on the values alone, so the same training gives
//! byte-identical files; burn's own record format stores each parameter's random id.
//!
//! Every length comes from the file and is checked before use: a hostile file gets an error,
//! never an allocation it announces.

use crate::paths::PathStack;
use burn::module::{Module, ModuleMapper, ModuleVisitor, Param, ParamId};
use burn::optim::{ModuleOptimizer, OptimizerRecord};
use burn::prelude::*;
use burn::tensor::Bytes;
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Length of the checksum trailer.
pub const CHECKSUM_LEN: usize = 32;

/// Why a weight file (ours or a PyTorch `.pth`) cannot be written or read; each names the file.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// A weight file that cannot be used, and why.
    #[error("{}: {reason}", path.display())]
    Weights {
        /// The weight file.
        path: PathBuf,
        /// What is wrong with it (truncated, checksum mismatch, misshapen tensors, …).
        reason: String,
    },
    /// Opening a file to read, or writing one (the error names the file).
    #[error(transparent)]
    Io(#[from] stereo_io::IoError),
    /// A weight file whose size or metadata cannot be read.
    #[error("{}: {source}", path.display())]
    Read {
        /// The weight file.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A `.pth` file that is not a zip archive (legacy `torch.save` files are not).
    #[error(
        "{}: not a PyTorch zip checkpoint ({source}); files written by torch.save before 1.6 \
         (legacy format) are not supported: load and re-save them with a recent torch",
        path.display()
    )]
    NotZip {
        /// The `.pth` file.
        path: PathBuf,
        /// What the zip reader found instead of an archive.
        #[source]
        source: zip::result::ZipError,
    },
    /// A member of a `.pth` archive (`data.pkl`, a storage) that cannot be read.
    #[error("{}: reading {member}: {source}", path.display())]
    Member {
        /// The `.pth` file.
        path: PathBuf,
        /// `archive/data.pkl`, or `storage archive/data/N`.
        member: String,
        /// A missing member, a failed read, or sizes that do not add up (a decompression bomb).
        #[source]
        source: std::io::Error,
    },
    /// A `.pth` pickle that is not a plain state dict.
    #[error("{}: {source}", path.display())]
    Pickle {
        /// The `.pth` file.
        path: PathBuf,
        /// What the restricted reader refused or could not parse.
        #[source]
        source: PickleError,
    },
    /// A tensor of a `.pth` state dict that cannot be rebuilt from its storage.
    #[error("{}: {tensor}: {source}", path.display())]
    Tensor {
        /// The `.pth` file.
        path: PathBuf,
        /// The tensor's key in the state dict.
        tensor: String,
        /// An unsupported element type, or a view past its storage.
        #[source]
        source: PickleError,
    },
    /// A file whose recorded network configuration cannot be built.
    #[error("{}: {source}", path.display())]
    Config {
        /// The weight file.
        path: PathBuf,
        /// The network's own validation, naming the field at fault.
        #[source]
        source: crate::family::ConfigError,
    },
    /// Metadata that cannot be serialised.
    #[error("{}: {source}", path.display())]
    Json {
        /// The file that was to be written.
        path: PathBuf,
        /// serde_json's error.
        #[source]
        source: serde_json::Error,
    },
}

/// What is wrong with the pickle of a PyTorch checkpoint: the reader runs only the few
/// operations and callables a state dict uses.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PickleError {
    /// The pickle ends before its STOP, or inside an operation's argument.
    #[error("the pickle is truncated")]
    Truncated,
    /// An operation pops more values than the stack holds.
    #[error("pickle stack underflow")]
    StackUnderflow,
    /// An operation that collects items up to a MARK finds none on the stack.
    #[error("pickle MARK missing")]
    MarkMissing,
    /// A GET of a memo slot no PUT filled.
    #[error("pickle memo miss")]
    MemoMiss,
    /// An operation whose arguments are not what it takes.
    #[error("{0}")]
    Malformed(&'static str),
    /// An opcode a state dict does not use.
    #[error("unsupported pickle opcode 0x{op:02x} at byte {at}")]
    UnsupportedOpcode {
        /// The opcode byte.
        op: u8,
        /// Its offset in the pickle, in bytes.
        at: usize,
    },
    /// NEWOBJ: the pickle builds an object (of the class shown).
    #[error("the pickle constructs an object of {0}")]
    ConstructsObject(String),
    /// A callable no state dict needs (`os.system`, …): refused, never run.
    #[error("the pickle calls {module}.{name}, which a state dict never needs")]
    ForbiddenCall {
        /// The callable's Python module (`os`).
        module: String,
        /// The callable's name in it (`system`).
        name: String,
    },
    /// REDUCE applied to something that is not a global (the value shown).
    #[error("REDUCE on {0}")]
    ReduceOn(String),
    /// A persistent id other than `('storage', type, key, …)` (the id shown).
    #[error("unsupported persistent id {0}")]
    PersistentId(String),
    /// A tensor's size or stride that is not a non-negative integer (the entry shown).
    #[error("bad size entry {0}")]
    SizeEntry(String),
    /// A tensor's sizes or strides that are not a tuple or list (the value shown).
    #[error("expected a tuple of sizes, got {0}")]
    NotSizes(String),
    /// A storage element type this reader does not decode.
    #[error("unsupported storage {0}")]
    UnsupportedStorage(String),
    /// Offset, sizes and strides that address an element beyond the storage's bytes.
    #[error("the tensor reaches past the end of its storage")]
    PastStorage,
}

pub(crate) fn werr(path: &Path, reason: impl Into<String>) -> RecordError {
    RecordError::Weights {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

struct Ids(PathStack);

impl ModuleMapper for Ids {
    fn enter_module(&mut self, name: &str, container_type: &str) {
        self.0.enter(name, container_type);
    }
    fn exit_module(&mut self, _: &str, container_type: &str) {
        self.0.exit(container_type);
    }
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let digest = Sha256::digest(self.0.path().as_bytes());
        let id = u64::from_le_bytes(digest[..8].try_into().unwrap_or([0; 8]));
        let (_, value, mapper) = param.consume();
        Param::from_mapped_value(ParamId::from(id), value, mapper)
    }
}

/// Gives every parameter the id derived from its path (burn draws them at random), so that an
/// optimizer state saved with one instance applies to another.
pub fn canonical_ids<M: Module>(m: M) -> M {
    m.map(&mut Ids(PathStack::default()))
}

struct Collect {
    path: PathStack,
    out: Vec<(String, Vec<usize>, Vec<f32>)>,
}

impl ModuleVisitor for Collect {
    fn enter_module(&mut self, name: &str, container_type: &str) {
        self.path.enter(name, container_type);
    }
    fn exit_module(&mut self, _: &str, container_type: &str) {
        self.path.exit(container_type);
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

/// Tensors by module path: shape and values.
pub type Weights = BTreeMap<String, (Vec<usize>, Vec<f32>)>;

/// Parses a weights section (as [`encode_weights`] writes it); a length past the section's end
/// is an error naming `path`, never an allocation.
pub fn decode_weights(path: &Path, b: &[u8]) -> Result<Weights, RecordError> {
    let bad = || werr(path, "the weights section is truncated");
    let mut pos = 0usize;
    // Sums and products of lengths are checked (found by fuzzing: fuzz/regressions/cfd;
    // unchecked, they overflowed).
    let mut take = |n: usize| -> Result<&[u8], RecordError> {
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
        self.path.enter(name, container_type);
    }
    fn exit_module(&mut self, _: &str, container_type: &str) {
        self.path.exit(container_type);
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

/// Sets every tensor of `m` from `w`; a missing, extra or misshapen tensor is an error listing
/// them all.
pub fn apply_weights<M: Module>(m: M, w: &Weights, path: &Path) -> Result<M, RecordError> {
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

fn section(out: &mut Vec<u8>, b: &[u8]) {
    out.extend_from_slice(&(b.len() as u64).to_le_bytes());
    out.extend_from_slice(b);
}

/// Writes a file: `magic`, the metadata, `module`'s weights, the optimizer state if given, and
/// the checksum when `checksum`; atomically (temporary name, then rename).
pub fn save<M: Module>(
    path: &Path,
    magic: &[u8; 16],
    meta_json: &[u8],
    module: &M,
    optimizer: Option<&ModuleOptimizer>,
    checksum: bool,
) -> Result<(), RecordError> {
    let model = encode_weights(module);
    let optim = match optimizer {
        Some(o) => o
            .to_record()
            .into_bytes()
            .map_err(|e| werr(path, format!("encoding the optimizer state: {e:?}")))?
            .to_vec(),
        None => vec![],
    };
    let mut out = Vec::with_capacity(16 + meta_json.len() + model.len() + optim.len() + 24 + 32);
    out.extend_from_slice(magic);
    section(&mut out, meta_json);
    section(&mut out, &model);
    section(&mut out, &optim);
    if checksum {
        let sum = Sha256::digest(&out);
        out.extend_from_slice(&sum);
    }
    stereo_io::write_atomic(path, |f| std::io::Write::write_all(f, &out)).map_err(RecordError::Io)
}

/// The three sections of a file and what follows them.
pub struct Sections<'a> {
    /// The JSON metadata, as written.
    pub meta: &'a [u8],
    /// The weights section as [`encode_weights`] wrote it; parse it with [`decode_weights`].
    pub weights: &'a [u8],
    pub(crate) optimizer: &'a [u8],
    /// Everything before the trailer (what the checksum covers).
    pub head: &'a [u8],
    /// The bytes after the last section: the checksum, or nothing.
    pub trailer: &'a [u8],
}

impl Sections<'_> {
    /// Checks the trailer: a SHA-256 of `head` when `checksum`, else nothing at all.
    pub fn verify(&self, path: &Path, checksum: bool) -> Result<(), RecordError> {
        if !checksum {
            if !self.trailer.is_empty() {
                return Err(werr(path, "trailing bytes after the last section"));
            }
            return Ok(());
        }
        if self.trailer.len() != CHECKSUM_LEN {
            return Err(werr(
                path,
                "truncated or extended file: no 32-byte checksum after the last section",
            ));
        }
        if Sha256::digest(self.head).as_slice() != self.trailer {
            return Err(werr(
                path,
                "checksum mismatch: the file is corrupted (damaged on disk or in transfer); \
                 re-download or re-train it",
            ));
        }
        Ok(())
    }

    /// The optimizer record, if the file has one.
    pub fn optimizer_record(&self, path: &Path) -> Result<Option<OptimizerRecord>, RecordError> {
        if self.optimizer.is_empty() {
            return Ok(None);
        }
        OptimizerRecord::from_bytes(Bytes::from_bytes_vec(self.optimizer.to_vec()))
            .map(Some)
            .map_err(|e| werr(path, format!("optimizer state: {e:?}")))
    }
}

/// Splits a file's bytes; `not_ours` is the error when the magic differs.
pub fn sections<'a>(
    path: &Path,
    bytes: &'a [u8],
    magic: &[u8; 16],
    not_ours: &str,
) -> Result<Sections<'a>, RecordError> {
    if bytes.len() < 16 || &bytes[..16] != magic {
        // Another family's fogbench file (an SDNet checkpoint given to CFDNet) is named as
        // such: the generic hint (a PyTorch file, convert it) would send the user astray.
        if let Some(other) = bytes.get(..16).filter(|b| b.starts_with(b"FOGBENCH-")) {
            let family = |m: &[u8]| String::from_utf8_lossy(&m[9..]).trim_end().to_lowercase();
            return Err(werr(
                path,
                format!(
                    "a fogbench {} file, not {}: the weights or checkpoint of another network \
                     family",
                    family(other),
                    family(magic)
                ),
            ));
        }
        return Err(werr(path, not_ours));
    }
    let mut pos = 16;
    let mut take = || -> Result<&'a [u8], RecordError> {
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
    let (meta, weights, optimizer) = (take()?, take()?, take()?);
    Ok(Sections {
        meta,
        weights,
        optimizer,
        head: &bytes[..pos],
        trailer: &bytes[pos..],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sections_round_trip_and_damage_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("w.bin");
        let dev = Device::flex();
        let lin = burn::nn::LinearConfig::new(3, 2).init(&dev);
        save(&p, b"FOGBENCH-TEST-1\n", b"{\"a\":1}", &lin, None, true).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        let s = sections(&p, &bytes, b"FOGBENCH-TEST-1\n", "not ours").unwrap();
        assert_eq!(s.meta, b"{\"a\":1}");
        s.verify(&p, true).unwrap();
        let w = decode_weights(&p, s.weights).unwrap();
        assert_eq!(w["weight"].0, vec![3, 2]);
        assert_eq!(w["bias"].0, vec![2]);
        let back = apply_weights(burn::nn::LinearConfig::new(3, 2).init(&dev), &w, &p).unwrap();
        assert_eq!(encode_weights(&back), encode_weights(&lin));
        // A flipped byte, another magic, a network of another shape.
        let mut bad = bytes.clone();
        bad[40] ^= 1;
        let s = sections(&p, &bad, b"FOGBENCH-TEST-1\n", "not ours").unwrap();
        assert!(
            s.verify(&p, true)
                .unwrap_err()
                .to_string()
                .contains("checksum")
        );
        let e = sections(&p, &bytes, b"FOGBENCH-TEST-2\n", "not ours")
            .err()
            .unwrap();
        assert!(
            e.to_string().contains("a fogbench test-1 file, not test-2"),
            "{e}"
        );
        let e = sections(
            &p,
            b"PK\x03\x04 a zip, sixteen+",
            b"FOGBENCH-TEST-2\n",
            "not ours",
        )
        .err()
        .unwrap();
        assert!(e.to_string().contains("not ours"), "{e}");
        let e = apply_weights(burn::nn::LinearConfig::new(4, 2).init(&dev), &w, &p).unwrap_err();
        assert!(
            e.to_string()
                .contains("weight: file [3, 2], network [4, 2]"),
            "{e}"
        );
    }
}
