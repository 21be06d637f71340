//! docs/CHECKPOINT.md names everything the stages write, and nothing more: its
//! tables are parsed and compared with the groups, datasets and attributes of real
//! files of every stage (pack; settle with a preparation phase, final and periodic;
//! sparge final, periodic, and resumed), each dataset's `units` attribute with the
//! table's units column, and each measurement's unit (`/measurement_units`) with the
//! measurements table's.

mod support;

use sparge_pipe::config::PreparationFriction;
use sparge_pipe::stages::settle::{settle, SettleEnd, SettleOptions};
use sparge_pipe::stages::sparge::{sparge, SpargeEnd};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use support::sparge::{make_settled, options, run_to_end, scene_config};

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Kind {
    Group,
    Dataset,
    Attribute,
}

/// (group path, kind, name); the root group is `/`, a group's own entry has the
/// name of its path.
type Key = (String, Kind, String);

/// `a{x,y}b{1,2}` → `ax b1`, … (every combination).
fn expand(pattern: &str) -> Vec<String> {
    let Some(open) = pattern.find('{') else {
        return vec![pattern.to_string()];
    };
    let close = open + pattern[open..].find('}').expect("closing brace");
    pattern[open + 1..close]
        .split(',')
        .flat_map(|alt| expand(&format!("{}{alt}{}", &pattern[..open], &pattern[close + 1..])))
        .collect()
}

/// Backticked spans of a line.
fn backticked(line: &str) -> Vec<&str> {
    line.split('`').skip(1).step_by(2).collect()
}

/// The names the document gives: every key, and for datasets the units column.
fn parse_doc(text: &str) -> BTreeMap<Key, Option<String>> {
    let mut names = BTreeMap::new();
    let mut group: Option<String> = None;
    let mut table: Option<(Kind, Option<usize>)> = None;
    for line in text.lines() {
        if let Some(heading) = line.strip_prefix("## ") {
            table = None;
            group = if heading.starts_with("Root attributes") {
                Some("/".into())
            } else {
                backticked(heading)
                    .into_iter()
                    .find(|s| s.starts_with('/'))
                    .map(str::to_string)
            };
            if let Some(g) = &group {
                if g != "/" {
                    names.insert((g.clone(), Kind::Group, g.clone()), None);
                }
            }
            continue;
        }
        if !line.starts_with('|') {
            table = None;
            continue;
        }
        let cells: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
        match (&table, cells[0]) {
            (_, "dataset") => {
                table = Some((Kind::Dataset, cells.iter().position(|c| *c == "units")));
                continue;
            }
            (_, "attribute") => {
                // The measurements' table has a unit column.
                table = Some((Kind::Attribute, cells.iter().position(|c| *c == "unit")));
                continue;
            }
            _ => {}
        }
        let (Some((kind, units_col)), Some(g)) = (table, &group) else {
            continue;
        };
        if cells[0].starts_with("---") {
            continue;
        }
        for name in backticked(cells[0]).into_iter().flat_map(expand) {
            let units = units_col.map(|c| cells[c].to_string()).filter(|u| !u.is_empty());
            names.insert((g.clone(), kind, name), units);
        }
    }
    names
}

fn str_attr(loc: &hdf5::Location, name: &str) -> Option<String> {
    loc.attr(name)
        .ok()?
        .read_scalar::<hdf5::types::VarLenUnicode>()
        .ok()
        .map(|s| s.to_string())
}

/// `/snapshots/0003` → `/snapshots/NNNN`.
fn normalised(path: &str) -> String {
    path.split('/')
        .map(|c| {
            if c.len() == 4 && c.bytes().all(|b| b.is_ascii_digit()) {
                "NNNN"
            } else {
                c
            }
        })
        .collect::<Vec<_>>()
        .join("/")
}

/// Everything in `group` (recursively): keys, and for datasets their `units`.
fn walk(group: &hdf5::Group, path: &str, out: &mut BTreeMap<Key, Option<String>>) {
    let here = if path.is_empty() {
        "/".to_string()
    } else {
        normalised(path)
    };
    for a in group.attr_names().unwrap() {
        out.insert((here.clone(), Kind::Attribute, a), None);
    }
    for name in group.member_names().unwrap() {
        let child = format!("{path}/{name}");
        if let Ok(g) = group.group(&name) {
            let p = normalised(&child);
            out.insert((p.clone(), Kind::Group, p), None);
            walk(&g, &child, out);
        } else {
            let ds = group.dataset(&name).unwrap();
            for a in ds.attr_names().unwrap() {
                assert_eq!(a, "units", "{child}: attribute {a} on a dataset");
            }
            out.insert((here.clone(), Kind::Dataset, name), str_attr(&ds, "units"));
        }
    }
}

