//! Keys that moved: the names earlier versions of the schema gave some keys, and
//! where those keys live now ([`RENAMED`]). Old files, old `--set` arguments and —
//! what matters most — the configurations stored in checkpoints written by earlier
//! builds (resumed, or read for their provenance) are translated on the line-tracked
//! tree before deserialising, so they still load; a file that gives a key under both
//! names is refused, naming both.
//!
//! To rename a key: change the schema, and add `(old, new)` to [`RENAMED`].

use super::error::{ConfigError, ErrorOrigin};
use super::tree::{Entry, Node, Value};

/// (old dotted key, new dotted key). The nozzle shapes `pack` and `settle` too
/// (`kept_free`), so it left the `sparge` section for its own.
pub const RENAMED: &[(&str, &str)] = &[
    ("sparge.nozzle_size_m", "nozzle.size_m"),
    ("sparge.nozzle_center_xy_m", "nozzle.center_xy_m"),
    ("sparge.nozzle_mode", "nozzle.mode"),
];

/// The current name of a dotted key given by its old name (a `--set` path, or a
/// key inside one), or `None` when it was never renamed.
pub(super) fn current_name(key: &[String]) -> Option<Vec<String>> {
    RENAMED.iter().find_map(|(old, new)| {
        let old: Vec<&str> = old.split('.').collect();
        let renamed = key.len() >= old.len() && key.iter().zip(&old).all(|(a, b)| a == b);
        let below = key.get(old.len()..).unwrap_or_default();
        renamed.then(|| {
            new.split('.')
                .map(str::to_string)
                .chain(below.iter().cloned())
                .collect()
        })
    })
}

/// The new name of a key that was renamed, for messages about an old key found
/// where translating could not reach it (inside a `--set` section value).
pub(super) fn new_name_of(old_key: &str) -> Option<&'static str> {
    RENAMED
        .iter()
        .find(|(old, _)| *old == old_key)
        .map(|(_, new)| *new)
}

/// A key given under both its old and its new name.
#[derive(Debug)]
pub(super) struct GivenTwice {
    old: &'static str,
    old_line: u64,
    new: &'static str,
    new_line: u64,
}

impl GivenTwice {
    /// The one-line error, at the old key's line of `source_name`.
    pub(super) fn error(&self, source_name: &str) -> ConfigError {
        let also = if self.new_line > 0 {
            format!(" (line {})", self.new_line)
        } else {
            String::new()
        };
        ConfigError {
            origin: ErrorOrigin::File {
                source_name: source_name.to_string(),
                line: Some(self.old_line).filter(|l| *l > 0),
            },
            key: Some(self.old.to_string()),
            value: None,
            message: format!(
                "the old name of {new}, which is given too{also}: give it once, as {new}",
                new = self.new
            ),
        }
    }
}

/// Moves every key of `tree` written under an old name to its new place, keeping
/// the lines it was written at (errors about it then point there). Returns whether
/// anything moved. A key the tree cannot take at its new place (a section there
/// that is not a mapping) stays where it was, for the schema to refuse.
pub(super) fn translate(tree: &mut Node) -> Result<bool, GivenTwice> {
    let mut moved = false;
    for &(old, new) in RENAMED {
        let Some(old_line) = tree.find(old).map(|e| e.key_line) else {
            continue;
        };
        if let Some(existing) = tree.find(new) {
            return Err(GivenTwice {
                old,
                old_line,
                new,
                new_line: existing.key_line,
            });
        }
        let Some(mut entry) = take(tree, old) else {
            continue;
        };
        let (section, name) = new.rsplit_once('.').unwrap_or(("", new));
        entry.key = name.to_string();
        match section_mut(tree, section, old_line) {
            Some(entries) => {
                entries.push(entry);
                moved = true;
            }
            None => {
                entry.key = old.rsplit('.').next().unwrap_or(old).to_string();
                let (section, _) = old.rsplit_once('.').unwrap_or(("", old));
                if let Some(entries) = section_mut(tree, section, old_line) {
                    entries.push(entry);
                }
            }
        }
    }
    Ok(moved)
}

impl Node {
    /// The tree with the keys under old names moved to their current names (a key
    /// given under both keeps only the new one's value): for reading a stored
    /// configuration generically, whatever build wrote it.
    pub fn with_current_names(mut self) -> Node {
        while let Err(twice) = translate(&mut self) {
            let _ = take(&mut self, twice.old);
        }
        self
    }
}

/// Removes the entry at a dotted key and returns it.
fn take(tree: &mut Node, key: &str) -> Option<Entry> {
    let (section, name) = key.rsplit_once('.').unwrap_or(("", key));
    let mut node = tree;
    for segment in section.split('.').filter(|s| !s.is_empty()) {
        let Value::Map(entries) = &mut node.value else {
            return None;
        };
        node = &mut entries.iter_mut().find(|e| e.key == segment)?.value;
    }
    let Value::Map(entries) = &mut node.value else {
        return None;
    };
    let index = entries.iter().position(|e| e.key == name)?;
    Some(entries.remove(index))
}

