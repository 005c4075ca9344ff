//! Writes that never leave a partial file under the final name.
//!
//! Every writer in fogbench goes through [`write_atomic`]: the bytes go to a hidden temporary
//! file in the destination folder, which is then renamed over the final name. A run killed
//! half-way (even by SIGKILL) leaves at most a `.name.tmp…` file, never a truncated output. Files
//! are not fsync'ed one by one (that would dominate dataset runs); a power cut can lose the
//! latest outputs, which the resume logic then redoes.
//!
//! A process that dies between the two steps (SIGKILL, a file-size limit) leaves its temporary
//! file behind. The first write of a process into a folder therefore sweeps that folder of
//! temporary files whose writing process no longer exists. Temporary names carry a tag of the
//! writer's host and PID namespace, so on a shared file system (a cluster's shards) two machines
//! never share a name, and a sweep only judges the files of processes it can see.

use crate::error::{IoError, Result};
use std::collections::BTreeSet;
use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

static COUNTER: AtomicU64 = AtomicU64::new(0);
/// Folders this process has already swept of dead processes' temporary files.
static SWEPT: Mutex<BTreeSet<PathBuf>> = Mutex::new(BTreeSet::new());

/// 8 hex digits naming this host and PID namespace (where a process id means this process).
fn host_tag() -> &'static str {
    static TAG: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    TAG.get_or_init(|| {
        let host = fs::read_to_string("/proc/sys/kernel/hostname")
            .or_else(|_| fs::read_to_string("/etc/hostname"))
            .unwrap_or_default();
        let ns = fs::read_link("/proc/self/ns/pid")
            .map(|p| p.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mut h = crate::hash::sha256_hex(format!("{}\n{ns}", host.trim()));
        h.truncate(8);
        h
    })
}

/// The writer's process id of a temporary name `.NAME.tmpPID-N-TAG` written on this host (or
/// of an untagged `.NAME.tmpPID-N` of older versions), if it is one.
fn temp_owner(file_name: &str) -> Option<u32> {
    let rest = file_name.strip_prefix('.')?;
    let (_, tail) = rest.rsplit_once(".tmp")?;
    let (pid, rest) = tail.split_once('-')?;
    let (n, tag) = match rest.split_once('-') {
        Some((n, tag)) => (n, Some(tag)),
        None => (rest, None),
    };
    if n.is_empty() || !n.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    if tag.is_some_and(|t| t != host_tag()) {
        return None;
    }
    pid.parse().ok()
}

/// Removes the temporary files in `dir` left by processes that have ended (Linux: a process
/// is alive while `/proc/PID` exists; elsewhere nothing is removed).
pub fn sweep_stale_temps(dir: &Path) -> usize {
    if !Path::new("/proc/self").exists() {
        return 0;
    }
    let Ok(rd) = fs::read_dir(dir) else { return 0 };
    let me = std::process::id();
    let mut removed = 0;
    for e in rd.flatten() {
        let name = e.file_name();
        let Some(pid) = temp_owner(&name.to_string_lossy()) else {
            continue;
        };
        if pid != me
            && !Path::new(&format!("/proc/{pid}")).exists()
            && e.file_type().is_ok_and(|t| t.is_file())
            && fs::remove_file(e.path()).is_ok()
        {
            removed += 1;
        }
    }
    removed
}

/// Writers inside [`uninterrupted`] now, all threads together.
static WRITING: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
/// A termination signal (SIGTERM, SIGINT, SIGHUP) that arrived while a write was under way.
static PENDING: std::sync::atomic::AtomicI32 = std::sync::atomic::AtomicI32::new(0);

