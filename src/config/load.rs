//! Loading a configuration: YAML text → `--set` overrides → `Config` → validation,
//! with every failure turned into a one-line [`ConfigError`] that names the file
//! and line (or the `--set` argument), the key and what is allowed.
//!
//! Owns [`ConfigSource`] (the text a config came from, kept so that errors found
//! later by a stage can still point at the right line) and the order of the steps.
//! The error type and its wording are in `error`, the `--set` syntax in
//! `overrides`, the line-tracked YAML tree in `tree`.
//!
//! How it works: the file text is parsed twice by `serde-saphyr`, once into a
//! generic tree whose keys carry their line (`Node`) and once straight into
//! `Config`, so schema errors (unknown key, wrong type, bad enum tag) carry the
//! file's line. Overrides are applied to the tree, the tree is written back to
//! YAML and deserialized again; errors at that point are caused by an override
//! and are reported against it. Validation errors name a key path, which is looked
//! up in the overrides first and then in the file's tree. Keys written under an
//! old name (`renamed`: old files, configurations stored by earlier builds) are
//! moved on the tree first; such a file is read from the tree's text, its errors
//! told at the key's line in the file.

use super::error::{bare_message, plain_message, ConfigError, ErrorOrigin};
use super::overrides::{apply_overrides, Override};
use super::renamed;
use super::schema::Config;
use super::tree::{key_at, node_yaml, parse_tree, Node, Value};
use super::validate::{self, Violation};
use std::path::Path;

/// Reads, parses, overrides and validates the configuration file at `path`.
///
/// `overrides` are `KEY.PATH=VALUE` strings (the `--set` arguments); the value is
/// parsed as YAML (a scalar, or a flow collection such as `{kind: monosize,
/// radius_m: 0.01}` to replace a whole section).
pub fn load(path: &Path, overrides: &[String]) -> Result<Config, ConfigError> {
    load_with_source(path, overrides).map(|(config, _)| config)
}

/// Like [`load`], also returning the [`ConfigSource`] for errors found later.
pub fn load_with_source(path: &Path, overrides: &[String]) -> Result<(Config, ConfigSource), ConfigError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|err| ConfigError {
        origin: ErrorOrigin::File {
            source_name: name.clone(),
            line: None,
        },
        key: None,
        value: None,
        message: format!("cannot read configuration: {err}"),
    })?;
    super::validate::warn_if_empty(&name, &text);
    let source = ConfigSource::new(&name, &text, overrides);
    let config = source.load()?;
    Ok((config, source))
}

/// Parses, overrides and validates configuration text; `source_name` is used in
/// messages in place of a file path.
pub fn load_str(text: &str, source_name: &str, overrides: &[String]) -> Result<Config, ConfigError> {
    ConfigSource::new(source_name, text, overrides).load()
}

/// The fully resolved configuration as YAML (every key, defaults included). Stored
/// in checkpoints; [`load_str`] of it gives back the same `Config`, f64 values bit
/// for bit.
pub fn to_yaml(config: &Config) -> String {
    let body = serde_saphyr::to_string(config)
        // Only plain structs, enums, numbers and strings: serializing cannot fail.
        .unwrap_or_else(|err| format!("# serialization failed: {err}\n"));
    format!("# sparge-pipe resolved configuration\n{body}")
}

/// An error about `key_path` found after loading (e.g. by a stage), pointing at
/// the key's line in `text` when the key is written there. Pass the text the
/// configuration was loaded from (or [`to_yaml`] of it); the value shown is the
/// one written in `text`. Prefer [`ConfigSource::key_error`], which also knows
/// about `--set` overrides.
pub fn key_error(
    source_name: &str,
    text: Option<&str>,
    key_path: &str,
    message: impl Into<String>,
) -> ConfigError {
    let tree = text.and_then(lines_tree);
    let entry = tree.as_ref().and_then(|t| t.find(key_path));
    ConfigError {
        origin: ErrorOrigin::File {
            source_name: source_name.to_string(),
            line: entry.map(|e| e.key_line),
        },
        key: Some(key_path.to_string()),
        value: entry.and_then(|e| e.value.scalar_text()),
        message: message.into(),
    }
}

