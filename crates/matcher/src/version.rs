//! Output versions: what each model family (and the fog code) declares about the bytes it
//! produces, so that caches key on the code as well as on parameters and inputs.
//!
//! Each family keeps one [`OutputVersion`] constant beside its code, holding the version and the
//! SHA-256 of its output on a fixed small input (the golden test in the `models` and `fogsynth`
//! crates recomputes it). A change that alters the bytes fails that test until the version is
//! bumped and the hash beside it updated, in the same edit.

/// One family's output version and the hash its golden test expects.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OutputVersion {
    /// Short family name used in cache keys and manifests (`sgm`, `cfdnet`, `fog`, …).
    pub family: &'static str,
    /// Bumped whenever the family's output bytes change under the same parameters and inputs.
    pub version: u32,
    /// SHA-256 (hex) of the golden test's output at this version.
    pub golden: &'static str,
    /// The source file declaring the constant, for the golden test's message.
    pub file: &'static str,
}

impl OutputVersion {
    /// `family@version`, as cache keys and manifests record it.
    pub fn tag(&self) -> String {
        format!("{}@{}", self.family, self.version)
    }

    /// Checks the golden test's output hash: `Err` with the message telling what to bump.
    pub fn check(&self, got: &str) -> Result<(), String> {
        if got == self.golden {
            return Ok(());
        }
        Err(format!(
            "{}'s output changed: bump its output version ({} → {}) in {} and set its golden \
             hash to {got} (was {})",
            self.family,
            self.version,
            self.version + 1,
            self.file,
            self.golden
        ))
    }
}

/// The tags of `versions` joined by spaces (`dcp@1 sgm@1`), the form cache keys hold.
pub fn output_tag(versions: &[OutputVersion]) -> String {
    versions
        .iter()
        .map(OutputVersion::tag)
        .collect::<Vec<_>>()
        .join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_changed_hash_names_the_family_and_the_file() {
        let v = OutputVersion {
            family: "sgm",
            version: 3,
            golden: "aa",
            file: "crates/x.rs",
        };
        assert!(v.check("aa").is_ok());
        let e = v.check("bb").unwrap_err();
        assert!(
            e.contains("sgm's output changed") && e.contains("3 → 4") && e.contains("crates/x.rs"),
            "{e}"
        );
        assert_eq!(output_tag(&[v, v]), "sgm@3 sgm@3");
    }
}