thread_local! {
    /// How deep this thread is in [`uninterrupted`] (a cache entry holds its files' writes).
    static DEPTH: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// Called by the binary's handler of a termination signal `sig` (only atomics: safe in a
/// signal handler): `true` when a write is under way, which then ends the process itself as
/// soon as it is complete (exit status 128 + `sig`); `false` when nothing is being written and
/// the caller should terminate now. So a signal never leaves a temporary file, nor half of a
/// set of files that must agree (a cache entry, a pair's views and their record).
pub fn defer_termination(sig: i32) -> bool {
    PENDING.store(sig, Ordering::SeqCst);
    WRITING.load(Ordering::SeqCst) > 0
}

fn terminate_now() -> ! {
    std::process::exit(128 + PENDING.load(Ordering::SeqCst))
}

/// Runs `f` (writes) so that a termination signal arriving meanwhile takes effect only after
/// it: the process then exits once no thread is inside. A thread that would start a write after
/// the signal waits for that exit instead. Nested calls on one thread hold the same section.
pub fn uninterrupted<R>(f: impl FnOnce() -> R) -> R {
    let depth = DEPTH.with(std::cell::Cell::get);
    if depth == 0 {
        loop {
            WRITING.fetch_add(1, Ordering::SeqCst);
            if PENDING.load(Ordering::SeqCst) == 0 {
                break;
            }
            // Terminating: write nothing new; the last writer to finish ends the process.
            if WRITING.fetch_sub(1, Ordering::SeqCst) == 1 {
                terminate_now();
            }
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
    } else {
        WRITING.fetch_add(1, Ordering::SeqCst);
    }
    DEPTH.with(|d| d.set(depth + 1));
    struct Leave(usize);
    impl Drop for Leave {
        fn drop(&mut self) {
            DEPTH.with(|d| d.set(self.0));
            if WRITING.fetch_sub(1, Ordering::SeqCst) == 1 && PENDING.load(Ordering::SeqCst) != 0 {
                terminate_now();
            }
        }
    }
    let _leave = Leave(depth);
    f()
}

fn sweep_once(dir: &Path) {
    let key = dir.to_path_buf();
    let first = SWEPT.lock().is_ok_and(|mut s| s.insert(key));
    if first {
        sweep_stale_temps(dir);
    }
}

/// The longest file name most file systems take (Linux's NAME_MAX, in bytes).
const NAME_MAX: usize = 255;

fn temp_name(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let suffix = format!(".tmp{}-{n}-{}", std::process::id(), host_tag());
    // A final name of up to NAME_MAX bytes must still have a temporary name: the name part is
    // cut (at a character boundary) so that `.`, name and suffix fit; the suffix alone keeps
    // temporaries apart.
    let room = NAME_MAX - 1 - suffix.len();
    let mut cut = name.len().min(room);
    while !name.is_char_boundary(cut) {
        cut -= 1;
    }
    path.with_file_name(format!(".{}{suffix}", &name[..cut]))
}

/// Writes `path` through `fill`, atomically: the destination folder is created if needed.
pub fn write_atomic<F>(path: &Path, fill: F) -> Result<()>
where
    F: FnOnce(&mut dyn Write) -> std::io::Result<()>,
{
    let parent = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    fs::create_dir_all(parent).map_err(|e| IoError::write(parent, e))?;
    sweep_once(parent);
    uninterrupted(|| write_through_temp(path, fill))
}

fn write_through_temp<F>(path: &Path, fill: F) -> Result<()>
where
    F: FnOnce(&mut dyn Write) -> std::io::Result<()>,
{
    let tmp = temp_name(path);
    let result = (|| -> std::io::Result<()> {
        let file = fs::File::create(&tmp)?;
        let mut w = BufWriter::new(file);
        fill(&mut w)?;
        w.into_inner()
            .map_err(std::io::IntoInnerError::into_error)?;
        fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(IoError::write(path, e));
    }
    Ok(())
}

/// Writes several files that must agree (a manifest and its summary, a pair's two views) so
/// that either all of them are replaced or none is: every file goes to a temporary name first,
/// and only when all are complete are they renamed over their final names. A failed write
/// leaves the old set as it was.
pub fn write_set_atomic(files: &[(&Path, &[u8])]) -> Result<()> {
    uninterrupted(|| write_set_through_temps(files))
}

fn write_set_through_temps(files: &[(&Path, &[u8])]) -> Result<()> {
    let mut temps: Vec<PathBuf> = Vec::with_capacity(files.len());
    let cleanup = |temps: &[PathBuf]| {
        for t in temps {
            let _ = fs::remove_file(t);
        }
    };
    for (path, bytes) in files {
        let parent = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        if let Err(e) = fs::create_dir_all(parent) {
            cleanup(&temps);
            return Err(IoError::write(parent, e));
        }
        sweep_once(parent);
        let tmp = temp_name(path);
        temps.push(tmp.clone());
        if let Err(e) = fs::write(&tmp, bytes) {
            cleanup(&temps);
            return Err(IoError::write(*path, e));
        }
    }
    for (i, ((path, _), tmp)) in files.iter().zip(&temps).enumerate() {
        if let Err(e) = fs::rename(tmp, path) {
            // Renames within a folder whose temporaries were just created fail only in
            // extraordinary cases; what is not renamed yet is removed.
            cleanup(&temps[i..]);
            return Err(IoError::write(*path, e));
        }
    }
    Ok(())
}

/// Checks that `dir`, given as `flag`, may receive a command's outputs: it does not exist yet,
/// is an empty folder, or holds one of `markers` (the record that command keeps there: its
/// manifest, its ledger). Anything else (a file, another dataset, another tool's folder) is
/// refused unless `overwrite`, so that a command never writes into what is not its own.
pub fn ensure_output_folder(
    dir: &Path,
    flag: &str,
    markers: &[&str],
    overwrite: bool,
) -> Result<()> {
    let meta = match fs::metadata(dir) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(IoError::open(dir, e)),
    };
    if !meta.is_dir() {
        return Err(IoError::Invalid {
            path: dir.to_path_buf(),
            reason: format!("{flag} must be a folder; this exists and is not one"),
        });
    }
    let mut entries = fs::read_dir(dir).map_err(|e| IoError::open(dir, e))?;
    let empty = entries.next().is_none();
    if empty || overwrite || markers.iter().any(|m| dir.join(m).is_file()) {
        return Ok(());
    }
    Err(IoError::Invalid {
        path: dir.to_path_buf(),
        reason: format!(
            "{flag}: holds files this command did not write (no {}); choose another {flag} \
             or pass --overwrite",
            markers.join(" or ")
        ),
    })
}

/// Checks, before a long run, that its results can be written into `dir` (given as `flag`):
/// a folder, or a path one can be created at, in which a file can be created. The probe file
/// is removed again; a folder this creates is left (the run writes into it).
pub fn ensure_writable_folder(dir: &Path, flag: &str) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        return Err(IoError::Invalid {
            path: dir.to_path_buf(),
            reason: format!("{flag} must be a folder; this exists and is not one"),
        });
    }
    let fail = |e: std::io::Error| IoError::Invalid {
        path: dir.to_path_buf(),
        reason: format!("{flag}: cannot write into this folder: {e}"),
    };
    fs::create_dir_all(dir).map_err(fail)?;
    uninterrupted(|| {
        let probe = temp_name(&dir.join("write-probe"));
        fs::write(&probe, b"").map_err(fail)?;
        let _ = fs::remove_file(&probe);
        Ok(())
    })
}

