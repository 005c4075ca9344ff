//! `fog_manifest.csv`: one row per fogged sample, recording everything needed to reproduce it,
//! the SHA-256 of its inputs (images, disparities, calibration) and of each output, sorted by
//! sample id so that shards, thread counts and resumed runs produce the same file.

use crate::error::{FogError, Result};
use std::collections::BTreeMap;
use std::path::Path;
use stereo_io::csv;

/// The manifest's file name, directly under the run's OUT folder.
pub const MANIFEST: &str = "fog_manifest.csv";
/// Rows of a run in progress; merged into the manifest when the run ends.
pub const JOURNAL_PREFIX: &str = ".fog_journal";

/// The manifest's columns, in [`Row`]'s field order.
pub(crate) const HEADER: [&str; 18] = [
    "sample_id",
    "out_left",
    "out_right",
    "beta",
    "visibility_m",
    "airlight_r",
    "airlight_g",
    "airlight_b",
    "sky",
    "seed",
    "options",
    "right_disparity",
    "focal",
    "baseline",
    "sha256_left",
    "sha256_right",
    "sha256_inputs",
    "output_version",
];
/// One fogged sample, in the manifest's column order. Every field keeps the exact text it was
/// written with, so that comparing settings never depends on float formatting.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Row {
    /// The sample's id in its dataset; the manifest is sorted by it.
    pub sample_id: String,
    /// Path of the fogged left image relative to OUT, `/`-separated (the dataset's layout).
    pub out_left: String,
    /// Path of the fogged right image relative to OUT, `/`-separated.
    pub out_right: String,
    /// Attenuation β in 1/m (1/scene unit).
    pub beta: String,
    /// ln 20 / β in metres (or scene units), rounded to the millimetre; `inf` for β = 0.
    pub visibility_m: String,
    /// Red airlight, 0–1.
    pub airlight_r: String,
    /// Green airlight, 0–1.
    pub airlight_g: String,
    /// Blue airlight, 0–1.
    pub airlight_b: String,
    /// The sky policy's text form (`infinite`, `clamp:D`, `nearest`).
    pub sky: String,
    /// The plan's seed, which with the sample id decides the sample's draw (under a parameter
    /// list, only its noise salt).
    pub seed: String,
    /// [`FogOptions::describe`](crate::FogOptions::describe) of the run.
    pub options: String,
    /// `given` or `warped`: where the right view's depth came from.
    pub right_disparity: String,
    /// Focal length the fog used, in pixels: the sample's own, or the one the plan or the
    /// parameter list fixes.
    pub focal: String,
    /// Baseline the fog used, in metres (or the dataset's scene unit).
    pub baseline: String,
    /// SHA-256 (hex) of the encoded left image file as written.
    pub sha256_left: String,
    /// SHA-256 (hex) of the encoded right image file as written.
    pub sha256_right: String,
    /// Empty for a row written before the inputs' hash was recorded: read, but never up to date.
    #[serde(default)]
    pub sha256_inputs: String,
    /// Output version of the fog code that wrote the images (`fog@1`, `imagenet-c@1`; see
    /// [`crate::FOG_OUTPUT`]): a row of another version, or of none (written before versions
    /// were recorded), is never up to date, so an upgrade that changes the fog refogs.
    #[serde(default)]
    pub output_version: String,
}

impl Row {
    /// The airlight the sample was fogged with (R, G, B); None if a field does not parse.
    pub fn airlight(&self) -> Option<[f32; 3]> {
        let f = |s: &str| s.parse::<f32>().ok();
        Some([
            f(&self.airlight_r)?,
            f(&self.airlight_g)?,
            f(&self.airlight_b)?,
        ])
    }

    /// Everything but the hashes: what decides the outputs.
    pub fn settings(&self) -> [&str; 14] {
        [
            &self.sample_id,
            &self.out_left,
            &self.out_right,
            &self.beta,
            &self.visibility_m,
            &self.airlight_r,
            &self.airlight_g,
            &self.airlight_b,
            &self.sky,
            &self.seed,
            &self.options,
            &self.right_disparity,
            &self.focal,
            &self.baseline,
        ]
        .map(String::as_str)
    }

    fn hashes(&self) -> impl Iterator<Item = &str> {
        [&self.sha256_left, &self.sha256_right]
            .into_iter()
            .chain((!self.sha256_inputs.is_empty()).then_some(&self.sha256_inputs))
            .map(String::as_str)
    }