/// The tree of `text` for finding the line of a key by its current name: keys
/// written under an old name are moved to it, keeping their lines.
fn lines_tree(text: &str) -> Option<Node> {
    parse_tree(text).ok().map(Node::with_current_names)
}

/// Parses `text` into any schema type `T` (e.g. a study file), with the same
/// one-line errors naming `source_name`, the line and the key as a configuration's;
/// also returns the spanned tree, for the lines of values found wrong later.
pub(crate) fn parse_typed<T: serde::de::DeserializeOwned>(
    source_name: &str,
    text: &str,
) -> Result<(T, Node), ConfigError> {
    let source = ConfigSource::new(source_name, text, &[]);
    let tree = parse_tree(text).map_err(|e| source.file_error(&e, None))?;
    let text = if matches!(tree.value, Value::Null) {
        "{}"
    } else {
        text
    };
    let typed = serde_saphyr::from_str::<T>(text).map_err(|e| source.file_error(&e, Some(&tree)))?;
    Ok((typed, tree))
}

/// The text and overrides a configuration was built from.
#[derive(Clone, Debug)]
pub struct ConfigSource {
    /// File path or name used in messages.
    pub source_name: String,
    /// The file's text.
    pub text: String,
    /// The `--set` arguments, in order.
    pub overrides: Vec<String>,
}

impl ConfigSource {
    /// A source from its name, text and `--set` arguments.
    pub fn new(source_name: &str, text: &str, overrides: &[String]) -> Self {
        ConfigSource {
            source_name: source_name.to_string(),
            text: text.to_string(),
            overrides: overrides.to_vec(),
        }
    }

    /// Parses, overrides and validates.
    pub fn load(&self) -> Result<Config, ConfigError> {
        let mut tree = parse_tree(&self.text).map_err(|e| self.file_error(&e, None))?;
        let renamed = renamed::translate(&mut tree).map_err(|twice| twice.error(&self.source_name))?;
        let mut config = self.deserialize_file(&tree, renamed)?;
        if !self.overrides.is_empty() {
            let overrides = self
                .overrides
                .iter()
                .map(|a| Override::parse(a))
                .collect::<Result<Vec<_>, _>>()?;
            // Overrides apply to the resolved configuration, so that a key the file
            // leaves to its default (a whole section, even) can be set alone.
            let resolved = parse_tree(&to_yaml(&config)).map_err(|e| self.file_error(&e, None))?;
            config = apply_overrides(resolved, &overrides)?;
        }
        validate::check(&config).map_err(|v| self.violation_error(v))?;
        Ok(config)
    }

    /// An error about `key_path` found after loading (e.g. a fixed time step above
    /// the stable limit): names the `--set` argument that set the key if there is
    /// one, else the key's line in the file.
    pub fn key_error(&self, key_path: &str, message: impl Into<String>) -> ConfigError {
        let message = message.into();
        if let Some(arg) = self.override_for(key_path) {
            return ConfigError {
                origin: ErrorOrigin::Set { arg },
                key: Some(key_path.to_string()),
                value: None,
                message,
            };
        }
        key_error(&self.source_name, Some(&self.text), key_path, message)
    }

    fn override_for(&self, key: &str) -> Option<String> {
        self.overrides
            .iter()
            .rev()
            .filter_map(|a| Override::parse(a).ok())
            .find(|o| o.covers(key))
            .map(|o| o.arg)
    }

