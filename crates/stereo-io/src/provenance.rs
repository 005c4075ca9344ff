//! `provenance.csv`: what produced each file a resumable command wrote into a folder.
//!
//! Resuming by "the output exists" serves whatever happens to be there: another model's
//! predictions, maps made from images that have since changed, a file edited by hand. Each
//! command that skips finished work therefore records, per output file, who made it (the
//! command, the model and its parameters, the hashes of the files those name), the SHA-256 of
//! the inputs it was made from and the SHA-256 of the file itself. A file is only skipped when
//! all three still match; a file made by someone else is never overwritten without being asked.
//!
//! Rows are appended as each output is written (a kill loses at most the row being written,
//! and that file is redone), and the ledger is rewritten sorted when the command ends, so the
//! file does not depend on the order or number of threads.

use crate::error::{IoError, Result};
use crate::hash::{Sha256Hex, sha256_hex};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// File name of the ledger inside each output folder.
pub const LEDGER: &str = "provenance.csv";
const HEADER: [&str; 4] = ["file", "producer", "sha256_inputs", "sha256_file"];

/// One output's record.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Entry {
    pub producer: String,
    pub inputs: String,
    pub output: String,
}

/// What to do with an output path, given its record.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Status {
    /// No file there: make it.
    Missing,
    /// Made by this producer from these inputs, unchanged since: skip it.
    Fresh,
    /// Made by this producer, but from other inputs or changed since: make it again.
    Stale,
    /// Made by another producer (named), or with no record at all: not ours to replace.
    Foreign(String),
}

/// The ledger of one output folder.
pub struct Ledger {
    path: PathBuf,
    entries: Mutex<BTreeMap<String, Entry>>,
    /// Opened at the first [`Ledger::record`]: a run refused before it writes anything leaves
    /// no ledger (nor folder) behind.
    file: Mutex<Option<std::fs::File>>,
}

/// SHA-256 over the contents of `files` in order (each prefixed by its length, so that moving
/// bytes from one file to the next changes the hash), then `extra`.
pub fn hash_files(files: &[&Path], extra: &str) -> Result<String> {
    let mut h = Sha256Hex::new();
    for f in files {
        let bytes = crate::bounded::read_file(f).map_err(|e| IoError::open(*f, e))?;
        h.update((bytes.len() as u64).to_le_bytes());
        h.update(&bytes);
    }
    h.update(extra);
    Ok(h.finish())
}

/// The SHA-256 of a file, or `None` if it cannot be read.
pub fn file_sha256(path: &Path) -> Option<String> {
    std::fs::read(path).ok().map(|b| sha256_hex(&b))
}

fn read_entries(path: &Path) -> Result<BTreeMap<String, Entry>> {
    let mut map = BTreeMap::new();
    let Ok(bytes) = std::fs::read(path) else {
        return Ok(map);
    };
    for rec in crate::csv::records(&bytes) {
        // A record torn by a kill ends what can be trusted; the files after it are redone.
        let Ok((_, f)) = rec else { break };
        if f.len() != HEADER.len() || f[0] == HEADER[0] {
            continue;
        }
        let mut f = f.into_iter();
        let (Some(file), Some(producer), Some(inputs), Some(output)) =
            (f.next(), f.next(), f.next(), f.next())
        else {
            continue;
        };
        map.insert(
            file,
            Entry {
                producer,
                inputs,
                output,
            },
        );
    }
    Ok(map)
}

impl Ledger {
    /// Opens the ledger of folder `dir` (reading what it records); nothing is created until
    /// the first row is recorded.
    pub fn open(dir: &Path) -> Result<Ledger> {
        let path = dir.join(LEDGER);
        let entries = read_entries(&path)?;
        Ok(Ledger {
            path,
            entries: Mutex::new(entries),
            file: Mutex::new(None),
        })
    }

