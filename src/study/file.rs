//! The study file: its schema, and its expansion into cases.
//!
//! Owns the YAML keys of a study (`base`, `output_dir`, `axes`, `seeds`), the
//! combination rule (axes combine as a product in file order, the last varying
//! fastest; a `zip` group varies its members together; `cases` is an axis of named
//! points; `seeds` is a last axis of replicates), case names and the resolved
//! configuration of each case. Errors are [`ConfigError`]s naming the study file,
//! the line and the key: unknown keys, empty axes, keys the configuration does not
//! have, values it refuses. A base configuration's own errors name its file (or,
//! inline, the study file's line).
//!
//! To add a kind of axis: a field in [`AxisSpec`], its points in [`axis_points`].

use crate::config::{node_yaml, parse_typed, Config, ConfigError, ConfigSource, ErrorOrigin, Node, Value};
use serde::Deserialize;
use serde_saphyr::Spanned;
use std::path::{Path, PathBuf};

/// The keys of a study file (see `docs/STUDIES.md`).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StudyFile {
    /// The base configuration: a pipeline file's path (relative to the study file)
    /// or an inline mapping of configuration keys.
    base: Node,
    /// Directory of the case directories, the shared samples and the collected
    /// table (relative to the working directory). Default `out/STEM` (STEM: the
    /// study file's name without extension).
    #[serde(default)]
    output_dir: Option<String>,
    /// Configuration keys (dotted) set in every case, over the base (e.g. the
    /// stages of a study whose base pipeline file only packs and settles).
    #[serde(default)]
    set: Option<Node>,
    /// Sweep axes, combined as a product in this order (the last varies fastest).
    #[serde(default)]
    axes: Vec<Spanned<AxisSpec>>,
    /// Replicate seeds (the configuration's `seed`), a last axis named `seedN`.
    #[serde(default)]
    seeds: Option<Vec<Spanned<u64>>>,
}

/// One axis: `key` with `values`, or a `zip` of such axes, or named `cases`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AxisSpec {
    /// A dotted configuration key, e.g. `nozzle.size_m`.
    #[serde(default)]
    key: Option<Spanned<String>>,
    /// Its values (any YAML value the key takes: numbers, vectors, sections).
    #[serde(default)]
    values: Option<Spanned<Vec<Node>>>,
    /// Prefix of this axis in case names; default the last segment of the key;
    /// `""` leaves the axis out of the names.
    #[serde(default)]
    name: Option<String>,
    /// Axes of equal length varied together.
    #[serde(default)]
    zip: Option<Vec<Spanned<AxisSpec>>>,
    /// Named points, each setting any keys.
    #[serde(default)]
    cases: Option<Vec<Spanned<CaseSpec>>>,
}

/// A named point of a `cases` axis.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CaseSpec {
    /// The case's name (its part of the directory name).
    name: String,
    /// Configuration keys (dotted) and their values.
    #[serde(default)]
    set: Option<Node>,
}

/// One configuration key set by a case.
#[derive(Clone, Debug, PartialEq)]
pub struct Assignment {
    /// Dotted key.
    pub key: String,
    /// The value as YAML text (as a `--set` value).
    pub value_yaml: String,
    /// The value as one short line (tables, names).
    pub value_text: String,
    /// Line of the value in the study file.
    pub line: u64,
    /// Line of the key in the study file.
    pub key_line: u64,
}

impl Assignment {
    fn set_arg(&self) -> String {
        format!("{}={}", self.key, self.value_yaml)
    }
}

/// One case of a study: a point of the sweep.
#[derive(Clone, Debug)]
pub struct Case {
    /// Task index (0-based, the order of `study plan`; a job array's task id).
    pub index: usize,
    /// Directory name, from the parameters (`count5035-seed2`).
    pub name: String,
    /// The keys this case sets, in axis order.
    pub assignments: Vec<Assignment>,
    /// The resolved configuration (`output.dir` is the case directory).
    pub config: Config,
}

/// A loaded study: its cases and where they go.
#[derive(Clone, Debug)]
pub struct Study {
    /// The study file.
    pub path: PathBuf,
    /// Directory of case directories, samples and collected outputs.
    pub output_dir: PathBuf,
    /// Every case, in task order.
    pub cases: Vec<Case>,
    /// The swept keys, in axis order (the parameter columns of the table).
    pub keys: Vec<String>,
    /// The command line's `--set KEY=VALUE`s, over the file's `set` in every case.
    pub sets: Vec<String>,
}

