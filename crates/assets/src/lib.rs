//! The data an installed fogbench carries, so that a binary copied anywhere runs its demo and
//! its shipped models without the checkout it was built from: the demo's real samples
//! (`datasets/samples`), the shipped weights and the reference scripts the speed benchmarks run
//! (`benches/`). They are embedded at build time and unpacked once into a per-user cache folder
//! named by their content hash, so concurrent runs and different versions never mix. It is not
//! a download manager: nothing is fetched, and datasets beyond the samples are the user's.

#![warn(missing_docs)]

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

mod embedded {
    include!(concat!(env!("OUT_DIR"), "/embedded.rs"));
}

/// Why embedded data could not be read or unpacked.
#[derive(Debug, thiserror::Error)]
pub enum AssetError {
    /// Writing the files into the cache folder failed.
    #[error(
        "cannot unpack fogbench's embedded data into {dir} (set FOGBENCH_ASSETS to a writable folder): {source}"
    )]
    Unpack {
        /// The folder being unpacked into.
        dir: PathBuf,
        /// The filesystem error.
        source: std::io::Error,
    },
    /// No embedded file has that path.
    #[error("{name}: no such embedded file")]
    Unknown {
        /// The path asked for, relative to [`base`].
        name: String,
    },
}

/// A model trained and shipped with fogbench: what `--model NAME` alone means.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shipped {
    /// The spec that names it (`cfdnet`).
    pub spec: &'static str,
    /// The weights, relative to [`base`].
    pub file: &'static str,
    /// One line for `fogbench models`: the network, its training data and what it is for.
    pub what: &'static str,
}

/// The shipped weights; the first of each network is what its name alone means.
pub const SHIPPED: [Shipped; 9] = [
    Shipped {
        spec: "cfdnet",
        file: "weights/cfdnet-small-flyingshapes/student.cfd",
        what: "CFDNet small student (FlyingShapes, the paper's fog); beats SGM on clean and foggy FlyingShapes",
    },
    Shipped {
        spec: "cfdnet:teacher",
        file: "weights/cfdnet-small-flyingshapes/teacher.cfd",
        what: "CFDNet small teacher (clean FlyingShapes); needs the clean pair",
    },
    Shipped {
        spec: "cfdnet:realistic",
        file: "weights/cfdnet-small-realistic/student.cfd",
        what: "CFDNet small student fine-tuned on realistic scenes (photo textures, streets and rooms, camera effects, RAFT-Stereo's augmentation); the best validated step (2250) of a run still training: a sixth to two fifths of the shipped student's error rates on the real samples, still 1.3–6× SGM's",
    },
    Shipped {
        spec: "ffa:tiny",
        file: "weights/ffa-tiny-flyingshapes/ffa.cfd",
        what: "FFA-Net tiny dehazer (FlyingShapes fog), for ffa:W+MODEL",
    },
    Shipped {
        spec: "aod:tiny",
        file: "weights/aod-net-flyingshapes/aod.cfd",
        what: "AOD-Net dehazer (FlyingShapes fog), for aod:W+MODEL",
    },
    Shipped {
        spec: "aod:realistic",
        file: "weights/aod-net-realistic/aod.cfd",
        what: "AOD-Net fine-tuned on realistic scenes (photo textures, streets and rooms, camera effects); better on fog, worse on clean pairs than aod:tiny",
    },
    Shipped {
        spec: "sdnet",
        file: "weights/sdnet-tiny-flyingshapes/sdnet.cfd",
        what: "SDNet tiny (foggy FlyingShapes only): disparity, transmission and airlight; fails on clean pairs",
    },
    Shipped {
        spec: "ssmdnet",
        file: "weights/ssmdnet-tiny-flyingshapes/ssmdnet.cfd",
        what: "SSMDNet tiny (foggy FlyingShapes only): disparity, transmission and airlight; fails on clean pairs",
    },
    Shipped {
        spec: "foggystereo",
        file: "weights/foggystereo-tiny-flyingshapes/foggystereo.cfd",
        what: "FoggyStereo tiny (foggy FlyingShapes only, 1000 steps): disparity, extinction and airlight",
    },
];

/// Every embedded file: its path relative to [`base`] and its bytes.
pub fn files() -> &'static [(&'static str, &'static [u8])] {
    embedded::FILES
}

/// The embedded bytes of `name` (`benches/raft_pytorch.py`).
pub fn bytes(name: &str) -> Result<&'static [u8], AssetError> {
    files()
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, b)| *b)
        .ok_or_else(|| AssetError::Unknown {
            name: name.to_string(),
        })
}

