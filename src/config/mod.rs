//! Configuration: the YAML schema (`schema`), loading with `--set` overrides and
//! strict validation. The engine never sees these types; stages turn them into a
//! `Scene`.

mod schema;

pub use schema::*;

/// Parses a configuration from YAML text (no overrides, no validation yet).
pub fn from_yaml_str(text: &str) -> anyhow::Result<Config> {
    Ok(serde_saphyr::from_str(text)?)
}