impl Study {
    /// The directory of a case.
    pub fn case_dir(&self, case: &Case) -> PathBuf {
        self.output_dir.join(&case.name)
    }

    /// The command `sparge-pipe study ACTION` on this study as loaded (its `--set`s
    /// included), for messages that say what to run next.
    pub fn command(&self, action: &str) -> String {
        let mut words = vec![format!("sparge-pipe study {action} {}", self.path.display())];
        words.extend(self.sets.iter().map(|s| format!("--set {s}")));
        words.join(" ")
    }
}

/// A point of one axis: its part of the case name and the keys it sets.
#[derive(Clone, Debug, Default)]
struct Point {
    labels: Vec<String>,
    sets: Vec<Assignment>,
}

/// Reads and expands the study file at `path`, with the command line's `sets`
/// (`KEY=VALUE`, over the file's `set`; an axis key is refused).
pub fn load_study(path: &Path, sets: &[String]) -> Result<Study, ConfigError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|err| file_error(&name, None, None, format!("cannot read study file: {err}")))?;
    load_study_str(&text, path, sets)
}

/// Expands study text; `path` names it in messages and anchors a relative base path.
pub fn load_study_str(text: &str, path: &Path, sets: &[String]) -> Result<Study, ConfigError> {
    let name = path.display().to_string();
    let (file, tree): (StudyFile, Node) = parse_typed(&name, text)?;
    let base = base_source(&file, &tree, text, path)?;
    let mut axes: Vec<Vec<Point>> = Vec::new();
    let mut keys = Vec::new();
    let common = match file.set.as_ref().map(|n| &n.value) {
        None | Some(Value::Null) => Vec::new(),
        Some(Value::Map(entries)) => entries
            .iter()
            .map(|e| assignment(&e.key, &e.value, e.value.line.max(e.key_line), e.key_line))
            .collect(),
        Some(_) => {
            let line = tree.find("set").map(|e| e.key_line);
            return Err(file_error(
                &name,
                line,
                Some("set"),
                "expected a mapping of dotted keys to values",
            ));
        }
    };
    for axis in &file.axes {
        axes.push(axis_points(&name, axis, &mut keys)?);
    }
    if let Some(seeds) = &file.seeds {
        let line = tree.find("seeds").map(|e| e.key_line);
        if seeds.is_empty() {
            return Err(file_error(
                &name,
                line,
                Some("seeds"),
                "is empty: give at least one seed, e.g. [1, 2, 3]",
            ));
        }
        keys.push("seed".to_string());
        axes.push(
            seeds
                .iter()
                .map(|s| Point {
                    labels: vec![format!("seed{}", s.value)],
                    sets: vec![Assignment {
                        key: "seed".into(),
                        value_yaml: s.value.to_string(),
                        value_text: s.value.to_string(),
                        line: s.referenced.line(),
                        key_line: s.referenced.line(),
                    }],
                })
                .collect(),
        );
    }
    for arg in sets {
        if let Some(key) = keys.iter().find(|k| crate::config::set_writes(arg, k)) {
            return Err(ConfigError {
                origin: ErrorOrigin::Set { arg: arg.clone() },
                key: Some(key.clone()),
                value: None,
                message: format!(
                    "is an axis of {name}: every case sets its own; change the axis in the file"
                ),
            });
        }
    }
    let output_dir = PathBuf::from(file.output_dir.clone().unwrap_or_else(|| {
        format!(
            "out/{}",
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default()
        )
    }));
    let mut cases = Vec::new();
    for (index, point) in product(&axes).into_iter().enumerate() {
        let case_name = if point.labels.is_empty() {
            "base".to_string()
        } else {
            point.labels.join("-")
        };
        if let Some(other) = cases.iter().find(|c: &&Case| c.name == case_name) {
            let line = point.sets.first().map(|a| a.line);
            return Err(file_error(
                &name,
                line,
                None,
                format!(
                    "cases {} and {index} are both named `{case_name}`: give the axes names that tell them apart",
                    other.index
                ),
            ));
        }
        let mut overrides: Vec<String> = common.iter().map(Assignment::set_arg).collect();
        overrides.extend(sets.iter().cloned());
        overrides.extend(point.sets.iter().map(Assignment::set_arg));
        let dir = output_dir.join(&case_name);
        overrides.push(format!(
            "output.dir='{}'",
            dir.display().to_string().replace('\'', "''")
        ));
        let blamed: Vec<Assignment> = common.iter().chain(&point.sets).cloned().collect();
        let config = base
            .load(&overrides)
            .map_err(|e| blame_assignment(e, &name, &blamed, sets))?;
        cases.push(Case {
            index,
            name: case_name,
            assignments: point.sets,
            config,
        });
    }
    Ok(Study {
        path: path.to_path_buf(),
        output_dir,
        cases,
        keys,
        sets: sets.to_vec(),
    })
}

