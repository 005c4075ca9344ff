//! The prediction stage with its content-addressed cache: a prediction is stored under the hash
//! of the model's identity (name, parameters, the bytes of the files it names) and of the input
//! images' bytes, so a rerun recomputes only what changed, whatever the config around it. The
//! identity carries the output versions of the code that made the maps (`Matcher::output_versions`),
//! so an upgrade that changes them never serves the old ones; and every entry records the
//! SHA-256 of its files when written (`KEY.sha256`), checked before it is served, so a damaged
//! entry is recomputed, not scored.

use crate::error::SuiteError;
use crate::fog::{Fogged, pair_paths};
use crate::prepare::{BenchDataset, BenchModel, file_hash};
use matcher::{FogEstimate, Matcher, StereoInput};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use stereo_io::{DisparityMap, read_image, write_disparity};

/// What one run of a model on a sample gave.
#[derive(Debug)]
pub struct SampleRun {
    /// The disparity of the left view, its size checked to be the pair's.
    pub disparity: DisparityMap,
    /// The model's fog estimate (only when asked for, and only from models that make one).
    pub fog: Option<FogEstimate>,
    /// Seconds the model took (reading the images not included).
    pub seconds: f64,
}

/// Runs model `m` on sample `s` of a dataset: on the pair `views` (the sample's own views, or a
/// fogged copy of them), with the sample's id, `max_disp`, and the sample's own (clean) views as
/// the clean pair when the model needs one. The one runner of `fogbench predict` on a dataset
/// and of the benchmark's prediction stage: a disparity that is not the pair's size is an
/// error ([`SuiteError::WrongSize`]). With `with_fog`, the model's fog estimate is asked for
/// too (`Matcher::predict_with_fog`).
pub fn run_sample(
    m: &dyn Matcher,
    s: &stereo_io::Sample,
    views: (&Path, &Path),
    max_disp: Option<usize>,
    with_fog: bool,
) -> std::result::Result<SampleRun, SuiteError> {
    let own = views == (s.left.as_path(), s.right.as_path());
    let (l, r) = if own {
        s.read_pair()?
    } else {
        (read_image(views.0)?, read_image(views.1)?)
    };
    let clean = match (m.needs_clean_pair(), own) {
        (false, _) => None,
        (true, true) => Some((l.clone(), r.clone())),
        (true, false) => Some((read_image(&s.left)?, read_image(&s.right)?)),
    };
    let mut input = StereoInput::new(&l, &r);
    input.id = Some(&s.id);
    input.max_disp = max_disp;
    input.clean = clean.as_ref().map(|(a, b)| (a, b));
    let t = std::time::Instant::now();
    let (disparity, fog) = if with_fog {
        m.predict_with_fog(&input)?
    } else {
        (m.predict(&input)?, None)
    };
    let seconds = t.elapsed().as_secs_f64();
    if (disparity.width, disparity.height) != (l.width, l.height) {
        return Err(SuiteError::WrongSize {
            got: (disparity.width, disparity.height),
            pair: (l.width, l.height),
        });
    }
    Ok(SampleRun {
        disparity,
        fog,
        seconds,
    })
}

/// One prediction: where it is, or why there is none.
#[derive(Debug)]
pub struct Predicted {
    pub(crate) path: std::result::Result<PathBuf, SuiteError>,
    /// Seconds the model took (None when read from the cache or failed).
    pub seconds: Option<f64>,
    pub(crate) cached: bool,
    /// The model's fog estimates (transmission, airlight files), for models that make them.
    pub fog: Option<[PathBuf; 2]>,
    /// Why a cache entry found for this pair was not served (damaged, incomplete).
    pub warning: Option<String>,
}

/// The checksum file of the entry whose disparity is `disp`: `KEY.sha256`.
fn sums_path(disp: &Path) -> PathBuf {
    disp.with_extension("sha256")
}

