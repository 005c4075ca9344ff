//! `fog_manifest.csv`: one row per fogged sample, recording everything needed to reproduce it,
//! the SHA-256 of its inputs (images, disparities, calibration) and of each output, sorted by
//! sample id so that shards, thread counts and resumed runs produce the same file.

use crate::error::{FogError, Result};
use std::collections::BTreeMap;
use std::path::Path;
use stereo_io::csv;

pub const MANIFEST: &str = "fog_manifest.csv";
/// Rows of a run in progress; merged into the manifest when the run ends.
pub const JOURNAL_PREFIX: &str = ".fog_journal";

pub const HEADER: [&str; 17] = [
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
];
/// Rows written before the inputs' hash was recorded: read, but never up to date.
const OLD_WIDTH: usize = 16;

#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    pub fields: Vec<String>,
}

impl Row {
    pub fn id(&self) -> &str {
        &self.fields[0]
    }
    pub fn out_left(&self) -> &str {
        &self.fields[1]
    }
    pub fn out_right(&self) -> &str {
        &self.fields[2]
    }
    /// The airlight the sample was fogged with (R, G, B); None if a field does not parse.
    pub fn airlight(&self) -> Option<[f32; 3]> {
        let f = |i: usize| self.fields.get(i)?.parse::<f32>().ok();
        Some([f(5)?, f(6)?, f(7)?])
    }
    /// Everything but the hashes: what decides the outputs.
    pub fn settings(&self) -> &[String] {
        &self.fields[..14]
    }
    pub fn sha_left(&self) -> &str {
        &self.fields[14]
    }
    pub fn sha_right(&self) -> &str {
        &self.fields[15]
    }
    /// The inputs' hash; empty for a row of an older manifest.
    pub fn sha_inputs(&self) -> &str {
        self.fields.get(16).map(String::as_str).unwrap_or("")
    }
}

fn is_sha(s: &str) -> bool {
    s.len() == 64 && s.bytes().all(|b| b.is_ascii_hexdigit())
}

pub use stereo_io::provenance::sha256_hex;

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
    for (i, rec) in csv::records(&bytes).enumerate() {
        let (line, fields) = match rec {
            Ok(r) => r,
            Err((line, why)) if strict => return Err(bad(line, &why)),
            // A journal's torn tail: nothing after it is trustworthy.
            Err(_) => break,
        };
        if i == 0 && fields.first().is_some_and(|f| f == "sample_id") {
            continue;
        }
        let problem = if fields.len() != HEADER.len() && fields.len() != OLD_WIDTH {
            Some(format!(
                "{} fields, expected {}",
                fields.len(),
                HEADER.len()
            ))
        } else if !fields[14..].iter().all(|f| is_sha(f)) {
            Some("a SHA-256 field is not 64 hex digits".to_string())
        } else {
            None
        };
        match problem {
            None => rows.push(Row { fields }),
            Some(why) if strict => return Err(bad(line, &why)),
            Some(_) => {}
        }
    }
    Ok(rows)
}

/// Every row recorded under `out`: the manifest, then the journals of runs (later wins).
pub fn read_all(out: &Path) -> Result<BTreeMap<String, Row>> {
    let mut map = BTreeMap::new();
    for r in read_rows(&out.join(MANIFEST), true)? {
        map.insert(r.id().to_string(), r);
    }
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
    for j in journals {
        for r in read_rows(&j, false)? {
            map.insert(r.id().to_string(), r);
        }
    }
    Ok(map)
}

/// Writes the manifest (sorted by id) atomically.
pub fn write_manifest(out: &Path, rows: &BTreeMap<String, Row>) -> Result<()> {
    let mut text = csv::line(&HEADER);
    for r in rows.values() {
        text.push_str(&csv::line(&r.fields));
    }
    stereo_io::atomic::write_bytes_atomic(&out.join(MANIFEST), text.as_bytes())?;
    Ok(())
}