/// The base configuration's text and where its lines are.
struct BaseSource {
    source: ConfigSource,
    /// Inline: the study file's name and the line before the base's first.
    inline: Option<(String, u64)>,
}

impl BaseSource {
    fn load(&self, overrides: &[String]) -> Result<Config, ConfigError> {
        let mut source = self.source.clone();
        source.overrides = overrides.to_vec();
        source.load().map_err(|mut e| {
            if let (Some((study, offset)), ErrorOrigin::File { source_name, line }) =
                (&self.inline, &mut e.origin)
            {
                *source_name = study.clone();
                *line = line.map(|l| l + offset);
            }
            e
        })
    }
}

fn base_source(file: &StudyFile, tree: &Node, text: &str, path: &Path) -> Result<BaseSource, ConfigError> {
    let name = path.display().to_string();
    let base_line = tree.find("base").map(|e| e.key_line);
    match &file.base.value {
        Value::Str(rel) => {
            let base_path = path.parent().unwrap_or(Path::new("")).join(rel);
            let base_text = std::fs::read_to_string(&base_path).map_err(|err| {
                file_error(
                    &name,
                    base_line,
                    Some("base"),
                    format!("cannot read {}: {err}", base_path.display()),
                )
            })?;
            Ok(BaseSource {
                source: ConfigSource::new(&base_path.display().to_string(), &base_text, &[]),
                inline: None,
            })
        }
        Value::Map(_) | Value::Null => {
            // The block under `base:`, dedented, so that its errors keep their lines.
            let start = base_line.unwrap_or(0) as usize;
            let lines: Vec<&str> = text
                .lines()
                .skip(start)
                .take_while(|l| {
                    l.trim().is_empty() || l.starts_with([' ', '\t']) || l.trim_start().starts_with('#')
                })
                .collect();
            let indent = lines
                .iter()
                .filter(|l| !l.trim().is_empty())
                .map(|l| l.len() - l.trim_start().len())
                .min()
                .unwrap_or(0);
            let block: String = lines
                .iter()
                .map(|l| format!("{}\n", l.get(indent..).unwrap_or("")))
                .collect();
            let (body, offset) = if block.trim().is_empty() {
                (node_yaml(&file.base), None)
            } else {
                (block, Some(start as u64))
            };
            Ok(BaseSource {
                source: ConfigSource::new(&format!("{name} (base)"), &body, &[]),
                inline: offset.map(|o| (name.clone(), o)),
            })
        }
        _ => Err(file_error(
            &name,
            base_line,
            Some("base"),
            "expected a pipeline file's path or a mapping of configuration keys",
        )),
    }
}