    /// The ledger's file, opened for appending (creating the folder and the header, closing a
    /// torn last line) on first use.
    fn append_file(&self, slot: &mut Option<std::fs::File>) -> Result<()> {
        if slot.is_some() {
            return Ok(());
        }
        let path = &self.path;
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| IoError::write(dir, e))?;
        }
        let needs_newline = std::fs::read(path)
            .ok()
            .is_some_and(|b| b.last().is_some_and(|&c| c != b'\n'));
        let mut file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(|e| IoError::write(path, e))?;
        let start = if needs_newline {
            "\n".to_string()
        } else if std::fs::metadata(path).is_ok_and(|m| m.len() == 0) {
            crate::csv::line(&HEADER)
        } else {
            String::new()
        };
        file.write_all(start.as_bytes())
            .map_err(|e| IoError::write(path, e))?;
        *slot = Some(file);
        Ok(())
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, BTreeMap<String, Entry>> {
        self.entries
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// What to do with output `file` (its name relative to the folder is `rel`) for `producer`
    /// working from inputs hashed as `inputs`.
    pub fn status(&self, rel: &str, file: &Path, producer: &str, inputs: &str) -> Status {
        if !file.exists() {
            return Status::Missing;
        }
        let entries = self.lock();
        let Some(e) = entries.get(rel) else {
            return Status::Foreign(format!("no record in {}", self.path.display()));
        };
        if e.producer != producer {
            return Status::Foreign(e.producer.clone());
        }
        if e.inputs == inputs && file_sha256(file).as_deref() == Some(e.output.as_str()) {
            Status::Fresh
        } else {
            Status::Stale
        }
    }

    /// The inputs hash recorded for `rel`, if the ledger has a row for it.
    pub fn recorded_inputs(&self, rel: &str) -> Option<String> {
        self.lock().get(rel).map(|e| e.inputs.clone())
    }

    /// Records that `rel` was just written by `producer` from `inputs`, with content `bytes`'s
    /// hash `output`.
    pub fn record(&self, rel: &str, producer: &str, inputs: &str, output: &str) -> Result<()> {
        let e = Entry {
            producer: producer.to_string(),
            inputs: inputs.to_string(),
            output: output.to_string(),
        };
        let line = crate::csv::line(&[rel, producer, inputs, output]);
        {
            let mut slot = self
                .file
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            self.append_file(&mut slot)?;
            let f = slot.as_mut().ok_or_else(|| {
                IoError::write(&self.path, std::io::Error::other("ledger not open"))
            })?;
            f.write_all(line.as_bytes())
                .and_then(|_| f.flush())
                .map_err(|err| IoError::write(&self.path, err))?;
        }
        self.lock().insert(rel.to_string(), e);
        Ok(())
    }

    /// Rewrites the ledger sorted by file, one row per file (the latest).
    pub fn finish(self) -> Result<()> {
        let entries = self.lock().clone();
        // Nothing recorded and no ledger there: nothing to write (and no folder to create).
        if entries.is_empty() && !self.path.exists() {
            return Ok(());
        }
        let mut text = crate::csv::line(&HEADER);
        for (file, e) in &entries {
            text.push_str(&crate::csv::line(&[
                file.as_str(),
                &e.producer,
                &e.inputs,
                &e.output,
            ]));
        }
        crate::atomic::write_bytes_atomic(&self.path, text.as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hash_files_is_the_length_prefixed_sha256() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a"), dir.path().join("b"));
        std::fs::write(&a, b"left bytes").unwrap();
        std::fs::write(&b, b"\x00\x01right").unwrap();
        // Python: sha256 over (len as u64 LE, bytes) per file, then the extra text.
        assert_eq!(
            hash_files(&[&a, &b], "calib").unwrap(),
            "fa0e373c131c885e463260525b979997f983cfff4006fbd14fa69ceaa27d13dc"
        );
    }

    #[test]
    fn status_follows_producer_inputs_and_content() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("a,\nb.pfm");
        let rel = "a,\nb.pfm";
        let l = Ledger::open(dir.path()).unwrap();
        assert!(
            !dir.path().join(LEDGER).exists(),
            "no ledger before a record"
        );
        assert_eq!(l.status(rel, &f, "sgm", "in1"), Status::Missing);
        std::fs::write(&f, b"map").unwrap();
        assert!(matches!(
            l.status(rel, &f, "sgm", "in1"),
            Status::Foreign(_)
        ));
        l.record(rel, "sgm", "in1", &sha256_hex(b"map")).unwrap();
        assert_eq!(l.status(rel, &f, "sgm", "in1"), Status::Fresh);
        assert_eq!(l.status(rel, &f, "sgm", "in2"), Status::Stale);
        assert_eq!(
            l.status(rel, &f, "bm", "in1"),
            Status::Foreign("sgm".into())
        );
        drop(l);
        // Reopened without finish (as after a kill): the appended row is still there.
        let l = Ledger::open(dir.path()).unwrap();
        assert_eq!(l.status(rel, &f, "sgm", "in1"), Status::Fresh);
        std::fs::write(&f, b"edited").unwrap();
        assert_eq!(l.status(rel, &f, "sgm", "in1"), Status::Stale);
        l.finish().unwrap();
        let text = std::fs::read_to_string(dir.path().join(LEDGER)).unwrap();
        assert!(text.starts_with("file,producer,"), "{text}");
        assert_eq!(read_entries(&dir.path().join(LEDGER)).unwrap().len(), 1);
    }

    #[test]
    fn torn_tail_is_ignored_and_closed() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join(LEDGER);
        std::fs::write(
            &p,
            "file,producer,sha256_inputs,sha256_file\nx.pfm,sgm,aa,bb\ny.pfm,sg",
        )
        .unwrap();
        let l = Ledger::open(dir.path()).unwrap();
        l.record("z.pfm", "sgm", "cc", "dd").unwrap();
        drop(l);
        let e = read_entries(&p).unwrap();
        assert_eq!(e.keys().collect::<Vec<_>>(), ["x.pfm", "z.pfm"]);
    }
}
