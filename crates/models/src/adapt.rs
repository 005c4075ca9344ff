//! Which crate adapts a model (`fogbench adapt`): the spec's family and source weights, and
//! the pseudo-labels its config asks for, built by the registry from a model spec so that the
//! training loop names no model.

use crate::catalogue::{Family, Model};
use crate::training::BoxError;
use matcher::{Matcher, ModelSpec, StereoInput};
use std::path::Path;
use std::sync::Arc;

/// The recipe used when `fogbench adapt` is given no `--config`.
pub const DEFAULT_CONFIG: &str = include_str!("../../../benchmarks/adapt/default.toml");

/// A matcher's confident disparities (NaN where it is not) as pseudo-labels.
struct MatcherLabels(Box<dyn Matcher>, String);

impl train::adapt::PseudoLabeler for MatcherLabels {
    fn identity(&self) -> String {
        crate::identity(&self.1, Some(self.0.as_ref()))
    }
    fn label(
        &self,
        left: &stereo_io::Image,
        right: &stereo_io::Image,
    ) -> Result<stereo_io::DisparityMap, BoxError> {
        Ok(self.0.predict(&StereoInput::new(left, right))?)
    }
}

/// A prepared adaptation of the network `spec` names (`cfdnet`, `cfdnet:W`,
/// `raft-stereo:W.pth`, `sdnet`, `ssmdnet:W`, `foggystereo:W`) under `config` (read with
/// `sets`) into `out`. Errors name the model or the file.
pub fn adapter(
    spec: &str,
    config: &Path,
    out: &Path,
    sets: &[String],
) -> Result<Box<dyn train::Trainer>, BoxError> {
    let s = ModelSpec::parse(spec)?;
    let model = Model::from_name(&s.name)
        .ok_or_else(|| format!("{spec}: unknown model (fogbench models lists them)"))?;
    let Some(family) = model.trained_as() else {
        let networks: Vec<&str> = Model::ALL
            .into_iter()
            .filter(|m| m.trained_as().is_some())
            .map(Model::name)
            .collect();
        return Err(format!(
            "{spec}: adapt fine-tunes networks ({}); {} is not a network",
            networks.join(", "),
            model.name()
        )
        .into());
    };
    if !s.stages.is_empty() || !s.params.is_empty() {
        return Err(
            format!("{spec}: adapt takes the network and its weights only (NAME:W)").into(),
        );
    }
    let weights = crate::registry::weights(&s, &s.name, s.arg.as_deref())?;
    let text = train::read_config(config, sets)?;
    let adapt: train::adapt::AdaptConfig = match text.table.get("adapt") {
        Some(v) => v
            .clone()
            .try_into()
            .map_err(|e| format!("{}: [adapt]: {e}", config.display()))?,
        None => {
            return Err(format!(
                "{}: an adaptation config needs an [adapt] table",
                config.display()
            )
            .into());
        }
    };
    // The fog term needs depth too, which the pseudo-labels give.
    let labeler: Option<Arc<dyn train::adapt::PseudoLabeler>> =
        if adapt.pseudo > 0.0 || adapt.fog > 0.0 {
            let m = crate::build_str(&adapt.pseudo_model).map_err(|e| {
                format!(
                    "{}: adapt.pseudo_model: {}",
                    config.display(),
                    e.with_causes()
                )
            })?;
            Some(Arc::new(MatcherLabels(m, adapt.pseudo_model.clone())))
        } else {
            None
        };
    Ok(match family {
        Family::Cfdnet => Box::new(cfdnet::adapt::Adapter::new(
            config, out, sets, &weights, labeler,
        )?),
        Family::Sdnet | Family::Ssmdnet | Family::FoggyStereo => Box::new(
            joint::adapt::Adapter::new(family.name(), config, out, sets, &weights, labeler)?,
        ),
        Family::AodNet | Family::FfaNet => {
            return Err(format!("{spec}: a dehazer; adapt fine-tunes stereo networks").into());
        }
    })
}
