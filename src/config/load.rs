//! Loading a configuration: YAML text → `--set` overrides → `Config` → validation,
//! with every failure turned into a one-line [`ConfigError`] that names the file
//! and line (or the `--set` argument), the key and what is allowed.
//!
//! Owns [`ConfigError`], [`ConfigSource`] (the text a config came from, kept so
//! that errors found later by a stage can still point at the right line), the
//! override syntax and a small spanned YAML tree used to find keys by line.
//!
//! How it works: the file text is parsed twice by `serde-saphyr`, once into a
//! generic tree whose keys carry their line (`Node`) and once straight into
//! `Config`, so schema errors (unknown key, wrong type, bad enum tag) carry the
//! file's line. Overrides are applied to the tree, the tree is written back to
//! YAML and deserialized again; errors at that point are caused by an override
//! and are reported against it. Validation errors name a key path, which is looked
//! up in the overrides first and then in the file's tree.
//!
//! To add an override rule (e.g. a new tag key of an internally tagged enum in
//! `schema.rs`), extend [`TAG_KEYS`].

use super::schema::Config;
use super::validate::{self, Violation};
use serde::de::{Deserializer, MapAccess, SeqAccess, Visitor};
use serde::ser::{SerializeMap, SerializeSeq, Serializer};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::Path;

/// Keys that select the variant of an internally tagged enum in `schema.rs`
/// (`#[serde(tag = ...)]`). A `--set` that changes one of them clears the other
/// keys of its section, since they belonged to the old variant.
pub const TAG_KEYS: &[&str] = &["kind", "mode"];

/// Where the offending text of a [`ConfigError`] came from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ErrorOrigin {
    /// A configuration file (or text given a name), with the line when known.
    File {
        /// The file path or the name given to `load_str`.
        source_name: String,
        /// 1-based line of the key, when the key is written in the file.
        line: Option<u64>,
    },
    /// A `--set KEY=VALUE` argument (as given on the command line).
    Set {
        /// The argument, e.g. `soil.size.radius_m=-1`.
        arg: String,
    },
    /// No source known (e.g. [`validate`](super::validate) on a built `Config`).
    Unknown,
}

/// A configuration error. `Display` is one line:
/// `FILE:LINE: KEY = VALUE: WHAT IS ALLOWED`, or `--set ARG: KEY ...: ...`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{}", render(self))]
pub struct ConfigError {
    /// Where the offending text came from.
    pub origin: ErrorOrigin,
    /// Dotted key path (`soil.size.radius_m`), when known.
    pub key: Option<String>,
    /// The offending value as text, when known.
    pub value: Option<String>,
    /// What is wrong and what is allowed.
    pub message: String,
}

fn render(e: &ConfigError) -> String {
    let mut out = String::new();
    match &e.origin {
        ErrorOrigin::File {
            source_name,
            line: Some(line),
        } => out.push_str(&format!("{source_name}:{line}: ")),
        ErrorOrigin::File {
            source_name,
            line: None,
        } => out.push_str(&format!("{source_name}: ")),
        ErrorOrigin::Set { arg } => out.push_str(&format!("--set {arg}: ")),
        ErrorOrigin::Unknown => {}
    }
    match (&e.key, &e.value) {
        (Some(k), Some(v)) => out.push_str(&format!("{k} = {v}: ")),
        (Some(k), None) => out.push_str(&format!("{k}: ")),
        _ => {}
    }
    out.push_str(&e.message);
    // One line, whatever a library message holds.
    out.replace(['\n', '\r'], " ")
}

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
    let tree = text.and_then(|t| parse_tree(t).ok());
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

