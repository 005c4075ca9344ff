//! Which crate trains a config: its `network` key (`cfdnet` when absent, `aod-net`, `ffa-net`,
//! `sdnet`, `ssmdnet`, `foggystereo`).

use std::path::Path;

/// Any error a network's trainer reports, boxed so each crate keeps its own type.
pub type BoxError = Box<dyn std::error::Error + Send + Sync>;

/// The networks `fogbench train` knows.
pub const TRAINABLE: [&str; 6] = [
    "cfdnet",
    "aod-net",
    "ffa-net",
    "sdnet",
    "ssmdnet",
    "foggystereo",
];

/// A prepared run of the network `config` names; errors name the file.
pub fn trainer(
    config: &Path,
    out: &Path,
    sets: &[String],
) -> Result<Box<dyn train::Trainer>, BoxError> {
    let text = train::read_config(config, sets)?;
    Ok(match text.table.get("network").and_then(|v| v.as_str()) {
        None | Some("cfdnet") => Box::new(cfdnet::train::Trainer::new(config, out, sets)?),
        Some("aod-net" | "ffa-net") => Box::new(dehaze::train::Trainer::new(config, out, sets)?),
        Some("sdnet" | "ssmdnet" | "foggystereo") => {
            Box::new(joint::train::Trainer::new(config, out, sets)?)
        }
        Some(other) => {
            return Err(format!(
                "{}: network = {other:?} (known: {})",
                config.display(),
                TRAINABLE.join(", ")
            )
            .into());
        }
    })
}
