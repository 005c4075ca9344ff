//! A reader for PyTorch checkpoints (`torch.save` zip archives of a pickled state dict), enough
//! for RAFT-Stereo's official `.pth` files: the pickle machine for protocols 2–5 restricted to
//! what state dicts use, tensors rebuilt from their storages with offset and strides.
//!
//! Only data is read: no Python object is ever constructed beyond the few callables a state
//! dict names (`_rebuild_tensor_v2`, `_rebuild_parameter`, `OrderedDict`); anything else is an
//! error naming it, so a malicious pickle cannot run code here.

pub use crate::record::PickleError;
use crate::record::RecordError;
use std::collections::BTreeMap;
use std::path::Path;
use stereo_io::formats::archive::read_entry;

/// A tensor of the checkpoint, converted to f32, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct PthTensor {
    /// PyTorch's `size()`, outermost first.
    pub shape: Vec<usize>,
    /// `shape.iter().product()` values, contiguous whatever the storage's strides were.
    pub data: Vec<f32>,
    /// The storage's element type as PyTorch names it (`FloatStorage`, `LongStorage`, …).
    pub dtype: String,
}

// Every variant is parsed; only some are read back.
#[allow(dead_code)]
#[derive(Clone, Debug)]
enum Value {
    None,
    Bool(bool),
    Int(i64),
    Float(f64),
    Str(String),
    Bytes(Vec<u8>),
    Tuple(Vec<Value>),
    List(Vec<Value>),
    Dict(Vec<(Value, Value)>),
    Global(String, String),
    /// `('storage', type, key, location, numel)`.
    Storage {
        dtype: String,
        key: String,
    },
    Tensor(TensorRef),
    Mark,
}

#[derive(Clone, Debug)]
struct TensorRef {
    dtype: String,
    key: String,
    offset: usize,
    shape: Vec<usize>,
    stride: Vec<usize>,
}

