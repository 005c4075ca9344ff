//! Models computed elsewhere: a folder of predictions, or a command run once per pair.

use matcher::{MatchError, Matcher, StereoInput};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// How much of a command's standard error is kept for the error message.
const STDERR_KEEP: usize = 64 * 1024;

/// SIGKILL to every process of group `pgid` (the command's group leader is `sh`).
fn kill_group(pgid: i32) {
    // SAFETY: kill(2) with a negative pid signals a process group; no memory is involved.
    unsafe {
        libc::kill(-pgid, libc::SIGKILL);
    }
}
use std::time::{Duration, Instant};
use stereo_io::{DisparityMap, read_disparity, write_image};

fn model_err(model: &str, reason: impl Into<String>) -> MatchError {
    MatchError::Model {
        model: model.to_string(),
        reason: reason.into(),
    }
}

fn check_size(
    model: &str,
    d: &DisparityMap,
    input: &StereoInput,
    what: &Path,
) -> Result<(), MatchError> {
    if (d.width, d.height) != (input.left.width, input.left.height) {
        return Err(model_err(
            model,
            format!(
                "{} is {}x{} but the left image is {}x{}",
                what.display(),
                d.width,
                d.height,
                input.left.width,
                input.left.height
            ),
        ));
    }
    Ok(())
}

/// `preds:DIR`: predictions made by any program, found by sample id as `DIR/<id>.{pfm,png,npy,exr}`
/// (ids may contain `/`, i.e. sub-folders).
pub struct Predictions {
    /// The folder holding one file per sample id.
    pub dir: PathBuf,
}

impl Predictions {
    /// The prediction file of sample `id`, if one exists.
    pub fn find(&self, id: &str) -> Option<PathBuf> {
        ["pfm", "png", "npy", "exr"]
            .iter()
            .map(|e| self.dir.join(format!("{id}.{e}")))
            .find(|p| p.is_file())
    }
}

impl Matcher for Predictions {
    /// None: the output is made by code fogbench does not hold (its files are hashed instead).
    fn output_versions(&self) -> Vec<matcher::OutputVersion> {
        vec![]
    }

    fn name(&self) -> String {
        format!("preds:{}", self.dir.display())
    }

    fn cacheable(&self) -> bool {
        false
    }

    fn predict(&self, input: &StereoInput) -> Result<DisparityMap, MatchError> {
        let id = input
            .id
            .ok_or_else(|| model_err(&self.name(), "needs a sample id to find its prediction"))?;
        let path = self.find(id).ok_or_else(|| {
            model_err(
                &self.name(),
                format!(
                    "no prediction {id}.{{pfm,png,npy,exr}} in {}",
                    self.dir.display()
                ),
            )
        })?;
        let d = read_disparity(&path, None)?;
        check_size(&self.name(), &d, input, &path)?;
        Ok(d)
    }
}

/// `cmd:TEMPLATE`: runs `sh -c TEMPLATE` with `{left}`, `{right}` (PNG files of the pair) and
/// `{out}` (where the command must write the disparity, `.pfm` by default) substituted, under a
/// timeout; its output must be a readable map of the left image's size.
pub struct CommandModel {
    pub(crate) template: String,
    pub(crate) timeout: Duration,
    /// Extension of `{out}`: pfm, npy, png (KITTI) or exr.
    pub out_ext: String,
    /// What the command reads that its words do not name (`cmd[files=model.pt,lib.py]:…`):
    /// modules a script imports, its weights.
    pub declared: Vec<PathBuf>,
}

impl Matcher for CommandModel {
    /// None: the output is made by code fogbench does not hold (its files are hashed instead).
    fn output_versions(&self) -> Vec<matcher::OutputVersion> {
        vec![]
    }

    /// The template and, when not `.pfm`, the output's extension (the command may write a
    /// different map for another format).
    fn name(&self) -> String {
        match self.out_ext.as_str() {
            "pfm" => format!("cmd:{}", self.template),
            ext => format!("cmd[ext={ext}]:{}", self.template),
        }
    }

    /// The declared files, then the words of the command that are files (the script it runs).
    fn files(&self) -> Vec<PathBuf> {
        let mut f = self.declared.clone();
        f.extend(
            self.template
                .split([' ', '\'', '"', '=', ':'])
                .map(PathBuf::from)
                .filter(|p| !p.as_os_str().is_empty() && p.is_file()),
        );
        f
    }

    fn predict(&self, input: &StereoInput) -> Result<DisparityMap, MatchError> {
        input.check_sizes()?;
        let name = self.name();
        let dir = tempfile::tempdir()
            .map_err(|e| model_err(&name, format!("cannot make a temporary folder: {e}")))?;
        let (l, r) = (dir.path().join("left.png"), dir.path().join("right.png"));
        let out = dir.path().join(format!("disp.{}", self.out_ext));
        write_image(&l, input.left)?;
        write_image(&r, input.right)?;
        let quote = |p: &Path| format!("'{}'", p.display().to_string().replace('\'', "'\\''"));
        let cmd = self
            .template
            .replace("{left}", &quote(&l))
            .replace("{right}", &quote(&r))
            .replace("{out}", &quote(&out));
        // Its own process group, so that a timeout (or the end of the command) stops the
        // script and every child it started, not just the `sh` wrapper.
        let mut child = Command::new("sh")
            .arg("-c")
            .arg(&cmd)
            .process_group(0)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| model_err(&name, format!("cannot start sh: {e}")))?;
        let group = child.id() as i32;
        // Read stderr while it runs: a chatty command would otherwise fill the pipe and block.
        let reader = child.stderr.take().map(|mut s| {
            std::thread::spawn(move || {
                use std::io::Read;
                let mut tail: Vec<u8> = Vec::new();
                let mut buf = [0u8; 8192];
                while let Ok(n) = s.read(&mut buf) {
                    if n == 0 {
                        break;
                    }
                    tail.extend_from_slice(&buf[..n]);
                    if tail.len() > STDERR_KEEP {
                        tail.drain(..tail.len() - STDERR_KEEP);
                    }
                }
                String::from_utf8_lossy(&tail).into_owned()
            })
        });
        let start = Instant::now();
        let status = loop {
            match child.try_wait() {
                Ok(Some(s)) => break s,
                Ok(None) if start.elapsed() > self.timeout => {
                    kill_group(group);
                    let _ = child.wait();
                    return Err(model_err(
                        &name,
                        format!(
                            "timed out after {:.0} s{}",
                            self.timeout.as_secs_f64(),
                            id_note(input)
                        ),
                    ));
                }
                Ok(None) => std::thread::sleep(Duration::from_millis(10)),
                Err(e) => return Err(model_err(&name, format!("waiting for the command: {e}"))),
            }
        };
        // Whatever it left running in the background goes too.
        kill_group(group);
        let stderr = reader.and_then(|r| r.join().ok()).unwrap_or_default();
        let tail: String = stderr
            .lines()
            .rev()
            .take(10)
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
            .collect::<Vec<_>>()
            .join("\n");
        if !status.success() {
            return Err(model_err(
                &name,
                format!("exited with {status}{}; stderr:\n{tail}", id_note(input)),
            ));
        }
        let d = read_disparity(&out, None).map_err(|e| {
            model_err(
                &name,
                format!(
                    "did not write a readable disparity to {{out}}{}: {e}; stderr:\n{tail}",
                    id_note(input)
                ),
            )
        })?;
        check_size(&name, &d, input, &out)?;
        Ok(d)
    }
}

fn id_note(input: &StereoInput) -> String {
    input
        .id
        .map(|i| format!(" on sample {i}"))
        .unwrap_or_default()
}