/// Writes a byte buffer atomically.
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic(path, |w| w.write_all(bytes))
}

/// Fails if `out` names the same file as any of `inputs` (after resolving links), so that a
/// command can never overwrite the data it reads.
pub fn ensure_not_input(out: &Path, inputs: &[&Path]) -> Result<()> {
    let out_c = canonical_or_self(out);
    for input in inputs {
        if canonical_or_self(input) == out_c {
            return Err(IoError::WouldOverwriteInput {
                path: out.to_path_buf(),
            });
        }
    }
    Ok(())
}

/// The canonical form of a path whose file may not exist yet (its parent is resolved instead).
pub fn canonical_or_self(p: &Path) -> PathBuf {
    if let Ok(c) = p.canonicalize() {
        return c;
    }
    match (p.parent(), p.file_name()) {
        (Some(parent), Some(name)) if !parent.as_os_str().is_empty() => {
            canonical_or_self(parent).join(name)
        }
        _ => std::env::current_dir().map_or_else(|_| p.to_path_buf(), |d| d.join(p)),
    }
}

/// True when `inner` is `outer` or lies inside it.
pub fn is_within(inner: &Path, outer: &Path) -> bool {
    canonical_or_self(inner).starts_with(canonical_or_self(outer))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_fill_leaves_nothing_under_the_final_name() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.bin");
        let err = write_atomic(&p, |w| {
            w.write_all(b"partial")?;
            Err(std::io::Error::other("interrupted"))
        });
        assert!(err.is_err());
        assert!(!p.exists());
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn dead_writers_temporaries_are_swept_on_first_write() {
        assert_eq!(temp_owner(".a.png.tmp123-4"), Some(123));
        assert_eq!(temp_owner("a.png.tmp123-4"), None);
        assert_eq!(temp_owner(".a.png.tmp123-"), None);
        assert_eq!(temp_owner(".notes.tmp"), None);
        let ours = format!(".a.png.tmp123-4-{}", host_tag());
        assert_eq!(temp_owner(&ours), Some(123));
        // Another machine's (or container's) temporary is never judged by our process table.
        assert_eq!(temp_owner(".a.png.tmp123-4-0badf00d"), None);
        let dir = tempfile::tempdir().unwrap();
        // PID 0 is never a process that could still be writing (no /proc/0 on Linux).
        let dead = dir.path().join(".x.pfm.tmp0-7");
        let live = dir
            .path()
            .join(format!(".y.pfm.tmp{}-999", std::process::id()));
        let other = dir.path().join(".keep.tmp");
        for p in [&dead, &live, &other] {
            fs::write(p, b"partial").unwrap();
        }
        write_bytes_atomic(&dir.path().join("z.bin"), b"ok").unwrap();
        if Path::new("/proc/self").exists() {
            assert!(!dead.exists(), "a dead writer's temporary is removed");
        }
        assert!(live.exists() && other.exists(), "others are left alone");
    }

    #[test]
    fn long_names_get_temporary_names_within_name_max() {
        let dir = tempfile::tempdir().unwrap();
        for len in [200, 244, 251] {
            let name = format!("{}.pfm", "é".repeat(len / 2));
            let p = dir.path().join(&name);
            assert!(name.len() <= NAME_MAX);
            let t = temp_name(&p);
            let tn = t.file_name().unwrap().to_string_lossy().into_owned();
            assert!(tn.len() <= NAME_MAX, "{} bytes", tn.len());
            assert_eq!(temp_owner(&tn), Some(std::process::id()));
            write_bytes_atomic(&p, b"ok").unwrap();
            assert_eq!(fs::read(&p).unwrap(), b"ok");
        }
    }

    #[test]
    fn a_set_is_replaced_whole_or_not_at_all() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a.csv"), dir.path().join("sub/b.json"));
        write_set_atomic(&[(&a, b"1"), (&b, b"1")]).unwrap();
        // The second file cannot be written (its folder is a file): the first stays old.
        let blocked = dir.path().join("blocked");
        fs::write(&blocked, b"").unwrap();
        let c = blocked.join("c.json");
        assert!(write_set_atomic(&[(&a, b"2"), (&c, b"2")]).is_err());
        assert_eq!(fs::read(&a).unwrap(), b"1");
        assert_eq!(
            fs::read_dir(dir.path()).unwrap().count(),
            3,
            "no temporary left"
        );
    }

    #[test]
    fn output_folders_must_be_ours() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        assert!(ensure_output_folder(&d.join("new"), "--out", &["m.csv"], false).is_ok());
        assert!(
            ensure_output_folder(d, "--out", &["m.csv"], false).is_ok(),
            "empty"
        );
        fs::write(d.join("x.png"), b"").unwrap();
        let e = ensure_output_folder(d, "--out", &["m.csv"], false).unwrap_err();
        assert!(e.to_string().contains("--overwrite"), "{e}");
        assert!(ensure_output_folder(d, "--out", &["m.csv"], true).is_ok());
        fs::write(d.join("m.csv"), b"").unwrap();
        assert!(ensure_output_folder(d, "--out", &["m.csv"], false).is_ok());
        let e = ensure_output_folder(&d.join("x.png"), "--out", &[], false).unwrap_err();
        assert!(e.to_string().contains("not one"), "{e}");
    }

    #[test]
    fn overwrite_of_an_input_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("in.png");
        fs::write(&p, b"x").unwrap();
        let alias = dir.path().join(".").join("in.png");
        assert!(ensure_not_input(&alias, &[&p]).is_err());
        assert!(ensure_not_input(&dir.path().join("out.png"), &[&p]).is_ok());
        assert!(is_within(&dir.path().join("x/y"), dir.path()));
        assert!(!is_within(dir.path(), &dir.path().join("x")));
    }
}