/// SHA-256 over every file's name and bytes, its first 16 hex digits: the unpacked folder's
/// name.
fn content_hash() -> String {
    let mut h = stereo_io::hash::Sha256Hex::new();
    for (name, bytes) in files() {
        h.update((name.len() as u64).to_le_bytes());
        h.update(name.as_bytes());
        h.update((bytes.len() as u64).to_le_bytes());
        h.update(bytes);
    }
    let mut hex = h.finish();
    hex.truncate(16);
    hex
}

/// Where unpacked data lives: `$FOGBENCH_ASSETS`, else `$XDG_CACHE_HOME/fogbench`, else
/// `~/.cache/fogbench`, else the temporary folder.
fn cache_root() -> PathBuf {
    let var = |k: &str| {
        std::env::var_os(k)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    var("FOGBENCH_ASSETS")
        .or_else(|| var("XDG_CACHE_HOME").map(|d| d.join("fogbench")))
        .or_else(|| var("HOME").map(|d| d.join(".cache/fogbench")))
        .unwrap_or_else(|| std::env::temp_dir().join("fogbench"))
}

/// Marks a completely unpacked folder; written last.
const COMPLETE: &str = ".complete";

/// Unpacks every file into a fresh folder beside `dir`, then renames it into place, so that a
/// folder at `dir` is always whole (a concurrent run that wins the rename is as good).
fn unpack(dir: &Path) -> Result<(), AssetError> {
    let err = |source| AssetError::Unpack {
        dir: dir.to_path_buf(),
        source,
    };
    let parent = dir.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent).map_err(err)?;
    let tmp = tempfile::Builder::new()
        .prefix(".unpacking-")
        .tempdir_in(parent)
        .map_err(err)?;
    for (name, bytes) in files() {
        let p = tmp.path().join(name);
        if let Some(d) = p.parent() {
            std::fs::create_dir_all(d).map_err(err)?;
        }
        std::fs::write(&p, bytes).map_err(err)?;
    }
    std::fs::write(tmp.path().join(COMPLETE), content_hash()).map_err(err)?;
    let tmp = tmp.keep();
    if let Err(e) = std::fs::rename(&tmp, dir) {
        let _ = std::fs::remove_dir_all(&tmp);
        if !dir.join(COMPLETE).is_file() {
            return Err(err(e));
        }
    }
    Ok(())
}

/// A folder holding every embedded file at its repository path (`datasets/samples/…`,
/// `weights/…`, `benches/…`), unpacked on first use.
pub fn base() -> Result<PathBuf, AssetError> {
    static BASE: OnceLock<PathBuf> = OnceLock::new();
    if let Some(b) = BASE.get() {
        return Ok(b.clone());
    }
    let dir = cache_root().join(format!("assets-{}", content_hash()));
    if !dir.join(COMPLETE).is_file() {
        unpack(&dir)?;
    }
    Ok(BASE.get_or_init(|| dir).clone())
}

/// The unpacked path of embedded file `name`.
pub fn path(name: &str) -> Result<PathBuf, AssetError> {
    bytes(name)?;
    Ok(base()?.join(name))
}

/// The shipped model `spec` names (`cfdnet`, `cfdnet:teacher`, …), if any.
pub fn shipped(spec: &str) -> Option<&'static Shipped> {
    SHIPPED.iter().find(|s| s.spec == spec)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unpacks_every_file_whole_and_once() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("assets-x");
        unpack(&target).unwrap();
        for (name, bytes) in files() {
            assert_eq!(&std::fs::read(target.join(name)).unwrap(), bytes, "{name}");
        }
        assert_eq!(
            std::fs::read_to_string(target.join(COMPLETE)).unwrap(),
            content_hash()
        );
        // A second unpack into a complete folder keeps it (a concurrent run lost the race).
        unpack(&target).unwrap();
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(left.len(), 1, "no temporary folder is left behind");
    }

    #[test]
    fn the_shipped_weights_and_demo_samples_are_embedded() {
        for s in SHIPPED {
            assert!(bytes(s.file).unwrap().len() > 1000, "{}", s.file);
        }
        assert!(
            files()
                .iter()
                .any(|(n, _)| n.starts_with("datasets/samples/kitti2015/"))
        );
        assert!(bytes("benches/raft_pytorch.py").is_ok());
        assert!(matches!(bytes("nope"), Err(AssetError::Unknown { .. })));
        assert_eq!(shipped("cfdnet").unwrap().file, SHIPPED[0].file);
    }
}
