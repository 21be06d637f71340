//! The resolved configuration with each key's meaning, unit and default
//! (`sparge-pipe config defaults`), taken from the doc comments of `schema.rs`:
//! its source is compiled in and read here, so the schema stays the one list.
//!
//! The reader understands the shapes `schema.rs` uses: `pub struct` with `pub`
//! fields, internally tagged enums (`#[serde(tag = "…")]`) with struct variants, and
//! externally tagged enums with newtype or unit variants, all `snake_case` in YAML.
//! A new key needs nothing here, only its `///` line in `schema.rs` (a test fails
//! for a key without one).

use std::collections::BTreeMap;

static SCHEMA_SOURCE: &str = include_str!("schema.rs");

/// A field (or variant) of a schema type: its doc and its Rust type.
#[derive(Clone, Debug, Default)]
struct Item {
    doc: String,
    ty: String,
}

/// A struct, an enum or one struct variant of an enum (`Enum::variant`).
#[derive(Clone, Debug, Default)]
struct TypeDoc {
    items: BTreeMap<String, Item>,
    /// The tag key of an internally tagged enum.
    tag: Option<String>,
}

/// `CamelCase` → `snake_case`.
fn snake(s: &str) -> String {
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if c.is_uppercase() && i > 0 {
            out.push('_');
        }
        out.extend(c.to_lowercase());
    }
    out
}

/// The type a YAML value of Rust type `ty` is described by (`Option<T>`, `Vec<T>`
/// and `Box<T>` by `T`).
fn base_type(ty: &str) -> String {
    let mut t = ty.trim().trim_end_matches(',').trim();
    for wrapper in ["Option<", "Vec<", "Box<"] {
        if let Some(inner) = t.strip_prefix(wrapper) {
            t = inner.strip_suffix('>').unwrap_or(inner).trim();
        }
    }
    t.to_string()
}

/// Every documented type of the schema source.
fn parse(src: &str) -> BTreeMap<String, TypeDoc> {
    let mut types: BTreeMap<String, TypeDoc> = BTreeMap::new();
    let mut doc: Vec<String> = Vec::new();
    let mut serde_attr = String::new();
    // (type name, enum?, brace depth inside it), and the current struct variant.
    let mut current: Option<(String, bool, i32)> = None;
    let mut variant: Option<String> = None;
    for raw in src.lines() {
        let line = raw.trim();
        if let Some(d) = line.strip_prefix("///") {
            doc.push(d.trim().to_string());
            continue;
        }
        if line.starts_with("#[") {
            if line.contains("serde(") {
                serde_attr = line.to_string();
            }
            continue;
        }
        let text = doc.join(" ");
        doc.clear();
        match &mut current {
            None => {
                let decl = line
                    .strip_prefix("pub struct ")
                    .map(|r| (r, false))
                    .or_else(|| line.strip_prefix("pub enum ").map(|r| (r, true)));
                if let Some((rest, is_enum)) = decl {
                    if rest.ends_with('{') {
                        let name = rest.trim_end_matches('{').trim().to_string();
                        let tag = serde_attr
                            .split("tag = \"")
                            .nth(1)
                            .and_then(|r| r.split('"').next())
                            .map(str::to_string);
                        types.insert(
                            name.clone(),
                            TypeDoc {
                                tag: if is_enum { tag } else { None },
                                ..Default::default()
                            },
                        );
                        current = Some((name, is_enum, 1));
                    }
                }
                serde_attr.clear();
            }
            Some((name, is_enum, depth)) => {
                let opens = line.matches('{').count() as i32;
                let closes = line.matches('}').count() as i32;
                if *depth == 1 && !*is_enum {
                    if let Some((field, ty)) = line.strip_prefix("pub ").and_then(|r| r.split_once(':')) {
                        let field = field.trim().trim_start_matches("r#").to_string();
                        let entry = types.get_mut(name.as_str()).expect("type inserted");
                        entry.items.insert(
                            field,
                            Item {
                                doc: text,
                                ty: base_type(ty),
                            },
                        );
                    }
                } else if *depth == 1 && *is_enum && !line.is_empty() && line != "}" {
                    let head: String = line.chars().take_while(|c| c.is_alphanumeric()).collect();
                    if !head.is_empty() {
                        let key = snake(&head);
                        let ty = if line.contains('{') {
                            let synthetic = format!("{name}::{key}");
                            types.insert(synthetic.clone(), TypeDoc::default());
                            variant = Some(synthetic.clone());
                            synthetic
                        } else if let Some(inner) = line.split_once('(') {
                            base_type(inner.1.trim_end_matches(',').trim_end_matches(')'))
                        } else {
                            String::new()
                        };
                        let entry = types.get_mut(name.as_str()).expect("type inserted");
                        entry.items.insert(key, Item { doc: text, ty });
                    }
                } else if *depth == 2 {
                    if let (Some(v), Some((field, ty))) = (&variant, line.split_once(':')) {
                        let field = field.trim().trim_start_matches("pub ").to_string();
                        if !field.contains(' ') && !field.is_empty() {
                            let entry = types.get_mut(v.as_str()).expect("variant inserted");
                            entry.items.insert(
                                field,
                                Item {
                                    doc: text,
                                    ty: base_type(ty),
                                },
                            );
                        }
                    }
                }
                *depth += opens - closes;
                if *depth == 1 {
                    variant = None;
                }
                if *depth <= 0 {
                    current = None;
                }
            }
        }
    }
    types
}