    /// The file's `Config`; `renamed`: keys under old names were moved in `tree`.
    fn deserialize_file(&self, tree: &Node, renamed: bool) -> Result<Config, ConfigError> {
        if renamed {
            return self.deserialize_translated(tree);
        }
        // An empty file means "all defaults".
        let text = if matches!(tree.value, Value::Null) {
            "{}"
        } else {
            self.text.as_str()
        };
        serde_saphyr::from_str::<Config>(text).map_err(|e| self.file_error(&e, Some(tree)))
    }

    /// The `Config` of a tree whose old key names were moved: its text is written
    /// out and read, and an error is told at its key's line in the file (the
    /// moved entries keep theirs). Files without old names are read as written,
    /// with the library's own positions.
    fn deserialize_translated(&self, tree: &Node) -> Result<Config, ConfigError> {
        let text = node_yaml(tree);
        serde_saphyr::from_str::<Config>(&text).map_err(|err| {
            let key = match (parse_tree(&text), err.location()) {
                (Ok(written), Some(loc)) => key_at(&written, loc.line(), loc.column(), &bare_message(&err)).0,
                _ => None,
            };
            ConfigError {
                origin: ErrorOrigin::File {
                    source_name: self.source_name.clone(),
                    line: key.as_deref().and_then(|k| tree.find(k)).map(|e| e.key_line),
                },
                key,
                value: None,
                message: plain_message(&err),
            }
        })
    }

    /// A parse or schema error of the file's text, at the line and key it names.
    pub(crate) fn file_error(&self, err: &serde_saphyr::Error, tree: Option<&Node>) -> ConfigError {
        let (key, line) = match (tree, err.location()) {
            (Some(tree), Some(loc)) => {
                let (key, line) = key_at(tree, loc.line(), loc.column(), &bare_message(err));
                (key, Some(line.unwrap_or(loc.line())))
            }
            (None, Some(loc)) => (None, Some(loc.line())),
            _ => (None, None),
        };
        ConfigError {
            origin: ErrorOrigin::File {
                source_name: self.source_name.clone(),
                line,
            },
            key,
            value: None,
            message: plain_message(err),
        }
    }

    fn violation_error(&self, v: Violation) -> ConfigError {
        let origin = match self.override_for(&v.key) {
            Some(arg) => ErrorOrigin::Set { arg },
            None => {
                let tree = lines_tree(&self.text);
                let line = tree.as_ref().and_then(|t| t.find(&v.key)).map(|e| e.key_line);
                ErrorOrigin::File {
                    source_name: self.source_name.clone(),
                    line,
                }
            }
        };
        ConfigError {
            origin,
            key: Some(v.key),
            value: Some(v.value),
            message: v.message,
        }
    }
}

#[cfg(test)]
#[allow(
    clippy::field_reassign_with_default,
    reason = "one field changed per case reads clearer than a struct literal per case"
)]
mod tests {
    use super::*;
    use crate::config::{PackAmount, SizeDistribution, StageName, TimeStepConfig};

    const BASE: &str = "\
soil:
  size:
    kind: monosize
    radius_m: 0.005
pack:
  amount:
    count: 2500
numerics:
  time_step:
    mode: auto
    safety: 0.2
";

    fn sets(args: &[&str]) -> Vec<String> {
        args.iter().map(|s| s.to_string()).collect()
    }

    fn load_err(text: &str, args: &[&str]) -> String {
        load_str(text, "t.yaml", &sets(args)).unwrap_err().to_string()
    }

    #[test]
    fn overrides_numbers_nested_keys_and_tags() {
        let c = load_str(
            BASE,
            "t.yaml",
            &sets(&[
                "soil.size.radius_m=0.01",
                "pack.amount.count=5000",
                "numerics.time_step.dt_s=1e-5",
                "numerics.time_step.mode=fixed",
            ]),
        )
        .unwrap();
        assert_eq!(c.soil.size, SizeDistribution::Monosize { radius_m: 0.01 });
        assert_eq!(c.pack.amount, PackAmount::Count(5000));
        assert_eq!(
            c.numerics.time_step,
            TimeStepConfig::Fixed {
                dt_s: 1e-5,
                unchecked: false
            }
        );
    }

