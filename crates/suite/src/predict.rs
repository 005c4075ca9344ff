//! The prediction stage with its content-addressed cache: a prediction is stored under the hash
//! of the model's identity (name, parameters, the bytes of the files it names) and of the input
//! images' bytes, so a rerun recomputes only what changed, whatever the config around it.

use crate::config::hex;
use crate::error::SuiteError;
use crate::fog::{Fogged, pair_paths};
use crate::prepare::{BenchDataset, BenchModel, file_hash};
use matcher::StereoInput;
use sha2::{Digest, Sha256};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use stereo_io::{read_image, write_disparity};

/// One prediction: where it is, or why there is none.
#[derive(Debug)]
pub struct Predicted {
    pub(crate) path: std::result::Result<PathBuf, SuiteError>,
    /// Seconds the model took (None when read from the cache or failed).
    pub seconds: Option<f64>,
    pub(crate) cached: bool,
    /// The model's fog estimates (transmission, airlight files), for models that make them.
    pub fog: Option<[PathBuf; 2]>,
}

/// SHA-256 of the input images, each file read once per run: every model sees the same pairs.
#[derive(Default)]
pub struct FileHashes(Mutex<HashMap<PathBuf, String>>);

impl FileHashes {
    pub(crate) fn get(&self, path: &Path) -> std::result::Result<String, SuiteError> {
        if let Some(h) = self.0.lock().expect("hash memo").get(path) {
            return Ok(h.clone());
        }
        let h = file_hash(path).map_err(|source| SuiteError::ReadInput {
            path: path.to_path_buf(),
            source,
        })?;
        self.0
            .lock()
            .expect("hash memo")
            .insert(path.to_path_buf(), h.clone());
        Ok(h)
    }
}

/// Cache key of a model on a pair (with the clean pair for models that need it). Identities
/// name parameters and weight files, not code: a change that alters a model's maps under the
/// same parameters must bump the version line below, or caches serve the old maps.
pub fn cache_key(
    model: &BenchModel,
    max_disp: Option<usize>,
    inputs: &[&Path],
    hashes: &FileHashes,
) -> std::result::Result<String, SuiteError> {
    let mut h = Sha256::new();
    h.update(b"fogbench prediction v1\n");
    h.update(model.identity.as_bytes());
    h.update(format!("\nmax_disp {max_disp:?}\n").as_bytes());
    for p in inputs {
        h.update(hashes.get(p)?.as_bytes());
        h.update(b"\n");
    }
    Ok(hex(&h.finalize()))
}

/// Runs (or finds in the cache) `model` on sample `s` under a condition.
pub fn predict_one(
    model: &BenchModel,
    d: &BenchDataset,
    s: &stereo_io::Sample,
    fogged: &Fogged,
    cache: &Path,
    hashes: &FileHashes,
) -> Predicted {
    let failed = |e: SuiteError| Predicted {
        path: Err(e),
        seconds: None,
        cached: false,
        fog: None,
    };
    let m = match &model.matcher {
        Ok(m) => m,
        Err(e) => return failed(SuiteError::ModelNotBuilt(e.clone())),
    };
    if let Some(reason) = fogged.failed.get(&s.id) {
        return failed(SuiteError::FogFailed(reason.clone()));
    }
    let (left, right) = pair_paths(&d.data, s, fogged);
    let needs_clean = m.needs_clean_pair();
    let mut inputs: Vec<&Path> = vec![&left, &right];
    if needs_clean {
        inputs.extend([s.left.as_path(), s.right.as_path()]);
    }
    let key = match cache_key(model, d.max_disp, &inputs, hashes) {
        Ok(k) => k,
        Err(e) => return failed(e),
    };
    let dir = cache.join("pred").join(&key[..2]);
    let path = dir.join(format!("{key}.pfm"));
    let fog = m
        .estimates_fog()
        .then(|| stereo_io::fog_estimate::paths(&dir, &format!("{key}.fog")));
    let have_fog = fog.as_ref().is_none_or(|f| f.iter().all(|p| p.is_file()));
    if model.cacheable && path.is_file() && have_fog {
        return Predicted {
            path: Ok(path),
            seconds: None,
            cached: true,
            fog,
        };
    }
    let run = || -> std::result::Result<f64, SuiteError> {
        let (l, r) = (read_image(&left)?, read_image(&right)?);
        let clean = if needs_clean {
            Some((read_image(&s.left)?, read_image(&s.right)?))
        } else {
            None
        };
        let mut input = StereoInput::new(&l, &r);
        input.id = Some(&s.id);
        input.max_disp = d.max_disp;
        input.clean = clean.as_ref().map(|(a, b)| (a, b));
        let t = std::time::Instant::now();
        let (disp, estimate) = if fog.is_some() {
            m.predict_with_fog(&input)?
        } else {
            (m.predict(&input)?, None)
        };
        let secs = t.elapsed().as_secs_f64();
        if (disp.width, disp.height) != (l.width, l.height) {
            return Err(SuiteError::WrongSize {
                got: (disp.width, disp.height),
                pair: (l.width, l.height),
            });
        }
        if let Some([t_path, a_path]) = &fog {
            let none = |what| SuiteError::NoEstimate { what };
            let e = estimate.ok_or_else(|| none("fog estimate"))?;
            let t = e.transmission.ok_or_else(|| none("transmission"))?;
            let a = e.airlight.ok_or_else(|| none("airlight"))?;
            write_disparity(t_path, &t, None)?;
            stereo_io::fog_estimate::write_airlight(a_path, a)?;
        }
        // The disparity last: its presence marks the entry complete.
        write_disparity(&path, &disp, None)?;
        Ok(secs)
    };
    match run() {
        Ok(secs) => Predicted {
            path: Ok(path),
            seconds: Some(secs),
            cached: false,
            fog,
        },
        Err(e) => failed(e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(identity: &str) -> BenchModel {
        BenchModel {
            label: "m".into(),
            group: None,
            spec: "m".into(),
            matcher: Err("not built".into()),
            identity: identity.into(),
            cacheable: true,
            train_seconds: None,
        }
    }

    #[test]
    fn keys_follow_content_not_paths() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b, c) = (
            dir.path().join("a.png"),
            dir.path().join("b.png"),
            dir.path().join("c.png"),
        );
        std::fs::write(&a, b"left").unwrap();
        std::fs::write(&b, b"left").unwrap();
        std::fs::write(&c, b"right").unwrap();
        let m = model("sgm");
        let hs = FileHashes::default();
        let k = cache_key(&m, Some(64), &[&a, &c], &hs).unwrap();
        assert_eq!(k, cache_key(&m, Some(64), &[&b, &c], &hs).unwrap());
        assert_ne!(k, cache_key(&m, Some(64), &[&c, &a], &hs).unwrap());
        assert_ne!(k, cache_key(&m, Some(32), &[&a, &c], &hs).unwrap());
        assert_ne!(
            k,
            cache_key(&model("sgm file 00"), Some(64), &[&a, &c], &hs).unwrap()
        );
        let e = cache_key(&m, None, &[&dir.path().join("missing.png")], &hs)
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing.png"), "{e}");
    }
}