/// Name of a file of the entry as the checksum file lists it.
fn entry_name(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Records the SHA-256 of each of the entry's files (as read back from disk) in `KEY.sha256`,
/// written last: its presence marks the entry complete.
fn write_sums(disp: &Path, files: &[&Path]) -> std::result::Result<(), SuiteError> {
    let mut text = String::new();
    for f in files {
        let h = file_hash(f).map_err(|source| SuiteError::ReadInput {
            path: f.to_path_buf(),
            source,
        })?;
        text.push_str(&format!("{h}  {}\n", entry_name(f)));
    }
    stereo_io::atomic::write_bytes_atomic(&sums_path(disp), text.as_bytes())?;
    Ok(())
}

/// Whether the entry of `disp` with `files` is whole: `Ok` when every file matches its recorded
/// SHA-256, else why not (for the warning).
fn verify_sums(disp: &Path, files: &[&Path]) -> std::result::Result<(), String> {
    let sums = sums_path(disp);
    let text = std::fs::read_to_string(&sums)
        .map_err(|e| format!("{}: no checksum file ({e})", sums.display()))?;
    let recorded: HashMap<&str, &str> = text
        .lines()
        .filter_map(|l| l.split_once("  ").map(|(h, n)| (n, h)))
        .collect();
    if recorded.len() != files.len() {
        return Err(format!("{}: lists another set of files", sums.display()));
    }
    for f in files {
        let got = file_hash(f).map_err(|e| format!("{}: {e}", f.display()))?;
        if recorded.get(entry_name(f).as_str()) != Some(&got.as_str()) {
            return Err(format!(
                "{}: does not match its checksum (damaged)",
                f.display()
            ));
        }
    }
    Ok(())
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
/// name parameters, weight files and the code's output versions (each family's constant, held
/// to its bytes by a golden test), so a change to a model's maps changes the key by itself; the
/// version line below changes only with the key's own layout.
pub fn cache_key(
    model: &BenchModel,
    max_disp: Option<usize>,
    inputs: &[&Path],
    hashes: &FileHashes,
) -> std::result::Result<String, SuiteError> {
    key_of(
        b"fogbench prediction v1\n",
        &model.identity,
        max_disp,
        inputs,
        hashes,
    )
}

fn key_of(
    head: &[u8],
    identity: &str,
    max_disp: Option<usize>,
    inputs: &[&Path],
    hashes: &FileHashes,
) -> std::result::Result<String, SuiteError> {
    let mut h = stereo_io::hash::Sha256Hex::new();
    h.update(head);
    h.update(identity.as_bytes());
    h.update(format!("\nmax_disp {max_disp:?}\n").as_bytes());
    for p in inputs {
        h.update(hashes.get(p)?.as_bytes());
        h.update(b"\n");
    }
    Ok(h.finish())
}

/// The model's identity without its output versions, and those versions (`sgm@1`): `None`
/// for models that declare none (`cmd:`, `preds:`).
fn split_versions(identity: &str) -> Option<(&str, &str)> {
    identity.rsplit_once(" output ")
}

/// `pred/XX/ALIAS.latest`: the key of the latest entry made for this (model less its output
/// versions, inputs), with those versions, so that `--offline` can find an entry an older
/// fogbench made. Nothing else reads it: an entry is only ever served under its own key.
fn alias_path(
    cache: &Path,
    model: &BenchModel,
    max_disp: Option<usize>,
    inputs: &[&Path],
    hashes: &FileHashes,
) -> Option<PathBuf> {
    let (loose, _) = split_versions(&model.identity)?;
    let k = key_of(
        b"fogbench prediction alias v1\n",
        loose,
        max_disp,
        inputs,
        hashes,
    )
    .ok()?;
    Some(cache.join("pred").join(&k[..2]).join(format!("{k}.latest")))
}

/// The files of the entry `key` (fog estimates first, the disparity last) and its disparity.
fn entry_files(cache: &Path, key: &str, fog: bool) -> (PathBuf, Option<[PathBuf; 2]>) {
    let dir = cache.join("pred").join(&key[..2]);
    let fog = fog.then(|| stereo_io::fog_estimate::paths(&dir, &format!("{key}.fog")));
    (dir.join(format!("{key}.pfm")), fog)
}

/// With `--offline`: the entry another output version of the model made on these inputs, if
/// the alias names one that is whole, with the versions it was made by.
fn older_entry(
    alias: &Path,
    key: &str,
    cache: &Path,
    fog: bool,
) -> Option<(PathBuf, Option<[PathBuf; 2]>, String)> {
    let text = std::fs::read_to_string(alias).ok()?;
    let (old, tag) = text.trim_end().split_once(' ')?;
    if old == key || old.len() < 2 || !old.bytes().all(|b| b.is_ascii_hexdigit()) {
        return None;
    }
    let (path, fog) = entry_files(cache, old, fog);
    let mut files: Vec<&Path> = fog.iter().flatten().map(PathBuf::as_path).collect();
    files.push(&path);
    verify_sums(&path, &files).ok()?;
    Some((path, fog, tag.to_string()))
}

/// Runs (or finds in the cache) `model` on sample `s` under a condition. With `offline`, an
/// entry made by another output version of the model (an older fogbench) is served, with a
/// warning naming it and both versions, when this version's entry is missing.
pub fn predict_one(
    model: &BenchModel,
    d: &BenchDataset,
    s: &stereo_io::Sample,
    fogged: &Fogged,
    cache: &Path,
    hashes: &FileHashes,
    offline: bool,
) -> Predicted {
    let failed = |e: SuiteError| Predicted {
        path: Err(e),
        seconds: None,
        cached: false,
        fog: None,
        warning: None,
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
    let (path, fog) = entry_files(cache, &key, m.estimates_fog());
    let alias = model
        .cacheable
        .then(|| alias_path(cache, model, d.max_disp, &inputs, hashes))
        .flatten();
    let mut files: Vec<&Path> = fog.iter().flatten().map(PathBuf::as_path).collect();
    files.push(&path);
    let mut warning = None;
    if model.cacheable && path.is_file() {
        match verify_sums(&path, &files) {
            Ok(()) => {
                return Predicted {
                    path: Ok(path.clone()),
                    seconds: None,
                    cached: true,
                    fog,
                    warning: None,
                };
            }
            Err(why) => {
                warning = Some(format!(
                    "cache entry of {} on {}: {why}; recomputed",
                    model.label, s.id
                ));
            }
        }
    }
    if offline
        && warning.is_none()
        && let Some(a) = &alias
        && let Some((old, old_fog, old_tag)) = older_entry(a, &key, cache, fog.is_some())
    {
        let now = split_versions(&model.identity).map_or("", |(_, t)| t);
        return Predicted {
            warning: Some(format!(
                "--offline: cache entry {} of {} on {} was made by {old_tag}, not this \
                 fogbench's {now}; served as it is, not recomputed",
                old.display(),
                model.label,
                s.id
            )),
            path: Ok(old),
            seconds: None,
            cached: true,
            fog: old_fog,
        };
    }
    let run = || -> std::result::Result<f64, SuiteError> {
        let SampleRun {
            disparity: disp,
            fog: estimate,
            seconds: secs,
        } = run_sample(
            &**m,
            s,
            (left.as_path(), right.as_path()),
            d.max_disp,
            fog.is_some(),
        )?;
        // The entry's files as one: a termination signal waits for the whole entry.
        stereo_io::atomic::uninterrupted(|| -> std::result::Result<(), SuiteError> {
            if let Some([t_path, a_path]) = &fog {
                let none = |what| SuiteError::NoEstimate { what };
                let e = estimate.ok_or_else(|| none("fog estimate"))?;
                let t = e.transmission.ok_or_else(|| none("transmission"))?;
                let a = e.airlight.ok_or_else(|| none("airlight"))?;
                write_disparity(t_path, &t, None)?;
                stereo_io::fog_estimate::write_airlight(a_path, a)?;
            }
            write_disparity(&path, &disp, None)?;
            if model.cacheable {
                // The checksums last: their presence marks the entry complete.
                write_sums(&path, &files)?;
            }
            if let (Some(a), Some((_, tag))) = (&alias, split_versions(&model.identity)) {
                stereo_io::atomic::write_bytes_atomic(a, format!("{key} {tag}\n").as_bytes())?;
            }
            Ok(())
        })?;
        Ok(secs)
    };
    match run() {
        Ok(secs) => Predicted {
            path: Ok(path),
            seconds: Some(secs),
            cached: false,
            fog,
            warning,
        },
        Err(e) => Predicted {
            warning,
            ..failed(e)
        },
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

    /// A model whose maps are `value` everywhere, declaring output version `version`.
    struct Versioned {
        value: f32,
        version: u32,
    }

    impl matcher::Matcher for Versioned {
        fn name(&self) -> String {
            "versioned".into()
        }
        fn output_versions(&self) -> Vec<matcher::OutputVersion> {
            vec![matcher::OutputVersion {
                family: "versioned",
                version: self.version,
                golden: "",
                file: file!(),
            }]
        }
        fn predict(
            &self,
            i: &StereoInput,
        ) -> std::result::Result<stereo_io::DisparityMap, matcher::MatchError> {
            let (w, h) = (i.left.width, i.left.height);
            Ok(stereo_io::DisparityMap::from_vec(
                w,
                h,
                vec![self.value; w * h],
            ))
        }
    }

    fn versioned(value: f32, version: u32) -> BenchModel {
        let m = Versioned { value, version };
        BenchModel {
            identity: models::identity("versioned", Some(&m)),
            matcher: Ok(Box::new(m)),
            ..model("unused")
        }
    }

    #[test]
    fn an_entry_of_another_output_version_is_recomputed_never_served() {
        let dir = tempfile::tempdir().unwrap();
        let cfg = crate::config::BenchConfig::parse(
            "title = \"v\"\n[[dataset]]\nname = \"fs\"\nflyingshapes = { count = 1, width = 48, height = 32, seed = 1 }\n[[condition]]\nname = \"clean\"\n[[model]]\nspec = \"sgm\"\n",
            Path::new("v.toml"),
        )
        .unwrap();
        let cache = dir.path().join("cache");
        let ds = crate::prepare::datasets(&cfg, dir.path(), &cache, &|| {}).unwrap();
        let (d, s) = (&ds[0], &ds[0].data.samples[0]);
        let hs = FileHashes::default();
        let run = |m: &BenchModel| {
            let p = predict_one(m, d, s, &Fogged::default(), &cache, &hs, false);
            let path = p.path.unwrap();
            let map = stereo_io::read_disparity(&path, None).unwrap();
            (p.cached, map.data[0], p.warning)
        };
        // Written by version 1, then served to version 1.
        assert_eq!(run(&versioned(1.0, 1)), (false, 1.0, None));
        assert_eq!(run(&versioned(1.0, 1)), (true, 1.0, None));
        // The upgraded code makes other maps under the same name and parameters: recomputed.
        assert_eq!(run(&versioned(2.0, 2)), (false, 2.0, None));
        assert_eq!(run(&versioned(2.0, 2)), (true, 2.0, None));
        // Both versions' entries live side by side (shards of two releases never clobber).
        assert_eq!(run(&versioned(1.0, 1)), (true, 1.0, None));
    }

    #[test]
    fn offline_serves_an_older_versions_entry_with_a_warning_and_only_then() {
        let dir = tempfile::tempdir().unwrap();
        let cfg = crate::config::BenchConfig::parse(
            "title = \"v\"\n[[dataset]]\nname = \"fs\"\nflyingshapes = { count = 1, width = 48, height = 32, seed = 1 }\n[[condition]]\nname = \"clean\"\n[[model]]\nspec = \"sgm\"\n",
            Path::new("v.toml"),
        )
        .unwrap();
        let cache = dir.path().join("cache");
        let ds = crate::prepare::datasets(&cfg, dir.path(), &cache, &|| {}).unwrap();
        let (d, s) = (&ds[0], &ds[0].data.samples[0]);
        let hs = FileHashes::default();
        let run = |m: &BenchModel, offline: bool| {
            let p = predict_one(m, d, s, &Fogged::default(), &cache, &hs, offline);
            let path = p.path.unwrap();
            let map = stereo_io::read_disparity(&path, None).unwrap();
            (p.cached, map.data[0], p.warning)
        };
        assert_eq!(run(&versioned(1.0, 1), false), (false, 1.0, None));
        // The upgrade, offline: version 1's entry served as it is, saying so.
        let (cached, value, warning) = run(&versioned(2.0, 2), true);
        assert_eq!((cached, value), (true, 1.0));
        let w = warning.expect("a warning");
        assert!(
            w.contains("versioned@1") && w.contains("versioned@2") && w.contains(".pfm"),
            "{w}"
        );
        // Not offline: recomputed, and from then on version 2's entry is served, offline too.
        assert_eq!(run(&versioned(2.0, 2), false), (false, 2.0, None));
        assert_eq!(run(&versioned(2.0, 2), true), (true, 2.0, None));
        // A damaged older entry is not served even offline.
        let dir3 = tempfile::tempdir().unwrap();
        let cache3 = dir3.path().join("cache");
        let p = predict_one(
            &versioned(1.0, 1),
            d,
            s,
            &Fogged::default(),
            &cache3,
            &hs,
            false,
        );
        let old = p.path.unwrap();
        let mut bytes = std::fs::read(&old).unwrap();
        let n = bytes.len();
        bytes[n - 1] ^= 0x40;
        std::fs::write(&old, bytes).unwrap();
        let p = predict_one(
            &versioned(2.0, 2),
            d,
            s,
            &Fogged::default(),
            &cache3,
            &hs,
            true,
        );
        assert_eq!((p.cached, p.warning), (false, None));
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