/// The entries of the section at a dotted path (`""`: the root), made (at `line`)
/// where missing or empty; `None` where a value that is not a mapping is in the way.
fn section_mut<'a>(tree: &'a mut Node, section: &str, line: u64) -> Option<&'a mut Vec<Entry>> {
    let path: Vec<&str> = section.split('.').filter(|s| !s.is_empty()).collect();
    tree.section_mut(&path, line).ok()
}

#[cfg(test)]
mod tests {
    use crate::config::{key_error, load_str, NozzleMode};

    const OLD: &str = "\
sparge:
  max_time_s: 0.2
  nozzle_size_m: [0.02, 0.015, 0.01]
  nozzle_center_xy_m: [3.333333333333334e-4, -0.01]
  nozzle_mode: kept_free
";
    const NEW: &str = "\
nozzle:
  size_m: [0.02, 0.015, 0.01]
  center_xy_m: [3.333333333333334e-4, -0.01]
  mode: kept_free
sparge:
  max_time_s: 0.2
";

    fn sets(args: &[&str]) -> Vec<String> {
        args.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn old_names_resolve_to_the_same_configuration_bit_for_bit() {
        let (old, new) = (
            load_str(OLD, "old", &[]).unwrap(),
            load_str(NEW, "new", &[]).unwrap(),
        );
        assert_eq!(old, new);
        assert_eq!(new.nozzle.mode, NozzleMode::KeptFree);
        assert_eq!(
            old.nozzle.center_xy_m[0].to_bits(),
            3.333333333333334e-4f64.to_bits()
        );
        assert_eq!(old.sparge.max_time_s, 0.2);
    }

    #[test]
    fn an_old_name_given_with_the_new_one_is_refused_naming_both() {
        let both = format!("{NEW}  nozzle_mode: remove_soil\n");
        assert_eq!(
            load_str(&both, "t.yaml", &[]).unwrap_err().to_string(),
            "t.yaml:7: sparge.nozzle_mode: the old name of nozzle.mode, which is given too (line 4): \
             give it once, as nozzle.mode"
        );
        // Different keys of the nozzle under old and new names are fine.
        let mixed = "nozzle:\n  mode: kept_free\nsparge:\n  nozzle_size_m: [0.02, 0.015, 0.01]\n";
        let c = load_str(mixed, "t.yaml", &[]).unwrap();
        assert_eq!(
            (c.nozzle.mode, c.nozzle.size_m),
            (NozzleMode::KeptFree, [0.02, 0.015, 0.01])
        );
    }

    #[test]
    fn old_names_in_set_arguments_are_set_at_the_new_place() {
        let c = load_str(
            NEW,
            "t.yaml",
            &sets(&[
                "sparge.nozzle_size_m=[0.03, 0.03, 0.01]",
                "sparge.nozzle_mode=remove_soil",
            ]),
        )
        .unwrap();
        assert_eq!(c.nozzle.size_m, [0.03, 0.03, 0.01]);
        assert_eq!(c.nozzle.mode, NozzleMode::RemoveSoil);
        assert_eq!(c.nozzle.center_xy_m, [3.333333333333334e-4, -0.01]);
        let e = load_str(NEW, "t.yaml", &sets(&["sparge.nozzle_center_xy_m=[1.0, 0.0]"])).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("--set sparge.nozzle_center_xy_m=[1.0, 0.0]: nozzle.center_xy_m = "),
            "{e}"
        );
        let e = load_str(NEW, "t.yaml", &sets(&["sparge={nozzle_mode: remove_soil}"])).unwrap_err();
        assert!(e.to_string().ends_with("(the key is now nozzle.mode)"), "{e}");
    }

    #[test]
    fn setting_the_nozzle_mode_keeps_the_nozzle_s_other_keys() {
        // `mode` here is a plain key, not the tag of a variant (`TAG_KEYS`).
        let c = load_str(NEW, "t.yaml", &sets(&["nozzle.mode=free_space_only"])).unwrap();
        assert_eq!(c.nozzle.mode, NozzleMode::FreeSpaceOnly);
        assert_eq!(c.nozzle.size_m, [0.02, 0.015, 0.01]);
    }

    #[test]
    fn errors_about_a_key_under_its_old_name_point_at_its_line() {
        let e = key_error("t.yaml", Some(OLD), "nozzle.size_m", "too wide");
        assert_eq!(e.to_string(), "t.yaml:3: nozzle.size_m: too wide");
        let bad = OLD.replace("kept_free", "kept");
        let e = load_str(&bad, "t.yaml", &[]).unwrap_err().to_string();
        assert!(
            e.starts_with("t.yaml:5: nozzle.mode: unknown variant `kept`"),
            "{e}"
        );
    }
}