/// The YAML text of a node (block style), e.g. to pass it as a `--set` value.
pub(crate) fn node_yaml(node: &Node) -> String {
    serde_saphyr::to_string(node).unwrap_or_default()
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

/// One parsed `--set` argument.
struct Override {
    arg: String,
    path: Vec<String>,
    value: Node,
}

impl Override {
    fn parse(arg: &str) -> Result<Override, ConfigError> {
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
    fn covers(&self, key: &str) -> bool {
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
        self.path.last().is_some_and(|k| TAG_KEYS.contains(&k.as_str()))
    }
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
        let tree = parse_tree(&self.text).map_err(|e| self.file_error(&e, None))?;
        let mut config = self.deserialize_file(&tree)?;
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

    fn deserialize_file(&self, tree: &Node) -> Result<Config, ConfigError> {
        // An empty file means "all defaults".
        let text = if matches!(tree.value, Value::Null) {
            "{}"
        } else {
            self.text.as_str()
        };
        serde_saphyr::from_str::<Config>(text).map_err(|e| self.file_error(&e, Some(tree)))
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
                let tree = parse_tree(&self.text).ok();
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

/// Applies the overrides to the file's tree and deserializes the result.
fn apply_overrides(mut tree: Node, overrides: &[Override]) -> Result<Config, ConfigError> {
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
        // Keys of another variant, or a second variant key: the override meant to
        // switch variants, which takes the whole section.
        let section = match (&key, message.starts_with("missing field")) {
            (Some(k), true) => Some(k.clone()),
            (Some(k), false) => k.rsplit_once('.').map(|(s, _)| s.to_string()),
            (None, _) => None,
        };
        let switching = message.starts_with("unknown field")
            || message.starts_with("missing field")
            || message.contains("variant key");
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
    let mut node = tree;
    for (depth, segment) in path.iter().enumerate() {
        if matches!(node.value, Value::Null) {
            node.value = Value::Map(Vec::new());
        }
        let Value::Map(entries) = &mut node.value else {
            return Err(format!(
                "`{}` is a value, not a section: it has no key `{segment}`",
                path[..depth].join(".")
            ));
        };
        let last = depth + 1 == path.len();
        if last {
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
            return Ok(());
        }
        let index = match entries.iter().position(|e| &e.key == segment) {
            Some(i) => i,
            None => {
                entries.push(Entry {
                    key: segment.clone(),
                    key_line: 0,
                    key_col: 0,
                    value: Node {
                        value: Value::Map(Vec::new()),
                        line: 0,
                        col: 0,
                    },
                });
                entries.len() - 1
            }
        };
        node = &mut entries[index].value;
    }
    // An empty path is rejected by `Override::parse`.
    Err("empty key".into())
}

/// The library message without its trailing " at line L, column C".
fn bare_message(err: &serde_saphyr::Error) -> String {
    let text = err.without_snippet().to_string();
    // The position (and, through aliases, "defined at ..." / "used at ...") follows.
    match text.find(" at line ") {
        Some(i) if err.location().is_some() => text[..i].to_string(),
        _ => text,
    }
}

/// The library message, with its terse type errors said in words and its advice
/// to Rust programmers left out.
fn plain_message(err: &serde_saphyr::Error) -> String {
    let bare = bare_message(err);
    match bare.as_str() {
        "invalid floating point" => return "expected a number".into(),
        "invalid u64" | "invalid u32" | "invalid usize" => return "expected a whole number >= 0".into(),
        "invalid i64" | "invalid i32" => return "expected a whole number".into(),
        "expected mapping start" => return "expected a mapping of keys (a section)".into(),
        "expected sequence start" => return "expected a list, e.g. [pack, settle]".into(),
        "expected end of mapping after enum variant value" => {
            return "expected exactly one variant key in this section".into()
        }
        _ => {}
    }
    if let Some(rest) = bare.strip_prefix("non-finite float ") {
        let value = rest.split(' ').next().unwrap_or(rest);
        return format!("expected a finite number, got {value}");
    }
    if bare.starts_with("cannot deserialize null into string") {
        return "expected a string, got null".into();
    }
    if bare.starts_with("multiple YAML documents detected") {
        return "expected a single YAML document (found a second one, after `---`)".into();
    }
    if let Some(key) = bare.strip_prefix("duplicate mapping key: ") {
        let key = key.split(',').next().unwrap_or(key);
        return format!("key `{key}` is given twice");
    }
    bare
}

/// The key path at a library error's location, and the line of that key.
fn key_at(tree: &Node, line: u64, col: u64, message: &str) -> (Option<String>, Option<u64>) {
    let mut hits = Vec::new();
    tree.hits_at(line, col, String::new(), &mut hits);
    // A missing field is reported at the start of the mapping that lacks it.
    let hit = if message.starts_with("missing field") {
        hits.iter()
            .find(|h| h.value_is_map && !h.path.is_empty())
            .or(hits.last())
    } else {
        hits.iter().max_by_key(|h| h.path.len())
    };
    let Some(hit) = hit else { return (None, None) };
    // An unknown field inside a tagged enum is reported at the enum's key: go to
    // the field itself.
    if let Some(field) = message
        .strip_prefix("unknown field `")
        .and_then(|m| m.split('`').next())
    {
        if let Some(entry) = tree.find(&hit.path).and_then(|e| e.value.child(field)) {
            return (Some(join(&hit.path, field)), Some(entry.key_line));
        }
        if hit.path.is_empty() || hit.path.ends_with(&format!(".{field}")) || hit.path == field {
            return (Some(hit.path.clone()).filter(|p| !p.is_empty()), Some(hit.line));
        }
    }
    // The line of the key itself (a block mapping value starts on the next line).
    let line = tree.find(&hit.path).map_or(hit.line, |e| e.key_line);
    (Some(hit.path.clone()).filter(|p| !p.is_empty()), Some(line))
}

fn join(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

/// Parses YAML text into a [`Node`] tree. Non-finite floats pass here, so that the
/// strict parse into `Config` that rejects them can still be given its key.
pub(crate) fn parse_tree(text: &str) -> Result<Node, serde_saphyr::Error> {
    let options = serde_saphyr::options! {
        non_finite_float_policy: serde_saphyr::NonFiniteFloatPolicy::PassThrough,
    };
    serde_saphyr::from_str_with_options::<Node>(text, options)
}

/// A YAML node with its position (line 0: made by an override). Also read by
/// `crate::study` for the lines of a study file's values.
#[derive(Clone, Debug)]
pub(crate) struct Node {
    pub(crate) value: Value,
    pub(crate) line: u64,
    col: u64,
}

#[derive(Clone, Debug)]
pub(crate) enum Value {
    Null,
    Bool(bool),
    Int(i64),
    UInt(u64),
    /// Integers beyond 64 bits (they fail later, at their key).
    Int128(i128),
    UInt128(u128),
    Float(f64),
    Str(String),
    Seq(Vec<Node>),
    Map(Vec<Entry>),
}

#[derive(Clone, Debug)]
pub(crate) struct Entry {
    pub(crate) key: String,
    pub(crate) key_line: u64,
    key_col: u64,
    pub(crate) value: Node,
}

/// A place in the tree that sits at a given position.
struct Hit {
    path: String,
    line: u64,
    value_is_map: bool,
}

impl Node {
    /// The entry at a dotted key path.
    pub(crate) fn find(&self, path: &str) -> Option<&Entry> {
        let mut segments = path.split('.');
        let mut entry = self.child(segments.next()?)?;
        for segment in segments {
            entry = entry.value.child(segment)?;
        }
        Some(entry)
    }

    fn child(&self, key: &str) -> Option<&Entry> {
        match &self.value {
            Value::Map(entries) => entries.iter().find(|e| e.key == key),
            _ => None,
        }
    }

    /// The value as it would be written in a message, for scalars.
    pub(crate) fn scalar_text(&self) -> Option<String> {
        match &self.value {
            Value::Null => Some("null".into()),
            Value::Bool(b) => Some(b.to_string()),
            Value::Int(i) => Some(i.to_string()),
            Value::UInt(u) => Some(u.to_string()),
            Value::Int128(i) => Some(i.to_string()),
            Value::UInt128(u) => Some(u.to_string()),
            Value::Float(f) => Some(format!("{f:?}")),
            Value::Str(s) => Some(s.clone()),
            Value::Seq(_) | Value::Map(_) => None,
        }
    }

    /// Collects every key or value at (line, col), outermost first.
    fn hits_at(&self, line: u64, col: u64, path: String, out: &mut Vec<Hit>) {
        if self.line == line && self.col == col {
            out.push(Hit {
                path: path.clone(),
                line,
                value_is_map: matches!(self.value, Value::Map(_)),
            });
        }
        match &self.value {
            Value::Map(entries) => {
                for e in entries {
                    let child = join(&path, &e.key);
                    if e.key_line == line && e.key_col == col {
                        out.push(Hit {
                            path: child.clone(),
                            line,
                            value_is_map: matches!(e.value.value, Value::Map(_)),
                        });
                    }
                    e.value.hits_at(line, col, child, out);
                }
            }
            Value::Seq(items) => {
                for (i, item) in items.iter().enumerate() {
                    item.hits_at(line, col, format!("{path}[{i}]"), out);
                }
            }
            _ => {}
        }
    }
}

impl<'de> Deserialize<'de> for Node {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let spanned = serde_saphyr::Spanned::<Value>::deserialize(d)?;
        Ok(Node {
            value: spanned.value,
            line: spanned.referenced.line(),
            col: spanned.referenced.column(),
        })
    }
}

impl<'de> Deserialize<'de> for Value {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(ValueVisitor)
    }
}

struct ValueVisitor;

impl<'de> Visitor<'de> for ValueVisitor {
    type Value = Value;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("any YAML value")
    }
    fn visit_unit<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_none<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<Value, D::Error> {
        Value::deserialize(d)
    }
    fn visit_bool<E>(self, b: bool) -> Result<Value, E> {
        Ok(Value::Bool(b))
    }
    fn visit_i64<E>(self, i: i64) -> Result<Value, E> {
        Ok(Value::Int(i))
    }
    fn visit_u64<E>(self, u: u64) -> Result<Value, E> {
        Ok(Value::UInt(u))
    }
    fn visit_i128<E>(self, i: i128) -> Result<Value, E> {
        Ok(Value::Int128(i))
    }
    fn visit_u128<E>(self, u: u128) -> Result<Value, E> {
        Ok(Value::UInt128(u))
    }
    fn visit_f64<E>(self, f: f64) -> Result<Value, E> {
        Ok(Value::Float(f))
    }
    fn visit_str<E>(self, s: &str) -> Result<Value, E> {
        Ok(Value::Str(s.to_string()))
    }
    fn visit_string<E>(self, s: String) -> Result<Value, E> {
        Ok(Value::Str(s))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
        let mut items = Vec::new();
        while let Some(item) = seq.next_element::<Node>()? {
            items.push(item);
        }
        Ok(Value::Seq(items))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Value, A::Error> {
        let mut entries = Vec::new();
        while let Some((key, value)) = map.next_entry::<serde_saphyr::Spanned<String>, Node>()? {
            entries.push(Entry {
                key: key.value,
                key_line: key.referenced.line(),
                key_col: key.referenced.column(),
                value,
            });
        }
        Ok(Value::Map(entries))
    }
}

impl Serialize for Node {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match &self.value {
            Value::Null => s.serialize_unit(),
            Value::Bool(b) => s.serialize_bool(*b),
            Value::Int(i) => s.serialize_i64(*i),
            Value::UInt(u) => s.serialize_u64(*u),
            Value::Int128(i) => s.serialize_i128(*i),
            Value::UInt128(u) => s.serialize_u128(*u),
            Value::Float(f) => s.serialize_f64(*f),
            Value::Str(t) => s.serialize_str(t),
            Value::Seq(items) => {
                let mut seq = s.serialize_seq(Some(items.len()))?;
                for item in items {
                    seq.serialize_element(item)?;
                }
                seq.end()
            }
            Value::Map(entries) => {
                let mut map = s.serialize_map(Some(entries.len()))?;
                for e in entries {
                    map.serialize_entry(&e.key, &e.value)?;
                }
                map.end()
            }
        }
    }
}

#[cfg(test)]
// One field changed per case reads clearer than a struct literal per case.
#[allow(clippy::field_reassign_with_default)]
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
