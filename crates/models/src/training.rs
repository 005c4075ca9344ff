//! Which crate trains a config: its `network` key (`cfdnet` when absent, `aod-net`, `ffa-net`,
//! `sdnet`, `ssmdnet`, `foggystereo`).

use crate::catalogue::Family;
use std::path::Path;

/// Any error a network's trainer reports, boxed so each crate keeps its own type.
pub type BoxError = Box<dyn std::error::Error + Send + Sync>;

/// A prepared run of the network `config` names; errors name the file.
pub fn trainer(
    config: &Path,
    out: &Path,
    sets: &[String],
) -> Result<Box<dyn train::Trainer>, BoxError> {
    let text = train::read_config(config, sets)?;
    let name = text.table.get("network").and_then(|v| v.as_str());
    let Some(family) = name.map_or(Some(Family::Cfdnet), Family::from_name) else {
        return Err(format!(
            "{}: network = {:?} (known: {})",
            config.display(),
            name.unwrap_or_default(),
            Family::ALL.map(Family::name).join(", ")
        )
        .into());
    };
    Ok(match family {
        Family::Cfdnet => Box::new(cfdnet::train::Trainer::new(config, out, sets)?),
        Family::AodNet | Family::FfaNet => {
            Box::new(dehaze::train::Trainer::new(config, out, sets)?)
        }
        Family::Sdnet | Family::Ssmdnet | Family::FoggyStereo => {
            Box::new(joint::train::Trainer::new(config, out, sets)?)
        }
    })
}
