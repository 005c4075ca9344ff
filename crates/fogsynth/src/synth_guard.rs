//! The guard of `synth`'s output folder: a run replaces only files its manifest records, so an
//! OUT that is another dataset (or a copy of one) is refused before anything is written.

use crate::error::{FogError, Result};
use crate::manifest::{self, Row};
use crate::synth::{SynthJob, rel_string, transmission_path};
use std::path::PathBuf;
use stereo_io::Sample;

/// A file a sample would be written to that exists already: its path, and how a record makes
/// it this command's (an image by its relative path, a transmission by its sample's row).
pub(crate) struct Present {
    path: PathBuf,
    ours_if: Owner,
}

enum Owner {
    Image(String),
    Sample(String),
}

/// The files the samples would be written to that exist now. Listed before the records are
/// read: a file another run renames meanwhile had its intent row written first, so the
/// records read after this listing record it.
pub(crate) fn present(job: &SynthJob, samples: &[&Sample]) -> Vec<Present> {
    let mut out = Vec::new();
    for s in samples {
        for p in [&s.left, &s.right] {
            let path = job.out.join(job.dataset.relative(p));
            if path.exists() {
                out.push(Present {
                    path,
                    ours_if: Owner::Image(rel_string(job.dataset.relative(p))),
                });
            }
        }
        for l in [true, false] {
            let path = transmission_path(job.out, &s.id, l);
            if path.exists() {
                out.push(Present {
                    path,
                    ours_if: Owner::Sample(s.id.clone()),
                });
            }
        }
    }
    out
}

/// Refuses a run that would replace files it did not write: every file of `present` must be
/// recorded by a row of OUT's manifest or journals (`existing`, read after the listing).
/// Checked for all samples before the first write, so a refused run changes nothing (the case
/// of an OUT that is another dataset, or a copy of one).
pub(crate) fn ensure_ours(
    job: &SynthJob,
    present: &[Present],
    existing: &std::collections::BTreeMap<String, Row>,
) -> Result<()> {
    let recorded: std::collections::HashSet<&str> = existing
        .values()
        .flat_map(|r| [r.out_left.as_str(), r.out_right.as_str()])
        .collect();
    let ours = |p: &Present| match &p.ours_if {
        Owner::Image(rel) => recorded.contains(rel.as_str()),
        Owner::Sample(id) => existing.contains_key(id),
    };
    if let Some(p) = present.iter().find(|p| !ours(p)) {
        return Err(FogError::InvalidParameter(format!(
            "{}: already there and not recorded in {} of {}: not fog this command wrote \
             (another dataset, or files put there by hand); choose another --out or pass \
             --overwrite",
            p.path.display(),
            manifest::MANIFEST,
            job.out.display()
        )));
    }
    Ok(())
}