/// The points of one axis; pushes the keys it sets onto `keys`.
fn axis_points(
    study: &str,
    axis: &Spanned<AxisSpec>,
    keys: &mut Vec<String>,
) -> Result<Vec<Point>, ConfigError> {
    let line = axis.referenced.line();
    let a = &axis.value;
    let kinds = [
        a.key.is_some() || a.values.is_some(),
        a.zip.is_some(),
        a.cases.is_some(),
    ];
    if kinds.iter().filter(|&&k| k).count() != 1 {
        return Err(file_error(
            study,
            Some(line),
            None,
            "an axis is `key` with `values`, or `zip: [axes]`, or `cases: [{name, set}]`, exactly one of them",
        ));
    }
    if let Some(members) = &a.zip {
        if members.is_empty() {
            return Err(file_error(
                study,
                Some(line),
                Some("zip"),
                "is empty: list the axes to vary together",
            ));
        }
        let mut columns = Vec::new();
        for m in members {
            if m.value.zip.is_some() || m.value.cases.is_some() {
                return Err(file_error(
                    study,
                    Some(m.referenced.line()),
                    None,
                    "a zip member is `key` with `values`",
                ));
            }
            columns.push(axis_points(study, m, keys)?);
        }
        let n = columns[0].len();
        if let Some((i, c)) = columns.iter().enumerate().find(|(_, c)| c.len() != n) {
            return Err(file_error(
                study,
                Some(members[i].referenced.line()),
                Some("values"),
                format!(
                    "a zip needs lists of one length: {} values here, {n} in the first member",
                    c.len()
                ),
            ));
        }
        return Ok((0..n)
            .map(|k| {
                let mut p = Point::default();
                for c in &columns {
                    p.labels.extend(c[k].labels.iter().cloned());
                    p.sets.extend(c[k].sets.iter().cloned());
                }
                p
            })
            .collect());
    }
    if let Some(cases) = &a.cases {
        if cases.is_empty() {
            return Err(file_error(
                study,
                Some(line),
                Some("cases"),
                "is empty: give at least one named case",
            ));
        }
        let mut points = Vec::new();
        for c in cases {
            let mut sets = Vec::new();
            match c.value.set.as_ref().map(|n| &n.value) {
                None | Some(Value::Null) => {}
                Some(Value::Map(entries)) => {
                    for e in entries {
                        if !keys.contains(&e.key) {
                            keys.push(e.key.clone());
                        }
                        sets.push(assignment(&e.key, &e.value, e.key_line, e.key_line));
                    }
                }
                Some(_) => return Err(file_error(
                    study,
                    Some(c.referenced.line()),
                    Some("set"),
                    "expected a mapping of dotted keys to values, e.g. {nozzle.size_m: [0.02, 0.02, 0.01]}",
                )),
            }
            points.push(Point {
                labels: vec![sanitize(&c.value.name)],
                sets,
            });
        }
        return Ok(points);
    }
    let (Some(key), Some(values)) = (&a.key, &a.values) else {
        return Err(file_error(
            study,
            Some(line),
            None,
            "an axis needs both `key` and `values`",
        ));
    };
    if values.value.is_empty() {
        return Err(file_error(
            study,
            Some(values.referenced.line()),
            Some(&key.value),
            "the axis has no values: give at least one",
        ));
    }
    let label = a
        .name
        .clone()
        .unwrap_or_else(|| key.value.rsplit('.').next().unwrap_or(&key.value).to_string());
    if !keys.contains(&key.value) {
        keys.push(key.value.clone());
    }
    Ok(values
        .value
        .iter()
        .map(|v| {
            let line = if v.line > 0 { v.line } else { key.referenced.line() };
            let set = assignment(&key.value, v, line, key.referenced.line());
            Point {
                labels: if label.is_empty() {
                    vec![]
                } else {
                    vec![sanitize(&format!("{label}{}", set.value_text))]
                },
                sets: vec![set],
            }
        })
        .collect())
}

fn assignment(key: &str, value: &Node, line: u64, key_line: u64) -> Assignment {
    Assignment {
        key: key.to_string(),
        value_yaml: node_yaml(value),
        value_text: short_text(value),
        line,
        key_line,
    }
}

/// A value as one short line: scalars as written, lists joined by `x`, sections
/// by `_`.
fn short_text(node: &Node) -> String {
    match &node.value {
        Value::Seq(items) => items.iter().map(short_text).collect::<Vec<_>>().join("x"),
        Value::Map(entries) => entries
            .iter()
            .map(|e| format!("{}{}", e.key, short_text(&e.value)))
            .collect::<Vec<_>>()
            .join("_"),
        _ => node.scalar_text().unwrap_or_default(),
    }
}

/// A name safe as a directory name: letters, digits, `.`, `_`, `-`; anything else `_`.
fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-') {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Every combination of one point per axis, the last axis fastest.
fn product(axes: &[Vec<Point>]) -> Vec<Point> {
    let mut out = vec![Point::default()];
    for axis in axes {
        let mut next = Vec::with_capacity(out.len() * axis.len());
        for p in &out {
            for q in axis {
                let mut r = p.clone();
                r.labels.extend(q.labels.iter().cloned());
                r.sets.extend(q.sets.iter().cloned());
                next.push(r);
            }
        }
        out = next;
    }
    out
}