    /// The row as one journal line.
    pub fn journal_line(&self) -> String {
        csv::write_rows::<&str, _>(&[], [self])
    }
}

fn is_sha(s: &str) -> bool {
    s.len() == 64 && s.bytes().all(|b| b.is_ascii_hexdigit())
}

/// Reads the rows of a manifest (strict) or journal file (lenient: a record cut off by a kill is
/// skipped). A missing file has no rows. Fields may hold commas, quotes and newlines (sample
/// ids come from file names).
pub fn read_rows(path: &Path, strict: bool) -> Result<Vec<Row>> {
    let Ok(bytes) = std::fs::read(path) else {
        return Ok(vec![]);
    };
    let bad = |line: u64, why: &str| {
        FogError::InvalidParameter(format!(
            "{}:{line}: not a manifest row ({why})",
            path.display()
        ))
    };
    let mut rows = Vec::new();
    for rec in csv::read_rows::<Row>(&bytes, &HEADER) {
        let (line, row) = match rec {
            Ok(r) => r,
            Err((line, why)) if strict => return Err(bad(line, &why)),
            // A journal's torn tail: nothing after it is trustworthy.
            Err(_) => break,
        };
        if row.hashes().all(is_sha) {
            rows.push(row);
        } else if strict {
            return Err(bad(line, "a SHA-256 field is not 64 hex digits"));
        }
    }
    Ok(rows)
}

/// Every row recorded under `out`: the manifest, then the journals of runs (later wins).
pub fn read_all(out: &Path) -> Result<BTreeMap<String, Row>> {
    let mut map = BTreeMap::new();
    for r in read_rows(&out.join(MANIFEST), true)? {
        map.insert(r.sample_id.clone(), r);
    }
    for j in journals(out) {
        for r in read_rows(&j, false)? {
            map.insert(r.sample_id.clone(), r);
        }
    }
    Ok(map)
}

/// A new journal of this run under `out`, held (locked) while the run lasts. Its name is the
/// run's own (start time, process, shard), so runs writing `out` at once never share one, and
/// names sort by start (a later run's row wins in [`read_all`]).
pub(crate) fn open_journal(
    out: &Path,
    shard: Option<stereo_io::Shard>,
) -> Result<stereo_io::lock::HeldFile> {
    let started = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let shard = shard.map_or_else(String::new, |s| format!(".{}-of-{}", s.index(), s.count()));
    // Runs of one process (a library caller's threads) differ by their count.
    static RUNS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = RUNS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let name = format!(
        "{JOURNAL_PREFIX}.{started:020}.{}-{n}{shard}.csv",
        std::process::id()
    );
    Ok(stereo_io::lock::HeldFile::create(&out.join(name))?)
}

/// Removes the journals under `out` that no live run holds and whose rows `merged` (the
/// manifest just written) keeps; a journal with a row of a sample killed half-way (one view
/// written) stays, so that view is still known as fog a run wrote.
pub(crate) fn remove_ended_journals(out: &Path, merged: &BTreeMap<String, Row>) {
    for j in journals(out) {
        if stereo_io::lock::is_held(&j) {
            continue;
        }
        let Ok(rows) = read_rows(&j, false) else {
            continue;
        };
        let settled = rows.iter().all(|r| {
            merged.contains_key(&r.sample_id)
                || (!out.join(&r.out_left).exists() && !out.join(&r.out_right).exists())
        });
        if settled {
            let _ = std::fs::remove_file(&j);
        }
    }
}

/// The journal files under `out`, sorted by name.
fn journals(out: &Path) -> Vec<std::path::PathBuf> {
    let mut journals: Vec<_> = std::fs::read_dir(out)
        .map(|rd| {
            rd.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    p.file_name()
                        .is_some_and(|n| n.to_string_lossy().starts_with(JOURNAL_PREFIX))
                })
                .collect()
        })
        .unwrap_or_default();
    journals.sort();
    journals
}

/// Writes the manifest (sorted by id) atomically.
pub fn write_manifest(out: &Path, rows: &BTreeMap<String, Row>) -> Result<()> {
    let text = csv::write_rows(&HEADER, rows.values());
    stereo_io::atomic::write_bytes_atomic(&out.join(MANIFEST), text.as_bytes())?;
    Ok(())
}
