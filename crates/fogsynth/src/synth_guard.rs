//! The guard of `synth`'s output folder: a run replaces only files its manifest records, so an
//! OUT that is another dataset (or a copy of one) is refused before anything is written.

use crate::error::{FogError, Result};
use crate::manifest::{self, Row};
use crate::synth::{SynthJob, rel_string, transmission_path};
use std::path::PathBuf;
use stereo_io::Sample;

/// Refuses a run that would replace files it did not write: every image (and transmission) a
/// sample would be written to that exists already must be recorded by a row of OUT's manifest
/// or journals. Checked for all samples before the first write, so a refused run changes
/// nothing (the case of an OUT that is another dataset, or a copy of one).
pub(crate) fn ensure_ours(
    job: &SynthJob,
    samples: &[&Sample],
    existing: &std::collections::BTreeMap<String, Row>,
) -> Result<()> {
    let recorded: std::collections::HashSet<&str> = existing
        .values()
        .flat_map(|r| [r.out_left.as_str(), r.out_right.as_str()])
        .collect();
    for s in samples {
        let mut paths: Vec<(PathBuf, bool)> = [&s.left, &s.right]
            .iter()
            .map(|p| {
                let rel = rel_string(job.dataset.relative(p));
                let ours = recorded.contains(rel.as_str());
                (job.out.join(job.dataset.relative(p)), ours)
            })
            .collect();
        // A transmission is the run's own when its sample has a row.
        let has_row = existing.contains_key(&s.id);
        paths.extend([true, false].map(|l| (transmission_path(job.out, &s.id, l), has_row)));
        if let Some((p, _)) = paths.iter().find(|(p, ours)| !ours && p.exists()) {
            return Err(FogError::InvalidParameter(format!(
                "{}: already there and not recorded in {} of {}: not fog this command wrote \
                 (another dataset, or files put there by hand); choose another --out or pass \
                 --overwrite",
                p.display(),
                manifest::MANIFEST,
                job.out.display()
            )));
        }
    }
    Ok(())
}