    #[test]
    fn overrides_create_missing_sections_and_parse_yaml_scalars() {
        let c = load_str(
            "{}",
            "defaults",
            &sets(&[
                "water.surface_z_m=0.5",
                "output.dir=out/x y",
                "output.stages=[pack]",
                "seed=7",
            ]),
        )
        .unwrap();
        assert_eq!(c.water.surface_z_m, Some(0.5));
        assert_eq!(c.output.dir, "out/x y");
        assert_eq!(c.output.stages, vec![StageName::Pack]);
        assert_eq!(c.seed, 7);
        let c = load_str(
            "water:\n  surface_z_m: 0.5\n",
            "t",
            &sets(&["water.surface_z_m=null"]),
        )
        .unwrap();
        assert_eq!(c.water.surface_z_m, None);
    }

    #[test]
    fn a_whole_section_can_be_replaced_by_a_flow_mapping() {
        let c = load_str(
            BASE,
            "t",
            &sets(&["soil.size={kind: uniform, min_radius_m: 0.004, max_radius_m: 0.006}"]),
        )
        .unwrap();
        assert_eq!(
            c.soil.size,
            SizeDistribution::Uniform {
                min_radius_m: 0.004,
                max_radius_m: 0.006
            }
        );
    }

    #[test]
    fn a_string_that_looks_like_a_number_stays_a_string() {
        let c = load_str("{}", "t", &sets(&["output.dir='123'"])).unwrap();
        assert_eq!(c.output.dir, "123");
    }

    #[test]
    fn malformed_overrides_name_the_argument() {
        assert_eq!(
            load_err(BASE, &["soil.size.radius_m"]),
            "--set soil.size.radius_m: expected KEY.PATH=VALUE, e.g. soil.size.radius_m=0.01"
        );
        assert!(load_err(BASE, &["soil..radius_m=1"]).starts_with("--set soil..radius_m=1: bad key"));
        assert!(load_err(BASE, &["=1"]).starts_with("--set =1: bad key"));
        assert!(load_err(BASE, &["soil.size.radius_m=[1"]).starts_with("--set soil.size.radius_m=[1: value"));
        assert!(load_err(BASE, &["soil.size.radius_m.x=1"])
            .contains("`soil.size.radius_m` is a value, not a section"));
    }

    #[test]
    fn override_schema_errors_name_the_argument_and_the_key() {
        let e = load_err(BASE, &["seed=1", "soil.size.radius_mm=0.01"]);
        assert!(
            e.starts_with("--set soil.size.radius_mm=0.01: soil.size.radius_mm: unknown field"),
            "{e}"
        );
        let e = load_err(BASE, &["pack.amount.count=abc"]);
        assert!(
            e.starts_with("--set pack.amount.count=abc: pack.amount.count: expected a whole number"),
            "{e}"
        );
        let e = load_err(BASE, &["numerics.time_step.mode=fixed"]);
        assert!(
            e.starts_with("--set numerics.time_step.mode=fixed: numerics.time_step: missing field `dt_s`"),
            "{e}"
        );
    }

    #[test]
    fn override_validation_errors_name_the_argument() {
        let e = load_err(BASE, &["soil.size.radius_m=-0.001"]);
        assert_eq!(
            e,
            "--set soil.size.radius_m=-0.001: soil.size.radius_m = -0.001: must be > 0 (m)"
        );
    }

    #[test]
    fn file_validation_errors_name_the_line() {
        let text = BASE.replace("0.005", "-0.001");
        assert_eq!(
            load_err(&text, &[]),
            "t.yaml:4: soil.size.radius_m = -0.001: must be > 0 (m)"
        );
    }