/// A configuration error caused by a case's assignment, moved to its line in the
/// study file.
fn blame_assignment(
    mut e: ConfigError,
    study: &str,
    sets: &[Assignment],
    command_line: &[String],
) -> ConfigError {
    if let ErrorOrigin::Set { arg } = &e.origin {
        if command_line.contains(arg) {
            return e;
        }
        let culprit = sets.iter().find(|a| &a.set_arg() == arg);
        // A key the configuration lacks is the key's fault, a bad value the value's.
        let key_fault =
            e.message.starts_with("unknown field") || e.message.contains("is a value, not a section");
        e.origin = ErrorOrigin::File {
            source_name: study.to_string(),
            line: culprit.map(|a| if key_fault { a.key_line } else { a.line }),
        };
        if let (Some(a), None) = (culprit, &e.key) {
            e.key = Some(a.key.clone());
        }
        if let Some(a) = culprit {
            if e.value.is_some() {
                e.value = Some(a.value_text.clone());
            }
        }
    }
    e
}

fn file_error(study: &str, line: Option<u64>, key: Option<&str>, message: impl Into<String>) -> ConfigError {
    ConfigError {
        origin: ErrorOrigin::File {
            source_name: study.to_string(),
            line,
        },
        key: key.map(str::to_string),
        value: None,
        message: message.into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::PackAmount;

    const BASE: &str = "\
base:
  soil:
    size: {kind: monosize, radius_m: 0.005}
  pack:
    amount: {count: 100}
  output:
    stages: [pack, settle, sparge]
output_dir: out/s
";

    fn study(axes: &str) -> Result<Study, ConfigError> {
        load_study_str(&format!("{BASE}{axes}"), Path::new("s.yaml"), &[])
    }

    fn names(s: &Study) -> Vec<&str> {
        s.cases.iter().map(|c| c.name.as_str()).collect()
    }

    #[test]
    fn axes_combine_as_a_product_the_last_fastest_then_seeds() {
        let s = study(
            "axes:\n  - {key: pack.amount.count, values: [100, 200], name: n}\n  - key: nozzle.size_m\n    name: noz\n    values: [[0.01, 0.01, 0.01], [0.02, 0.02, 0.01]]\nseeds: [1, 2]\n",
        )
        .unwrap();
        assert_eq!(s.cases.len(), 8);
        assert_eq!(s.cases[0].name, "n100-noz0.01x0.01x0.01-seed1");
        assert_eq!(s.cases[1].name, "n100-noz0.01x0.01x0.01-seed2");
        assert_eq!(s.cases[2].name, "n100-noz0.02x0.02x0.01-seed1");
        assert_eq!(s.cases[7].name, "n200-noz0.02x0.02x0.01-seed2");
        let c = &s.cases[7];
        assert_eq!(c.index, 7);
        assert_eq!(c.config.pack.amount, PackAmount::Count(200));
        assert_eq!(c.config.nozzle.size_m, [0.02, 0.02, 0.01]);
        assert_eq!(c.config.seed, 2);
        assert_eq!(c.config.output.dir, "out/s/n200-noz0.02x0.02x0.01-seed2");
        assert_eq!(s.keys, ["pack.amount.count", "nozzle.size_m", "seed"]);
    }

    #[test]
    fn a_zip_varies_its_members_together_and_named_cases_set_any_keys() {
        let s = study(
            "axes:
  - zip:
      - {key: pack.amount.count, values: [6074, 5035], name: n}
      - {key: settle.ratio_limit, values: [1.0e-4, 1.0e-5], name: ''}
  - cases:
      - {name: small, set: {bubble.size.radius_m: 0.001}}
      - name: wide
        set:
          nozzle.size_m: [0.03, 0.01, 0.01]
          sparge.max_time_s: 0.2
",
        )
        .unwrap();
        assert_eq!(
            names(&s),
            ["n6074-small", "n6074-wide", "n5035-small", "n5035-wide"]
        );
        assert_eq!(s.cases[2].config.settle.ratio_limit, 1e-5);
        assert_eq!(s.cases[3].config.nozzle.size_m, [0.03, 0.01, 0.01]);
        assert_eq!(s.cases[3].config.sparge.max_time_s, 0.2);
        assert_eq!(s.cases[0].config.bubble.size.max_radius_m(), 0.001);
    }

    #[test]
    fn a_study_level_set_applies_to_every_case_and_names_none() {
        let s = study("set:\n  sparge.max_time_s: 0.2\naxes:\n  - {key: seed, values: [1, 2]}\n").unwrap();
        assert_eq!(names(&s), ["seed1", "seed2"]);
        assert!(s.cases.iter().all(|c| c.config.sparge.max_time_s == 0.2));
        assert_eq!(s.keys, ["seed"]);
        let e = study("set:\n  sparge.max_time_s: -1\n").unwrap_err();
        let e = e.to_string();
        assert!(e.starts_with("s.yaml:10: sparge.max_time_s = -1"), "{e}");
    }

    #[test]
    fn a_command_line_set_goes_over_the_file_in_every_case_but_not_over_an_axis() {
        let text =
            format!("{BASE}set:\n  sparge.max_time_s: 0.2\naxes:\n  - {{key: seed, values: [1, 2]}}\n");
        let sets = ["sparge.max_time_s=0.3".to_string()];
        let s = load_study_str(&text, Path::new("s.yaml"), &sets).unwrap();
        assert!(s.cases.iter().all(|c| c.config.sparge.max_time_s == 0.3));
        assert_eq!(
            s.command("run"),
            "sparge-pipe study run s.yaml --set sparge.max_time_s=0.3"
        );
        let e = load_study_str(&text, Path::new("s.yaml"), &["seed=3".to_string()]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "--set seed=3: seed: is an axis of s.yaml: every case sets its own; change the axis in the file"
        );
        // The axis key under its old name, or a section holding it, is the axis too.
        let nozzle = format!("{BASE}axes:\n  - {{key: nozzle.size_m, values: [[0.01, 0.01, 0.01]]}}\n");
        for arg in [
            "sparge.nozzle_size_m=[0.02, 0.01, 0.01]",
            "nozzle={size_m: [0.02, 0.01, 0.01]}",
        ] {
            let e = load_study_str(&nozzle, Path::new("s.yaml"), &[arg.to_string()]).unwrap_err();
            assert_eq!(
                e.to_string(),
                format!("--set {arg}: nozzle.size_m: is an axis of s.yaml: every case sets its own; change the axis in the file")
            );
        }
        let e =
            load_study_str(&text, Path::new("s.yaml"), &["sparge.max_time_s=-1".to_string()]).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("--set sparge.max_time_s=-1: sparge.max_time_s"),
            "{e}"
        );
    }

    #[test]
    fn no_axes_is_one_case_and_a_base_may_be_a_file() {
        let s = study("").unwrap();
        assert_eq!(names(&s), ["base"]);
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("b.yaml"), "pack:\n  amount: {count: 7}\n").unwrap();
        let path = dir.path().join("st.yaml");
        std::fs::write(&path, "base: b.yaml\naxes:\n  - {key: seed, values: [3]}\n").unwrap();
        let s = load_study(&path, &[]).unwrap();
        assert_eq!(s.cases[0].config.pack.amount, PackAmount::Count(7));
        assert_eq!(s.output_dir, PathBuf::from("out/st"));
        assert_eq!(names(&s), ["seed3"]);
    }

    #[test]
    fn mistakes_name_the_study_file_line_and_key() {
        let err = |axes: &str| study(axes).unwrap_err().to_string();
        assert_eq!(
            err("axes:\n  - {key: pack.amount.count, values: []}\n"),
            "s.yaml:10: pack.amount.count: the axis has no values: give at least one"
        );
        let e = err("axes:\n  - key: sparge.nozzle_sise_m\n    values: [1]\n");
        assert!(
            e.starts_with("s.yaml:10: sparge.nozzle_sise_m: unknown field `nozzle_sise_m`"),
            "{e}"
        );
        let e = err("axes:\n  - {key: pack.amount.count, valeus: [1]}\n");
        assert!(
            e.starts_with("s.yaml:10: ") && e.contains("unknown field `valeus`"),
            "{e}"
        );
        let e = err("axes:\n  - {key: soil.size.radius_m.x, values: [1]}\n");
        assert!(e.starts_with("s.yaml:10: soil.size.radius_m.x: "), "{e}");
        let e = err("axes:\n  - key: soil.size.radius_m\n    values:\n      - 0.01\n      - -0.01\n");
        assert_eq!(e, "s.yaml:13: soil.size.radius_m = -0.01: must be > 0 (m)");
        let e = err("sedes: [1]\n");
        assert!(e.starts_with("s.yaml:9: sedes: unknown field `sedes`"), "{e}");
        let e = err("seeds: []\n");
        assert!(e.starts_with("s.yaml:9: seeds: is empty"), "{e}");
        let e = err("axes:\n  - {key: seed, values: [1, 1]}\n");
        assert!(e.contains("both named `seed1`"), "{e}");
        let e = load_study_str("base:\n  soil:\n    densty_kg_m3: 3\n", Path::new("s.yaml"), &[])
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("s.yaml:3: soil.densty_kg_m3: unknown field"), "{e}");
    }
}