fn err(path: &Path, reason: impl Into<String>) -> RecordError {
    RecordError::Weights {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

/// Member `name` of the archive, read whole with its declared size checked (no zip bombs).
fn member(
    zip: &mut zip::ZipArchive<std::fs::File>,
    name: &str,
    archive_len: u64,
) -> std::io::Result<Vec<u8>> {
    let mut f = zip.by_name(name).map_err(std::io::Error::other)?;
    let (declared, compressed) = (f.size(), f.compressed_size());
    read_entry(&mut f, declared, compressed, archive_len)
}

/// Reads every tensor of the state dict in `path` (a top-level `state_dict` or `model` entry is
/// unwrapped). Keys keep their names (a `module.` prefix is the caller's to strip).
pub fn read_state_dict(path: &Path) -> Result<BTreeMap<String, PthTensor>, RecordError> {
    let (file, _) = stereo_io::bounded::open_regular(path).map_err(|source| {
        RecordError::Io(stereo_io::IoError::Open {
            path: path.to_path_buf(),
            source,
        })
    })?;
    let archive_len = file
        .metadata()
        .map_err(|source| RecordError::Read {
            path: path.to_path_buf(),
            source,
        })?
        .len();
    let mut zip = zip::ZipArchive::new(file).map_err(|source| RecordError::NotZip {
        path: path.to_path_buf(),
        source,
    })?;
    let pkl_name = (0..zip.len())
        .filter_map(|i| zip.by_index(i).ok().map(|f| f.name().to_string()))
        .find(|n| n.ends_with("data.pkl"))
        .ok_or_else(|| err(path, "the archive has no data.pkl"))?;
    let prefix = pkl_name.trim_end_matches("data.pkl").to_string();
    let pkl = member(&mut zip, &pkl_name, archive_len).map_err(|source| RecordError::Member {
        path: path.to_path_buf(),
        member: pkl_name.clone(),
        source,
    })?;
    let root = Unpickler::new(&pkl)
        .run()
        .map_err(|source| RecordError::Pickle {
            path: path.to_path_buf(),
            source,
        })?;
    let root = unwrap_state_dict(root);
    let Value::Dict(items) = root else {
        return Err(err(path, "the pickle is not a dictionary of tensors"));
    };
    let mut storages: BTreeMap<String, Vec<u8>> = BTreeMap::new();
    let mut out = BTreeMap::new();
    for (k, v) in items {
        let Value::Str(name) = k else {
            return Err(err(path, "a state-dict key is not a string"));
        };
        // Non-tensor entries (e.g. `_metadata`) carry no weights.
        let Value::Tensor(t) = v else { continue };
        if !storages.contains_key(&t.key) {
            let entry = format!("{prefix}data/{}", t.key);
            let bytes =
                member(&mut zip, &entry, archive_len).map_err(|source| RecordError::Member {
                    path: path.to_path_buf(),
                    member: format!("storage {entry}"),
                    source,
                })?;
            storages.insert(t.key.clone(), bytes);
        }
        let data = gather(&storages[&t.key], &t).map_err(|source| RecordError::Tensor {
            path: path.to_path_buf(),
            tensor: name.clone(),
            source,
        })?;
        out.insert(
            name,
            PthTensor {
                shape: t.shape,
                data,
                dtype: t.dtype,
            },
        );
    }
    Ok(out)
}

fn unwrap_state_dict(v: Value) -> Value {
    if let Value::Dict(items) = &v {
        for (k, inner) in items {
            if let Value::Str(s) = k
                && (s == "state_dict" || s == "model")
                && matches!(inner, Value::Dict(_))
            {
                return inner.clone();
            }
        }
    }
    v
}

fn element_size(dtype: &str) -> Option<usize> {
    Some(match dtype {
        "FloatStorage" | "IntStorage" => 4,
        "DoubleStorage" | "LongStorage" => 8,
        "HalfStorage" | "BFloat16Storage" | "ShortStorage" => 2,
        "ByteStorage" | "CharStorage" | "BoolStorage" => 1,
        _ => return None,
    })
}

fn decode(b: &[u8], dtype: &str) -> f32 {
    match dtype {
        "FloatStorage" => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
        "DoubleStorage" => f64::from_le_bytes(b.try_into().unwrap_or([0; 8])) as f32,
        "IntStorage" => i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32,
        "LongStorage" => i64::from_le_bytes(b.try_into().unwrap_or([0; 8])) as f32,
        "ShortStorage" => f32::from(i16::from_le_bytes([b[0], b[1]])),
        "HalfStorage" => half_to_f32(u16::from_le_bytes([b[0], b[1]])),
        "BFloat16Storage" => f32::from_bits(u32::from(u16::from_le_bytes([b[0], b[1]])) << 16),
        "CharStorage" => f32::from(b[0] as i8),
        _ => f32::from(b[0]),
    }
}

fn half_to_f32(h: u16) -> f32 {
    let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    let exp = i32::from((h >> 10) & 0x1f);
    let man = f32::from(h & 0x3ff);
    sign * match exp {
        0 => man * 2f32.powi(-24),
        31 if man == 0.0 => f32::INFINITY,
        31 => f32::NAN,
        e => (1.0 + man / 1024.0) * 2f32.powi(e - 15),
    }
}

/// Reads a strided view of a storage into a contiguous row-major vector.
fn gather(storage: &[u8], t: &TensorRef) -> Result<Vec<f32>, PickleError> {
    let es =
        element_size(&t.dtype).ok_or_else(|| PickleError::UnsupportedStorage(t.dtype.clone()))?;
    let n: usize = t.shape.iter().product();
    let mut out = Vec::with_capacity(n);
    let mut idx = vec![0usize; t.shape.len()];
    for _ in 0..n {
        let off = t.offset + idx.iter().zip(&t.stride).map(|(i, s)| i * s).sum::<usize>();
        let b = storage
            .get(off * es..(off + 1) * es)
            .ok_or(PickleError::PastStorage)?;
        out.push(decode(b, &t.dtype));
        for d in (0..idx.len()).rev() {
            idx[d] += 1;
            if idx[d] < t.shape[d] {
                break;
            }
            idx[d] = 0;
        }
    }
    Ok(out)
}

struct Unpickler<'a> {
    data: &'a [u8],
    pos: usize,
    stack: Vec<Value>,
    memo: BTreeMap<u32, Value>,
}

impl<'a> Unpickler<'a> {
    fn new(data: &'a [u8]) -> Self {
        Unpickler {
            data,
            pos: 0,
            stack: Vec::new(),
            memo: BTreeMap::new(),
        }
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], PickleError> {
        let s = self
            .data
            .get(self.pos..self.pos + n)
            .ok_or(PickleError::Truncated)?;
        self.pos += n;
        Ok(s)
    }

    fn u8(&mut self) -> Result<u8, PickleError> {
        Ok(self.take(1)?[0])
    }

    fn u32(&mut self) -> Result<u32, PickleError> {
        let b = self.take(4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    fn line(&mut self) -> Result<String, PickleError> {
        let start = self.pos;
        while self.u8()? != b'\n' {}
        Ok(String::from_utf8_lossy(&self.data[start..self.pos - 1]).into_owned())
    }

    fn pop(&mut self) -> Result<Value, PickleError> {
        self.stack.pop().ok_or(PickleError::StackUnderflow)
    }

    fn pop_mark(&mut self) -> Result<Vec<Value>, PickleError> {
        let at = self
            .stack
            .iter()
            .rposition(|v| matches!(v, Value::Mark))
            .ok_or(PickleError::MarkMissing)?;
        let items = self.stack.split_off(at + 1);
        self.stack.pop();
        Ok(items)
    }

    fn top(&mut self) -> Result<&mut Value, PickleError> {
        self.stack.last_mut().ok_or(PickleError::StackUnderflow)
    }

    fn run(mut self) -> Result<Value, PickleError> {
        loop {
            let op = self.u8()?;
            match op {
                0x80 => {
                    self.u8()?;
                } // PROTO
                0x95 => {
                    self.take(8)?;
                } // FRAME
                b'.' => return self.pop(),
                b'}' => self.stack.push(Value::Dict(vec![])),
                b']' => self.stack.push(Value::List(vec![])),
                b')' => self.stack.push(Value::Tuple(vec![])),
                b'(' => self.stack.push(Value::Mark),
                b'N' => self.stack.push(Value::None),
                0x88 => self.stack.push(Value::Bool(true)),
                0x89 => self.stack.push(Value::Bool(false)),
                b'K' => {
                    let v = i64::from(self.u8()?);
                    self.stack.push(Value::Int(v));
                }
                b'M' => {
                    let b = self.take(2)?;
                    self.stack
                        .push(Value::Int(i64::from(u16::from_le_bytes([b[0], b[1]]))));
                }
                b'J' => {
                    let v = i64::from(self.u32()? as i32);
                    self.stack.push(Value::Int(v));
                }
                0x8a => {
                    let n = self.u8()? as usize;
                    let b = self.take(n)?;
                    let mut v: i64 = 0;
                    for (i, &x) in b.iter().enumerate().take(8) {
                        v |= i64::from(x) << (8 * i);
                    }
                    if n > 0 && n < 8 && b[n - 1] & 0x80 != 0 {
                        v -= 1i64 << (8 * n);
                    }
                    self.stack.push(Value::Int(v));
                }
                b'G' => {
                    let b = self.take(8)?;
                    let v = f64::from_be_bytes(
                        b.try_into()
                            .map_err(|_| PickleError::Malformed("bad float"))?,
                    );
                    self.stack.push(Value::Float(v));
                }
                b'X' | 0x8c | 0x8d => {
                    let n = match op {
                        b'X' => self.u32()? as usize,
                        0x8c => self.u8()? as usize,
                        _ => {
                            let b = self.take(8)?;
                            u64::from_le_bytes(
                                b.try_into()
                                    .map_err(|_| PickleError::Malformed("bad length"))?,
                            ) as usize
                        }
                    };
                    let s = String::from_utf8_lossy(self.take(n)?).into_owned();
                    self.stack.push(Value::Str(s));
                }
                b'U' | b'T' | b'C' | b'B' => {
                    let n = if matches!(op, b'U' | b'C') {
                        self.u8()? as usize
                    } else {
                        self.u32()? as usize
                    };
                    let b = self.take(n)?.to_vec();
                    self.stack.push(if matches!(op, b'U' | b'T') {
                        Value::Str(String::from_utf8_lossy(&b).into_owned())
                    } else {
                        Value::Bytes(b)
                    });
                }
                b'q' => {
                    let k = u32::from(self.u8()?);
                    let v = self.top()?.clone();
                    self.memo.insert(k, v);
                }
                b'r' => {
                    let k = self.u32()?;
                    let v = self.top()?.clone();
                    self.memo.insert(k, v);
                }
                0x94 => {
                    let k = self.memo.len() as u32;
                    let v = self.top()?.clone();
                    self.memo.insert(k, v);
                }
                b'h' | b'j' => {
                    let k = if op == b'h' {
                        u32::from(self.u8()?)
                    } else {
                        self.u32()?
                    };
                    let v = self.memo.get(&k).cloned().ok_or(PickleError::MemoMiss)?;
                    self.stack.push(v);
                }
                b'c' => {
                    let module = self.line()?;
                    let name = self.line()?;
                    self.stack.push(Value::Global(module, name));
                }
                0x93 => {
                    let name = self.pop()?;
                    let module = self.pop()?;
                    match (module, name) {
                        (Value::Str(m), Value::Str(n)) => self.stack.push(Value::Global(m, n)),
                        _ => return Err(PickleError::Malformed("STACK_GLOBAL needs two strings")),
                    }
                }
                b't' => {
                    let items = self.pop_mark()?;
                    self.stack.push(Value::Tuple(items));
                }
                0x85..=0x87 => {
                    let n = (op - 0x84) as usize;
                    let at = self
                        .stack
                        .len()
                        .checked_sub(n)
                        .ok_or(PickleError::StackUnderflow)?;
                    let items = self.stack.split_off(at);
                    self.stack.push(Value::Tuple(items));
                }
                b'a' => {
                    let v = self.pop()?;
                    if let Value::List(l) = self.top()? {
                        l.push(v);
                    }
                }
                b'e' => {
                    let items = self.pop_mark()?;
                    if let Value::List(l) = self.top()? {
                        l.extend(items);
                    }
                }
                b's' => {
                    let v = self.pop()?;
                    let k = self.pop()?;
                    if let Value::Dict(d) = self.top()? {
                        d.push((k, v));
                    }
                }
                b'u' => {
                    let items = self.pop_mark()?;
                    if let Value::Dict(d) = self.top()? {
                        let mut it = items.into_iter();
                        while let (Some(k), Some(v)) = (it.next(), it.next()) {
                            d.push((k, v));
                        }
                    }
                }
                b'Q' => {
                    let pid = self.pop()?;
                    self.stack.push(persistent(pid)?);
                }
                b'R' => {
                    let args = self.pop()?;
                    let f = self.pop()?;
                    self.stack.push(reduce(f, args)?);
                }
                b'b' => {
                    // BUILD sets an object's state; state dicts only use it for `_metadata`.
                    self.pop()?;
                }
                0x81 => {
                    let _args = self.pop()?;
                    let cls = self.pop()?;
                    return Err(PickleError::ConstructsObject(format!("{cls:?}")));
                }
                _ => {
                    return Err(PickleError::UnsupportedOpcode {
                        op,
                        at: self.pos - 1,
                    });
                }
            }
        }
    }
}

fn persistent(pid: Value) -> Result<Value, PickleError> {
    let Value::Tuple(t) = pid else {
        return Err(PickleError::Malformed("persistent id is not a tuple"));
    };
    match t.as_slice() {
        [
            Value::Str(kind),
            Value::Global(_, dtype),
            Value::Str(key),
            ..,
        ] if kind == "storage" => Ok(Value::Storage {
            dtype: dtype.clone(),
            key: key.clone(),
        }),
        _ => Err(PickleError::PersistentId(format!("{t:?}"))),
    }
}

fn usizes(v: &Value) -> Result<Vec<usize>, PickleError> {
    match v {
        Value::Tuple(t) | Value::List(t) => t
            .iter()
            .map(|x| match x {
                Value::Int(i) if *i >= 0 => Ok(*i as usize),
                _ => Err(PickleError::SizeEntry(format!("{x:?}"))),
            })
            .collect(),
        _ => Err(PickleError::NotSizes(format!("{v:?}"))),
    }
}

fn reduce(f: Value, args: Value) -> Result<Value, PickleError> {
    let Value::Global(module, name) = &f else {
        return Err(PickleError::ReduceOn(format!("{f:?}")));
    };
    let Value::Tuple(a) = args else {
        return Err(PickleError::Malformed("REDUCE arguments are not a tuple"));
    };
    match (module.as_str(), name.as_str()) {
        ("torch._utils", "_rebuild_tensor_v2") | ("torch._utils", "_rebuild_tensor") => {
            let (
                Some(Value::Storage { dtype, key }),
                Some(Value::Int(offset)),
                Some(size),
                Some(stride),
            ) = (a.first(), a.get(1), a.get(2), a.get(3))
            else {
                return Err(PickleError::Malformed(
                    "malformed _rebuild_tensor arguments",
                ));
            };
            Ok(Value::Tensor(TensorRef {
                dtype: dtype.clone(),
                key: key.clone(),
                offset: *offset as usize,
                shape: usizes(size)?,
                stride: usizes(stride)?,
            }))
        }
        ("torch._utils", "_rebuild_parameter") => a
            .into_iter()
            .next()
            .ok_or(PickleError::Malformed("empty _rebuild_parameter")),
        ("collections", "OrderedDict") => Ok(Value::Dict(vec![])),
        _ => Err(PickleError::ForbiddenCall {
            module: module.clone(),
            name: name.clone(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strided_views_and_dtypes_decode() {
        // A 2×2 transposed view of [0, 1, 2, 3] (stride [1, 2]).
        let storage: Vec<u8> = [0f32, 1.0, 2.0, 3.0]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let t = TensorRef {
            dtype: "FloatStorage".into(),
            key: "0".into(),
            offset: 0,
            shape: vec![2, 2],
            stride: vec![1, 2],
        };
        assert_eq!(gather(&storage, &t).unwrap(), vec![0.0, 2.0, 1.0, 3.0]);
        let long: Vec<u8> = 7i64.to_le_bytes().to_vec();
        let s = TensorRef {
            dtype: "LongStorage".into(),
            key: "1".into(),
            offset: 0,
            shape: vec![],
            stride: vec![],
        };
        assert_eq!(gather(&long, &s).unwrap(), vec![7.0]);
        assert_eq!(half_to_f32(0x3c00), 1.0);
        assert_eq!(half_to_f32(0xc000), -2.0);
        let past = TensorRef {
            offset: 3,
            shape: vec![2],
            stride: vec![1],
            ..t
        };
        assert!(gather(&storage, &past).is_err());
    }

    #[test]
    fn a_pickle_that_calls_anything_else_is_refused() {
        // PROTO 2, GLOBAL os system, ( 'ls' t, REDUCE, STOP
        let mut p = vec![0x80, 2];
        p.extend_from_slice(b"cos\nsystem\n(X");
        p.extend_from_slice(&2u32.to_le_bytes());
        p.extend_from_slice(b"lstR.");
        let e = Unpickler::new(&p).run().unwrap_err();
        assert!(matches!(e, PickleError::ForbiddenCall { .. }), "{e}");
        assert!(e.to_string().contains("os.system"), "{e}");
    }
}