fn matches(doc: &Key, file: &Key) -> bool {
    doc.0 == file.0 && doc.1 == file.1 && (doc.2 == "*" || doc.2 == file.2)
}

/// Files of every stage and status, in `dir`.
fn files(dir: &Path) -> Vec<PathBuf> {
    let mut config = scene_config();
    // A preparation phase that ends at once, so that its measurements are written.
    config.settle.preparation = Some(PreparationFriction {
        friction: 0.1,
        rolling_friction: 0.0,
        ratio_limit: 1e9,
    });
    // A sampling box in the thin bed, so that porosity is measured.
    config.settle.sampling_margin_radii = 1.0;
    let config = support::sparge::checked(config);
    let settled = make_settled(dir, &config);
    let settle_paused = SettleOptions {
        input: dir.join("packed.h5"),
        resume: false,
        config: None,
        output: dir.join("paused-settle.h5"),
        force: false,
        stop_at_step: Some(200),
        wall_time_limit: None,
    };
    let settle_periodic = match settle(&settle_paused).expect("settle") {
        SettleEnd::Paused { periodic, .. } => periodic,
        SettleEnd::Finished(_) => panic!("settle was to pause"),
    };
    let result = dir.join("sparge.h5");
    run_to_end(&options(&settled, &result, None));
    let resumed = dir.join("resumed.h5");
    let mut o = options(&settled, &resumed, None);
    o.stop_at_step = Some(3000);
    let periodic = match sparge(&o).expect("sparge") {
        SpargeEnd::Paused { periodic, .. } => periodic,
        SpargeEnd::Finished(_) => panic!("sparge was to pause"),
    };
    let periodic_copy = dir.join("periodic-copy.h5");
    std::fs::copy(&periodic, &periodic_copy).unwrap();
    let mut o = options(&periodic, &resumed, None);
    o.resume = true;
    run_to_end(&o);
    vec![
        dir.join("packed.h5"),
        settled,
        settle_periodic,
        result,
        periodic_copy,
        resumed,
    ]
}

#[test]
fn the_checkpoint_document_names_everything_the_stages_write() {
    let doc_text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/CHECKPOINT.md")).unwrap();
    let doc = parse_doc(&doc_text);
    assert!(doc.len() > 80, "the parser found only {} names", doc.len());
    let dir = tempfile::tempdir().unwrap();
    let mut held = BTreeMap::new();
    for f in files(dir.path()) {
        let file = hdf5::File::open(&f).unwrap();
        let mut here = BTreeMap::new();
        walk(&file, "", &mut here);
        for (key, units) in &here {
            let named = doc.iter().find(|(d, _)| matches(d, key));
            let Some((d, doc_units)) = named else {
                panic!("{}: {key:?} is not in docs/CHECKPOINT.md", f.display());
            };
            if key.1 == Kind::Dataset {
                assert_eq!(units, doc_units, "{}: units of {key:?} (doc {d:?})", f.display());
            }
            if key.0 == "/measurements" {
                let stored = str_attr(&file.group("measurement_units").unwrap(), &key.2);
                assert_eq!(
                    &stored,
                    doc_units,
                    "{}: unit of measurement {}",
                    f.display(),
                    key.2
                );
            }
        }
        held.extend(here);
    }
    let unheld: Vec<&Key> = doc
        .keys()
        .filter(|d| !held.keys().any(|k| matches(d, k)))
        .collect();
    assert!(
        unheld.is_empty(),
        "named in docs/CHECKPOINT.md but in no file: {unheld:?}"
    );
}

#[test]
fn names_expand_and_tables_parse() {
    assert_eq!(expand("r_{x,y}_{min,max}_m").len(), 4);
    assert_eq!(expand("plain"), vec!["plain"]);
    let doc = parse_doc(
        "## `/g` — a group\n\n| dataset | shape | units |\n|---|---|---|\n| `a`, `b_{x,y}` | (N,) | m |\n\
         | `c` | (N,) | |\n\n## Root attributes\n\n| attribute | type |\n|---|---|\n| `r` | string |\n",
    );
    let g = |k, n: &str| ("/g".to_string(), k, n.to_string());
    assert_eq!(doc.get(&g(Kind::Dataset, "b_y")), Some(&Some("m".to_string())));
    assert_eq!(doc.get(&g(Kind::Dataset, "c")), Some(&None));
    assert!(doc.contains_key(&g(Kind::Group, "/g")));
    assert!(doc.contains_key(&("/".to_string(), Kind::Attribute, "r".to_string())));
    assert_eq!(doc.len(), 6);
}
