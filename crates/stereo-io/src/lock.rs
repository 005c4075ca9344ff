//! Advisory locks between processes that write one folder at once (a cluster's shards, a
//! requeued task beside its first attempt): the kernel's `flock`, so a lock dies with its
//! process and a killed run never leaves a folder locked. On NFS a folder's lock excludes
//! only the processes of one machine (NFS has no directory locks); a journal's lock, taken on
//! a regular file, is seen by every machine where the server runs a lock service.

use crate::error::{IoError, Result};
use std::fs::File;
use std::path::{Path, PathBuf};

/// An exclusive lock on a folder, held until dropped. The folder itself is locked (no lock
/// file is left behind); it must exist.
#[derive(Debug)]
pub struct FolderLock {
    _handle: File,
}

impl FolderLock {
    /// Waits until no other process holds `dir`'s lock, then takes it.
    pub fn acquire(dir: &Path) -> Result<FolderLock> {
        let fail = |source| IoError::Write {
            path: dir.to_path_buf(),
            source,
        };
        let handle = File::open(dir).map_err(fail)?;
        handle.lock().map_err(fail)?;
        Ok(FolderLock { _handle: handle })
    }
}

/// A file this process holds an exclusive lock on while it appends to it (a journal), so that
/// another process can tell a live writer's file from a dead one's.
#[derive(Debug)]
pub struct HeldFile {
    /// The open file, for appending.
    pub file: File,
    /// Where it is.
    pub path: PathBuf,
}

impl HeldFile {
    /// Creates (or opens, appending) `path` and locks it exclusively; waits for no one: a file
    /// another process holds is an error.
    pub fn create(path: &Path) -> Result<HeldFile> {
        let fail = |source| IoError::Write {
            path: path.to_path_buf(),
            source,
        };
        let file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(fail)?;
        file.try_lock().map_err(|e| fail(e.into()))?;
        Ok(HeldFile {
            file,
            path: path.to_path_buf(),
        })
    }
}

/// True when some live process may hold `path`'s lock (a [`HeldFile`]); false only for a file
/// that is gone or that this process could lock (its writer ended). In doubt (the file cannot
/// be opened for writing, the file system cannot lock: NFS without a lock service) it is held,
/// so a caller never removes a live writer's file.
pub fn is_held(path: &Path) -> bool {
    // Opened for writing: NFS emulates these locks as write locks, refused on a read-only file.
    let f = match std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(path)
    {
        Ok(f) => f,
        Err(e) => return e.kind() != std::io::ErrorKind::NotFound,
    };
    match f.try_lock() {
        Ok(()) => false,
        Err(_) => true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_held_file_is_held_until_dropped() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("journal");
        let h = HeldFile::create(&p).unwrap();
        assert!(is_held(&p));
        assert!(HeldFile::create(&p).is_err(), "a second holder is refused");
        drop(h);
        assert!(!is_held(&p));
        assert!(!is_held(&dir.path().join("absent")));
    }

    #[test]
    fn a_folder_lock_excludes_a_second_holder_until_dropped() {
        let dir = tempfile::tempdir().unwrap();
        let first = FolderLock::acquire(dir.path()).unwrap();
        let (tx, rx) = std::sync::mpsc::channel();
        let d = dir.path().to_path_buf();
        let t = std::thread::spawn(move || {
            let _second = FolderLock::acquire(&d).unwrap();
            tx.send(()).unwrap();
        });
        std::thread::sleep(std::time::Duration::from_millis(100));
        assert!(
            rx.try_recv().is_err(),
            "the second waits while the first holds it"
        );
        drop(first);
        rx.recv_timeout(std::time::Duration::from_secs(5)).unwrap();
        t.join().unwrap();
    }
}