/// `yaml` (a configuration as [`super::to_yaml`] writes it: block style, two
/// spaces per level) with the doc of each key as comment lines above it; keys the
/// schema does not document are listed in the second value.
pub fn annotate(yaml: &str) -> (String, Vec<String>) {
    let types = parse(SCHEMA_SOURCE);
    let mut out = String::new();
    let mut missing = Vec::new();
    // The type describing the keys of each indentation level, and the key path.
    let mut stack: Vec<String> = vec!["Config".into()];
    let mut path: Vec<String> = Vec::new();
    for line in yaml.lines() {
        let body = line.trim_start();
        if body.is_empty() || body.starts_with('#') || body.starts_with("- ") {
            out.push_str(line);
            out.push('\n');
            continue;
        }
        let indent = line.len() - body.len();
        let level = indent / 2;
        let Some((key, value)) = body.split_once(':') else {
            out.push_str(line);
            out.push('\n');
            continue;
        };
        let (key, value) = (key.trim(), value.trim());
        stack.truncate(level + 1);
        path.truncate(level);
        path.push(key.to_string());
        let owner = stack.get(level).cloned().unwrap_or_default();
        let t = types.get(&owner);
        let mut child = String::new();
        let doc = match t {
            Some(t) if t.tag.as_deref() == Some(key) => {
                let variants: Vec<&str> = t.items.keys().map(String::as_str).collect();
                // The remaining keys of this level belong to the chosen variant.
                if let Some(slot) = stack.get_mut(level) {
                    *slot = format!("{owner}::{value}");
                }
                let chosen = t.items.get(value).map_or(String::new(), |i| i.doc.clone());
                Some(format!("one of {}: {chosen}", variants.join(", ")))
            }
            Some(t) => t.items.get(key).map(|i| {
                child = i.ty.clone();
                i.doc.clone()
            }),
            None => None,
        };
        match doc {
            Some(d) if !d.trim().is_empty() => {
                for l in wrap(&d, 88) {
                    out.push_str(&format!("{:indent$}# {l}\n", ""));
                }
            }
            _ => missing.push(path.join(".")),
        }
        out.push_str(line);
        out.push('\n');
        stack.push(child);
    }
    (out, missing)
}

/// `text` in lines of at most about `width` characters.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = vec![String::new()];
    for word in text.split_whitespace() {
        let last = lines.last_mut().expect("one line");
        if !last.is_empty() && last.len() + 1 + word.len() > width {
            lines.push(word.to_string());
        } else {
            if !last.is_empty() {
                last.push(' ');
            }
            last.push_str(word);
        }
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{load_str, to_yaml, Config};

    /// Every key of the resolved default configuration has a meaning (and, where it
    /// has one, a unit) from the schema's doc comments; the annotated text is still
    /// the same configuration.
    #[test]
    fn every_default_key_is_documented() {
        let yaml = to_yaml(&Config::default());
        let (text, missing) = annotate(&yaml);
        assert!(
            missing.is_empty(),
            "keys without a doc line in schema.rs: {missing:?}"
        );
        assert!(text.lines().filter(|l| l.trim_start().starts_with("# ")).count() > 60);
        let back = load_str(&text, "annotated", &[]).unwrap();
        assert_eq!(back, Config::default());
    }

    #[test]
    fn docs_land_on_their_keys() {
        let yaml = to_yaml(&Config::default());
        let (text, _) = annotate(&yaml);
        let doc_above = |key_line: &str| -> String {
            let lines: Vec<&str> = text.lines().collect();
            let i = lines
                .iter()
                .position(|l| l.trim() == key_line)
                .unwrap_or_else(|| panic!("{key_line}"));
            lines[..i]
                .iter()
                .rev()
                .take_while(|l| l.trim_start().starts_with('#'))
                .map(|l| l.trim())
                .collect::<Vec<_>>()
                .join(" ")
        };
        assert!(doc_above("kind: monosize").contains("one of monosize, uniform"));
        assert!(
            doc_above("gravity_m_s2: 9.81").contains("m/s"),
            "{}",
            doc_above("gravity_m_s2: 9.81")
        );
        let (t, missing) = annotate("pack:\n  amount:\n    porosity: 0.4\n");
        assert!(missing.is_empty(), "{missing:?}");
        assert!(t.contains("porosity"), "{t}");
    }
}
