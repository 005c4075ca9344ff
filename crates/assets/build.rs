//! Lists the files to embed (the demo's samples, the shipped weights, the reference scripts) as
//! `include_bytes!` entries, so that editing any of them rebuilds the crate.

use std::path::{Path, PathBuf};

/// Folders embedded whole, relative to the repository.
const FOLDERS: [&str; 10] = [
    "datasets/samples",
    "weights/cfdnet-small-flyingshapes",
    "weights/cfdnet-small-realistic",
    "weights/ffa-tiny-flyingshapes",
    "weights/aod-net-flyingshapes",
    "weights/aod-net-realistic",
    "weights/sdnet-tiny-flyingshapes",
    "weights/ssmdnet-tiny-flyingshapes",
    "weights/foggystereo-tiny-flyingshapes",
    "benches",
];

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("a readable folder entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            walk(&p, out);
        } else {
            out.push(p);
        }
    }
}

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let repo = manifest.join("../..");
    let mut code = String::from("pub static FILES: &[(&str, &[u8])] = &[\n");
    for folder in FOLDERS {
        let dir = repo.join(folder);
        println!("cargo:rerun-if-changed={}", dir.display());
        let mut files = Vec::new();
        walk(&dir, &mut files);
        for f in files {
            let rel = f.strip_prefix(&repo).expect("under the repository");
            let rel = rel.to_str().expect("UTF-8 file names");
            let abs = f.canonicalize().expect("an existing file");
            code.push_str(&format!("    ({rel:?}, include_bytes!({:?})),\n", abs));
        }
    }
    code.push_str("];\n");
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets it")).join("embedded.rs");
    std::fs::write(out, code).expect("OUT_DIR is writable");
}
