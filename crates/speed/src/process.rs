//! Other processes an experiment runs: the reference scripts (numpy, OpenCV, PyTorch) and the
//! measuring process (a fresh fogbench in its hidden child mode, built by the caller), and
//! reading what they print (`key=value` words, a JSON line).

use crate::error::{BenchError, Result};
use std::path::Path;
use std::process::{Command, Output};

/// The last three lines a process printed on its standard error, joined with ` / `.
fn stderr_tail(out: &Output) -> String {
    let err = String::from_utf8_lossy(&out.stderr);
    let tail: Vec<&str> = err.lines().rev().take(3).collect();
    tail.into_iter().rev().collect::<Vec<_>>().join(" / ")
}

/// Runs `cmd` to its end, with its output captured.
pub fn output(cmd: &mut Command) -> Result<Output> {
    cmd.output().map_err(|source| BenchError::Spawn {
        program: cmd.get_program().to_string_lossy().into_owned(),
        source,
    })
}

/// Runs `cmd`, the reference script `script` under its interpreter, and returns what it printed
/// on its standard output; [`BenchError::ScriptFailed`] when it exits with an error.
pub fn run_script(mut cmd: Command, script: &Path) -> Result<String> {
    let out = output(&mut cmd)?;
    if !out.status.success() {
        return Err(BenchError::ScriptFailed {
            script: script.to_path_buf(),
            status: out.status,
            stderr: stderr_tail(&out),
        });
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Runs `cmd`, a measuring process, and reads its last JSON line as `T`;
/// [`BenchError::ChildFailed`] when it exits with an error.
pub fn run_child<T: serde::de::DeserializeOwned>(mut cmd: Command) -> Result<T> {
    let out = output(&mut cmd)?;
    if !out.status.success() {
        return Err(BenchError::ChildFailed {
            status: out.status,
            stderr: stderr_tail(&out),
        });
    }
    json_line(
        "the measuring process",
        &String::from_utf8_lossy(&out.stdout),
    )
}

/// The last line of `text` that starts a JSON object, as `T`. `what` printed it.
pub fn json_line<T: serde::de::DeserializeOwned>(what: &str, text: &str) -> Result<T> {
    let unparsed = |source: Option<serde_json::Error>| BenchError::Unparsed {
        what: what.to_string(),
        text: text.to_string(),
        source: source.map(Into::into),
    };
    let line = text
        .lines()
        .rev()
        .find(|l| l.trim_start().starts_with('{'))
        .ok_or_else(|| unparsed(None))?;
    serde_json::from_str(line).map_err(|e| unparsed(Some(e)))
}

/// The number in the word `KEY=VALUE` of `text` (`key` is `KEY=`). `what` printed it.
pub fn field(what: &str, text: &str, key: &str) -> Result<f64> {
    let unparsed = |source: Option<std::num::ParseFloatError>| BenchError::Unparsed {
        what: what.to_string(),
        text: text.to_string(),
        source: source.map(Into::into),
    };
    let v = text
        .split_whitespace()
        .find_map(|t| t.strip_prefix(key))
        .ok_or_else(|| unparsed(None))?;
    v.parse().map_err(|e| unparsed(Some(e)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::net_speed::NetTiming;

    fn sh(script: &str) -> Command {
        let mut c = Command::new("sh");
        c.args(["-c", script]);
        c
    }

    #[test]
    fn json_lines_are_found_after_other_output() {
        let t: NetTiming = run_child(sh("echo warning; echo '{\"median_s\":1.5,\"times_s\":[1.5],\"peak_rss_mb\":10,\"padded\":[384,1248]}'")).unwrap();
        assert_eq!((t.median_s, t.padded), (1.5, [384, 1248]));
        match run_child::<NetTiming>(sh("echo one >&2; echo two >&2; echo boom >&2; exit 2")) {
            Err(e @ BenchError::ChildFailed { .. }) => {
                let msg = e.to_string();
                assert!(msg.contains("one / two / boom"), "{msg}");
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            run_child::<NetTiming>(sh("echo no json")),
            Err(BenchError::Unparsed { source: None, .. })
        ));
        assert!(matches!(
            run_child::<NetTiming>(sh("echo '{\"median_s\":'")),
            Err(BenchError::Unparsed {
                source: Some(_),
                ..
            })
        ));
    }

    #[test]
    fn scripts_report_their_path_status_and_stderr() {
        let e = run_script(sh("echo bad >&2; exit 3"), Path::new("benches/x.py")).unwrap_err();
        match &e {
            BenchError::ScriptFailed {
                script,
                status,
                stderr,
            } => {
                assert_eq!(script, Path::new("benches/x.py"));
                assert_eq!(status.code(), Some(3));
                assert_eq!(stderr, "bad");
            }
            other => panic!("{other:?}"),
        }
        let e = run_script(Command::new("/nonexistent/python"), Path::new("x.py")).unwrap_err();
        assert!(matches!(e, BenchError::Spawn { .. }), "{e:?}");
    }

    #[test]
    fn fields_are_read_from_key_value_words() {
        assert_eq!(
            field("x", "median=0.5 total=1.25\n", "total=").unwrap(),
            1.25
        );
        assert!(matches!(
            field("x", "median=0.5", "total="),
            Err(BenchError::Unparsed { source: None, .. })
        ));
        assert!(matches!(
            field("x", "total=abc", "total="),
            Err(BenchError::Unparsed {
                source: Some(_),
                ..
            })
        ));
    }
}
