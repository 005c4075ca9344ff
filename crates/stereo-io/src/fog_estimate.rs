//! The files of a model's fog estimates for one sample, as `predict --aux DIR` writes them and
//! `eval --protocol fog` and the benchmark read them: the left view's transmission as
//! `DIR/<id>.pfm` and the airlight as `DIR/<id>.json` (`{"airlight": [r, g, b]}`).

use crate::atomic::write_bytes_atomic;
use crate::error::{IoError, Result};
use std::path::{Path, PathBuf};

/// `[transmission, airlight]` paths of sample `id` in `dir`.
pub fn paths(dir: &Path, id: &str) -> [PathBuf; 2] {
    [
        dir.join(format!("{id}.pfm")),
        dir.join(format!("{id}.json")),
    ]
}

/// The airlight file's text.
pub fn airlight_json(a: [f32; 3]) -> String {
    format!("{{\"airlight\": [{}, {}, {}]}}\n", a[0], a[1], a[2])
}

/// Writes an airlight file atomically; returns the bytes written.
pub fn write_airlight(path: &Path, a: [f32; 3]) -> Result<Vec<u8>> {
    let text = airlight_json(a);
    write_bytes_atomic(path, text.as_bytes())?;
    Ok(text.into_bytes())
}

/// Reads an airlight file: three finite values (a file of at most 4 KiB).
pub fn read_airlight(path: &Path) -> Result<[f32; 3]> {
    let bad = |reason: String| IoError::FogEstimate {
        path: path.to_path_buf(),
        reason,
    };
    let meta = std::fs::metadata(path).map_err(|e| IoError::open(path, e))?;
    if meta.len() > 4096 {
        return Err(bad(format!(
            "{} bytes; an airlight file is tiny",
            meta.len()
        )));
    }
    let text = crate::bounded::read_text_bounded(path, crate::bounded::CONFIG_CAP)
        .map_err(|e| IoError::open(path, e))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(format!("not JSON: {e}")))?;
    let a = v
        .get("airlight")
        .and_then(|a| a.as_array())
        .ok_or_else(|| bad("no \"airlight\" array".into()))?;
    let vals: Vec<f32> = a
        .iter()
        .filter_map(serde_json::Value::as_f64)
        .map(|x| x as f32)
        .filter(|x| x.is_finite())
        .collect();
    let rgb = match (a.len(), vals.as_slice()) {
        (3, [r, g, b]) => [*r, *g, *b],
        (1, [g]) => [*g; 3],
        _ => {
            return Err(bad(format!(
                "\"airlight\" must hold 1 or 3 finite numbers, not {}",
                serde_json::Value::Array(a.clone())
            )));
        }
    };
    // An airlight is a colour in [0, 1]; anything else would be scored as if it were one.
    if let Some(v) = rgb.iter().find(|v| !(0.0..=1.0).contains(*v)) {
        return Err(bad(format!("airlight {v} lies outside [0, 1]")));
    }
    Ok(rgb)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn airlight_files_round_trip_and_bad_ones_name_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let [_, p] = paths(dir.path(), "a/b");
        assert!(p.ends_with("a/b.json"));
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        write_airlight(&p, [0.25, 0.5, 1.0]).unwrap();
        assert_eq!(read_airlight(&p).unwrap(), [0.25, 0.5, 1.0]);
        std::fs::write(&p, "{\"airlight\": [0.5, \"x\", 1]}").unwrap();
        let e = read_airlight(&p).unwrap_err().to_string();
        assert!(e.contains("b.json") && e.contains("finite numbers"), "{e}");
        std::fs::write(&p, "{\"airlight\": [5, -1, 0.8]}").unwrap();
        let e = read_airlight(&p).unwrap_err().to_string();
        assert!(e.contains("b.json") && e.contains("outside [0, 1]"), "{e}");
        std::fs::write(&p, "{\"airlight\": [0.7]}").unwrap();
        assert_eq!(read_airlight(&p).unwrap(), [0.7; 3]);
    }
}