    #[test]
    fn file_schema_errors_name_line_and_key() {
        let e = load_err(
            "soil:\n  size:\n    kind: monosize\n    radius_m: 0.01\n    extra: 1\n",
            &[],
        );
        assert!(
            e.starts_with("t.yaml:5: soil.size.extra: unknown field `extra`, expected"),
            "{e}"
        );
        let e = load_err("box:\n  x_m: wide\n", &[]);
        assert_eq!(e, "t.yaml:2: box.x_m: expected a number");
        let e = load_err("contacts:\n  soil_soil:\n    friction: 0.3\n", &[]);
        assert!(
            e.starts_with("t.yaml:2: contacts.soil_soil: missing field `effective_modulus_pa`"),
            "{e}"
        );
    }

    #[test]
    fn an_empty_file_means_defaults() {
        assert_eq!(load_str("", "t", &[]).unwrap(), Config::default());
        assert_eq!(load_str("# nothing\n", "t", &[]).unwrap(), Config::default());
    }

    #[test]
    fn key_error_finds_the_line_and_value() {
        let e = key_error("t.yaml", Some(BASE), "numerics.time_step.safety", "too large");
        assert_eq!(
            e.to_string(),
            "t.yaml:11: numerics.time_step.safety = 0.2: too large"
        );
        let e = key_error(
            "t.yaml",
            None,
            "numerics.time_step.dt_s",
            "above the stable limit 1e-5 s",
        );
        assert_eq!(
            e.to_string(),
            "t.yaml: numerics.time_step.dt_s: above the stable limit 1e-5 s"
        );
        let src = ConfigSource::new(
            "t.yaml",
            BASE,
            &sets(&["numerics.time_step={mode: fixed, dt_s: 1}"]),
        );
        assert_eq!(
            src.key_error("numerics.time_step.dt_s", "above the stable limit").to_string(),
            "--set numerics.time_step={mode: fixed, dt_s: 1}: numerics.time_step.dt_s: above the stable limit"
        );
    }

    #[test]
    fn tag_keys_are_keys_of_the_resolved_configuration() {
        let mut c = Config::default();
        // An optional section is written only when set.
        c.sparge.time_step = Some(TimeStepConfig::default());
        let tree = parse_tree(&to_yaml(&c)).unwrap();
        for key in crate::config::TAG_KEYS {
            assert!(tree.find(key).is_some(), "{key}");
        }
    }

    #[test]
    fn to_yaml_round_trips_bit_exact() {
        let mut c = Config::default();
        c.seed = u64::MAX;
        c.gravity_m_s2 = 0.1 + 0.2;
        c.soil.size = SizeDistribution::Uniform {
            min_radius_m: 1e-3 / 3.0,
            max_radius_m: 2.0f64.sqrt() * 1e-3,
        };
        c.water.surface_z_m = Some(0.8 - 1e-17);
        c.water.viscosity_pa_s = 1.3e-3;
        c.contacts.soil_soil.effective_modulus_pa = 5.0e7 + 0.5;
        c.contacts.bubble_wall.friction = 5e-324; // smallest subnormal
        c.numerics.time_step = TimeStepConfig::Fixed {
            dt_s: std::f64::consts::PI * 1e-6,
            unchecked: false,
        };
        c.pack.amount = PackAmount::Porosity(1.0 / 7.0);
        c.pack.region.z_max_m = Some(1.6);
        c.output.dir = "out/123".into();
        let back = load_str(&to_yaml(&c), "resolved", &[]).unwrap();
        assert_eq!(back, c);
        let bits = |c: &Config| {
            (
                c.gravity_m_s2.to_bits(),
                c.water.surface_z_m.map(f64::to_bits),
                c.contacts.bubble_wall.friction.to_bits(),
                c.soil.size.min_radius_m().to_bits(),
            )
        };
        assert_eq!(bits(&back), bits(&c));
        assert_eq!(
            load_str(&to_yaml(&Config::default()), "d", &[]).unwrap(),
            Config::default()
        );
    }
}
