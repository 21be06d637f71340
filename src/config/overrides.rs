//! `--set KEY.PATH=VALUE` overrides: parsing an argument ([`Override`]), and
//! applying overrides to the resolved configuration's tree, with errors that name
//! the argument behind them.
//!
//! A key given by its old name (`renamed`) is set at its new place.
//!
//! To add an override rule (e.g. the tag key of a new internally tagged enum in
//! `schema.rs`), extend [`TAG_KEYS`].

use super::error::{bare_message, plain_message, ConfigError, ErrorOrigin};
use super::renamed;
use super::schema::Config;
use super::tree::{key_at, parse_tree, Entry, Node};

/// Keys that select the variant of an internally tagged enum in `schema.rs`
/// (`#[serde(tag = ...)]`), as dotted paths. A `--set` that changes one of them
/// clears the other keys of its section, since they belonged to the old variant.
/// (Paths, not names: `nozzle.mode` is a plain key beside the nozzle's others.)
pub const TAG_KEYS: &[&str] = &[
    "soil.size.kind",
    "bubble.size.kind",
    "numerics.time_step.mode",
    "sparge.time_step.mode",
];

/// Whether the `--set` argument `arg` writes the dotted key `key` or a section
/// holding it, its key given by its current name or an old one (false when `arg`
/// does not parse: loading it reports that).
pub fn set_writes(arg: &str, key: &str) -> bool {
    Override::parse(arg).is_ok_and(|o| o.covers(key))
}

/// One parsed `--set` argument.
pub(super) struct Override {
    pub(super) arg: String,
    path: Vec<String>,
    value: Node,
}

impl Override {
    pub(super) fn parse(arg: &str) -> Result<Override, ConfigError> {
        let err = |message: String| ConfigError {
            origin: ErrorOrigin::Set { arg: arg.to_string() },
            key: None,
            value: None,
            message,
        };
        let Some((key, value)) = arg.split_once('=') else {
            return Err(err("expected KEY.PATH=VALUE, e.g. soil.size.radius_m=0.01".into()));
        };
        let key = key.trim();
        let path: Vec<String> = key.split('.').map(str::to_string).collect();
        let valid = |s: &String| !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !path.iter().all(valid) {
            return Err(err(format!(
                "bad key `{key}`: expected dot-separated names of letters, digits and `_`, \
                 e.g. soil.size.radius_m"
            )));
        }
        let path = renamed::current_name(&path).unwrap_or(path);
        let value = parse_tree(value).map_err(|e| {
            err(format!(
                "value `{value}` is not a YAML value: {}",
                bare_message(&e)
            ))
        })?;
        Ok(Override {
            arg: arg.to_string(),
            path,
            value,
        })
    }

    /// True when the override wrote `key` or a section holding it.
    pub(super) fn covers(&self, key: &str) -> bool {
        let key: Vec<&str> = key.split('.').collect();
        key.len() >= self.path.len() && self.path.iter().zip(&key).all(|(a, b)| a == b)
    }

    /// True when the override wrote `key`, a section holding it, or a key inside it.
    fn touches(&self, key: &str) -> bool {
        // `output.stages[1]` is inside `output.stages`.
        let key: Vec<&str> = key.split('.').map(|s| s.split('[').next().unwrap_or(s)).collect();
        self.path.iter().zip(&key).all(|(a, b)| a == b)
    }

    fn is_tag(&self) -> bool {
        TAG_KEYS.contains(&self.path.join(".").as_str())
    }
}

/// Applies the overrides to the file's tree and deserializes the result.
pub(super) fn apply_overrides(mut tree: Node, overrides: &[Override]) -> Result<Config, ConfigError> {
    // Variant switches first, so that `--set x.dt_s=1e-5 --set x.mode=fixed` works in
    // either order.
    let tags = overrides.iter().filter(|o| o.is_tag());
    let others = overrides.iter().filter(|o| !o.is_tag());
    for o in tags.chain(others) {
        set_path(&mut tree, &o.path, o.value.clone(), o.is_tag()).map_err(|message| ConfigError {
            origin: ErrorOrigin::Set { arg: o.arg.clone() },
            key: None,
            value: None,
            message,
        })?;
    }
    let text = serde_saphyr::to_string(&tree).map_err(|e| ConfigError {
        origin: ErrorOrigin::Set {
            arg: overrides
                .iter()
                .map(|o| o.arg.as_str())
                .collect::<Vec<_>>()
                .join(" --set "),
        },
        key: None,
        value: None,
        message: format!("cannot write the overridden configuration: {e}"),
    })?;
    serde_saphyr::from_str::<Config>(&text).map_err(|err| {
        // Find the key at the error in the regenerated text, and the override behind it.
        let regenerated = parse_tree(&text).ok();
        let key = match (regenerated.as_ref(), err.location()) {
            (Some(t), Some(loc)) => key_at(t, loc.line(), loc.column(), &bare_message(&err)).0,
            _ => None,
        };
        let culprit = key
            .as_deref()
            .and_then(|k| overrides.iter().rev().find(|o| o.touches(k)))
            .map(|o| o.arg.clone());
        let arg = culprit.unwrap_or_else(|| {
            overrides
                .iter()
                .map(|o| o.arg.as_str())
                .collect::<Vec<_>>()
                .join(" --set ")
        });
        let mut message = plain_message(&err);
        // An old key name inside a section's value (`--set 'sparge={nozzle_mode: …}'`).
        let renamed_to = key.as_deref().and_then(renamed::new_name_of);
        if let Some(new) = renamed_to {
            message.push_str(&format!(" (the key is now {new})"));
        }
        // Keys of another variant, or a second variant key: the override meant to
        // switch variants, which takes the whole section.
        let section = match (&key, message.starts_with("missing field")) {
            (Some(k), true) => Some(k.clone()),
            (Some(k), false) => k.rsplit_once('.').map(|(s, _)| s.to_string()),
            (None, _) => None,
        };
        let switching = renamed_to.is_none()
            && (message.starts_with("unknown field")
                || message.starts_with("missing field")
                || message.contains("variant key"));
        if let (Some(section), true) = (section, switching) {
            message.push_str(&format!(
                " (to switch {section} to another variant, set it whole: --set '{section}={{...}}')"
            ));
        }
        ConfigError {
            origin: ErrorOrigin::Set { arg },
            key,
            value: None,
            message,
        }
    })
}

/// Sets `path` in `tree` to `value`, creating sections as needed. When `reset`
/// (a tag key) and the value changes, the section's other keys are dropped.
fn set_path(tree: &mut Node, path: &[String], value: Node, reset: bool) -> Result<(), String> {
    // An empty path is rejected by `Override::parse`.
    let (segment, section) = path.split_last().ok_or("empty key")?;
    let entries = tree.section_mut(section, 0).map_err(|depth| {
        format!(
            "`{}` is a value, not a section: it has no key `{}`",
            path[..depth].join("."),
            path[depth]
        )
    })?;
    if reset {
        let same = entries
            .iter()
            .any(|e| &e.key == segment && e.value.scalar_text() == value.scalar_text());
        if !same {
            entries.clear();
        }
    }
    entries.retain(|e| &e.key != segment);
    entries.push(Entry {
        key: segment.clone(),
        key_line: 0,
        key_col: 0,
        value,
    });
    Ok(())
}
