//! A generic YAML value, for reading keys of a result's `config_yaml` without
//! depending on the exact config schema version that wrote it (`--sweep-key`, box
//! size, water level).
//!
//! Owns [`Yaml`] and dotted-key lookup (`pack.amount.porosity`).

use serde::de::{self, Deserialize, Deserializer, MapAccess, SeqAccess, Visitor};
use std::fmt;

/// A YAML value.
#[derive(Clone, Debug, PartialEq)]
pub enum Yaml {
    /// `null` or `~`.
    Null,
    /// A boolean.
    Bool(bool),
    /// An integer.
    Int(i64),
    /// A float.
    Float(f64),
    /// A string.
    Str(String),
    /// A sequence.
    Seq(Vec<Yaml>),
    /// A mapping, in file order (keys rendered as strings).
    Map(Vec<(String, Yaml)>),
}

impl Yaml {
    /// Parses YAML text.
    pub fn parse(text: &str) -> anyhow::Result<Yaml> {
        Ok(serde_saphyr::from_str(text)?)
    }

    /// The value at a dotted key (`a.b.c`; a sequence index is a number, `a.0.b`).
    pub fn get(&self, key: &str) -> Option<&Yaml> {
        let mut node = self;
        for part in key.split('.') {
            node = match node {
                Yaml::Map(entries) => entries.iter().find(|(k, _)| k == part).map(|(_, v)| v)?,
                Yaml::Seq(items) => items.get(part.parse::<usize>().ok()?)?,
                _ => return None,
            };
        }
        Some(node)
    }

    /// The value as a number, if it is one (a numeric string counts).
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Yaml::Int(i) => Some(*i as f64),
            Yaml::Float(f) => Some(*f),
            Yaml::Str(s) => s.trim().parse().ok(),
            _ => None,
        }
    }

    /// A short rendering for labels.
    pub fn render(&self) -> String {
        match self {
            Yaml::Null => "null".into(),
            Yaml::Bool(b) => b.to_string(),
            Yaml::Int(i) => i.to_string(),
            Yaml::Float(f) => f.to_string(),
            Yaml::Str(s) => s.clone(),
            Yaml::Seq(items) => {
                format!(
                    "[{}]",
                    items.iter().map(Yaml::render).collect::<Vec<_>>().join(", ")
                )
            }
            Yaml::Map(_) => "{…}".into(),
        }
    }
}

struct YamlVisitor;

impl<'de> Visitor<'de> for YamlVisitor {
    type Value = Yaml;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("any YAML value")
    }
    fn visit_bool<E: de::Error>(self, v: bool) -> Result<Yaml, E> {
        Ok(Yaml::Bool(v))
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Yaml, E> {
        Ok(Yaml::Int(v))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Yaml, E> {
        Ok(i64::try_from(v).map(Yaml::Int).unwrap_or(Yaml::Float(v as f64)))
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Yaml, E> {
        Ok(Yaml::Float(v))
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<Yaml, E> {
        Ok(Yaml::Str(v.to_string()))
    }
    fn visit_string<E: de::Error>(self, v: String) -> Result<Yaml, E> {
        Ok(Yaml::Str(v))
    }
    fn visit_none<E: de::Error>(self) -> Result<Yaml, E> {
        Ok(Yaml::Null)
    }
    fn visit_unit<E: de::Error>(self) -> Result<Yaml, E> {
        Ok(Yaml::Null)
    }
    fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<Yaml, D::Error> {
        Yaml::deserialize(d)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Yaml, A::Error> {
        let mut items = Vec::new();
        while let Some(v) = seq.next_element()? {
            items.push(v);
        }
        Ok(Yaml::Seq(items))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Yaml, A::Error> {
        let mut entries = Vec::new();
        while let Some((k, v)) = map.next_entry::<Yaml, Yaml>()? {
            entries.push((k.render(), v));
        }
        Ok(Yaml::Map(entries))
    }
}

impl<'de> Deserialize<'de> for Yaml {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Yaml, D::Error> {
        d.deserialize_any(YamlVisitor)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dotted_lookup() {
        let y = Yaml::parse(
            "box: {x_m: 0.6, y_m: 0.12}\npack:\n  amount:\n    porosity: 0.4\nwater:\n  surface_z_m: null\n",
        )
        .unwrap();
        assert_eq!(y.get("box.x_m").and_then(Yaml::as_f64), Some(0.6));
        assert_eq!(y.get("pack.amount.porosity").and_then(Yaml::as_f64), Some(0.4));
        assert_eq!(y.get("water.surface_z_m"), Some(&Yaml::Null));
        assert_eq!(y.get("nope.x"), None);
    }
}
