//! Helpers shared by the fuzz targets: every target writes its input to a file in a
//! per-process scratch folder on /dev/shm and calls the path-based public reader, as the
//! CLI does.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The per-process scratch folder (`/dev/shm/fogbench-fuzz-<pid>`, or the system temp dir
/// when /dev/shm does not exist). Created once.
pub fn scratch() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let base = if Path::new("/dev/shm").is_dir() {
            PathBuf::from("/dev/shm")
        } else {
            std::env::temp_dir()
        };
        let d = base.join(format!("fogbench-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&d).expect("create scratch dir");
        d
    })
}

/// Writes `data` to `<scratch>/<name>` and returns the path.
pub fn write_input(name: &str, data: &[u8]) -> PathBuf {
    let p = scratch().join(name);
    std::fs::write(&p, data).expect("write fuzz input");
    p
}
