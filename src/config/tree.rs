//! The line-tracked YAML tree: [`Node`], a generic YAML value whose keys and values
//! carry their line and column, parsed from the same text as the typed
//! configuration. Used to find the line of a key (errors), to apply `--set`
//! overrides, and by `crate::study` for the lines of a study file's values.

use serde::de::{Deserializer, MapAccess, SeqAccess, Visitor};
use serde::ser::{SerializeMap, SerializeSeq, Serializer};
use serde::{Deserialize, Serialize};
use std::fmt;

/// The key path at a library error's location, and the line of that key.
pub(super) fn key_at(tree: &Node, line: u64, col: u64, message: &str) -> (Option<String>, Option<u64>) {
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

/// The YAML text of a node (block style), e.g. to pass it as a `--set` value.
pub(crate) fn node_yaml(node: &Node) -> String {
    serde_saphyr::to_string(node).unwrap_or_default()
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
/// `crate::study` for the lines of a study file's values, and by `crate::analyze` for
/// keys of a result's `config_yaml` whatever the schema version that wrote it.
#[derive(Clone, Debug)]
pub struct Node {
    pub(crate) value: Value,
    pub(crate) line: u64,
    pub(crate) col: u64,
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
    pub(crate) key_col: u64,
    pub(crate) value: Node,
}

/// A place in the tree that sits at a given position.
struct Hit {
    path: String,
    line: u64,
    value_is_map: bool,
}

impl Node {
    /// Parses YAML text (non-finite floats pass, as in [`parse_tree`]).
    pub fn parse(text: &str) -> anyhow::Result<Node> {
        Ok(parse_tree(text)?)
    }

    /// The value at a dotted key (`a.b.c`; a sequence index is a number, `a.0.b`).
    pub fn get(&self, path: &str) -> Option<&Node> {
        let mut node = self;
        for part in path.split('.') {
            node = match &node.value {
                Value::Map(entries) => &entries.iter().find(|e| e.key == part)?.value,
                Value::Seq(items) => items.get(part.parse::<usize>().ok()?)?,
                _ => return None,
            };
        }
        Some(node)
    }

    /// The value as a number, if it is one (a numeric string counts).
    pub fn as_f64(&self) -> Option<f64> {
        match &self.value {
            Value::Int(i) => Some(*i as f64),
            Value::UInt(u) => Some(*u as f64),
            Value::Float(f) => Some(*f),
            Value::Str(s) => s.trim().parse().ok(),
            _ => None,
        }
    }

    /// A short rendering for labels and messages: a scalar as written, a sequence
    /// as `[a, b]`, a mapping as `{…}`.
    pub fn render(&self) -> String {
        match &self.value {
            Value::Seq(items) => format!(
                "[{}]",
                items.iter().map(Node::render).collect::<Vec<_>>().join(", ")
            ),
            Value::Map(_) => "{…}".into(),
            _ => self.scalar_text().unwrap_or_default(),
        }
    }

    /// The entry at a dotted key path.
    pub(crate) fn find(&self, path: &str) -> Option<&Entry> {
        let mut segments = path.split('.');
        let mut entry = self.child(segments.next()?)?;
        for segment in segments {
            entry = entry.value.child(segment)?;
        }
        Some(entry)
    }

    /// The entries of the section at `path` (empty: the root), where the sections
    /// missing on the way are made (their keys at `line`) and a null value counts as
    /// an empty section; `Err(depth)` where the value at `path[..depth]` is not a
    /// mapping.
    pub(crate) fn section_mut<S: AsRef<str>>(
        &mut self,
        path: &[S],
        line: u64,
    ) -> Result<&mut Vec<Entry>, usize> {
        let mut node = self;
        for depth in 0..=path.len() {
            if matches!(node.value, Value::Null) {
                node.value = Value::Map(Vec::new());
            }
            let Value::Map(entries) = &mut node.value else {
                return Err(depth);
            };
            let Some(segment) = path.get(depth).map(AsRef::as_ref) else {
                return Ok(entries);
            };
            let index = match entries.iter().position(|e| e.key == segment) {
                Some(i) => i,
                None => {
                    entries.push(Entry {
                        key: segment.to_string(),
                        key_line: line,
                        key_col: 0,
                        value: Node {
                            value: Value::Map(Vec::new()),
                            line,
                            col: 0,
                        },
                    });
                    entries.len() - 1
                }
            };
            node = &mut entries[index].value;
        }
        unreachable!("the loop returns at depth path.len()")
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
mod tests {
    use super::*;

    #[test]
    fn dotted_lookup_through_maps_and_sequences() {
        let y = Node::parse(
            "box: {x_m: 0.6, y_m: 0.12}\npack:\n  amount:\n    porosity: 0.4\nwater:\n  surface_z_m: null\n\
             nozzle: [0.01, 0.02]\nname: '0.5'\n",
        )
        .unwrap();
        assert_eq!(y.get("box.x_m").and_then(Node::as_f64), Some(0.6));
        assert_eq!(y.get("pack.amount.porosity").and_then(Node::as_f64), Some(0.4));
        assert!(matches!(
            y.get("water.surface_z_m").map(|n| &n.value),
            Some(Value::Null)
        ));
        assert_eq!(y.get("nozzle.1").and_then(Node::as_f64), Some(0.02));
        assert_eq!(y.get("nozzle").map(Node::render).as_deref(), Some("[0.01, 0.02]"));
        assert_eq!(
            y.get("name").and_then(Node::as_f64),
            Some(0.5),
            "a numeric string counts"
        );
        assert!(y.get("box").and_then(Node::as_f64).is_none());
        assert!(y.get("nope.x").is_none());
        assert!(y.get("nozzle.7").is_none());
    }
}
