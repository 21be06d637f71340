//! `study collect`: one table of every case, and the sweep figures.
//!
//! Owns `OUTPUT_DIR/collect/study.csv` (one row per case: task, name, state, the
//! swept parameters, then the settled sample's measurements, the sparge counts and
//! the analysis quantities of `analyze`'s summary, each number with its `_err`
//! column where it has one) and the figures against the measured porosity:
//! `analyze`'s sweep figures (`collect/sweep_*.png`) and the study's own, with
//! replicate means and the cases without a steady state marked (`figure`,
//! `collect/study_*.png`). A case without an output
//! leaves its columns empty. To add a column: a name in [`SAMPLE_COLUMNS`],
//! [`SPARGE_COLUMNS`] or [`ANALYSIS_COLUMNS`].
//!
//! What each case cost is a table of its own, `collect/cost.csv` ([`COST_COLUMNS`]):
//! the wall time its checkpoints record (the invocations that made each file's
//! state, resumes summed; a shared sample's in every case that uses it), the
//! simulated time and steps sparged, and the threads and host of the sparge's
//! latest invocation. Apart because it is not a result: `study.csv` is the same,
//! byte for byte, however the study was run.
//!
//! Cases made elsewhere (another machine, another cluster) come in as rows of that
//! place's collect ([`EarlierCollect`], `study collect --merge DIR`): a case not
//! done here takes its row from the first such table where it is done, so the
//! table and the study figures hold the whole study without its checkpoints;
//! `analyze`'s sweep figures, which need the exits, show the cases analysed here.
//! A case done here and there is compared, column by column (a reproduction).

use super::file::Study;
use super::run::{case_state, stage_outputs};
use crate::analyze::output::{csv_field, fmt_num, parse_csv, summary_rows, Value};
use crate::analyze::plot::FigureStyle;
use crate::analyze::sweep::{write_sweep, SweepEntry};
use crate::analyze::{analyze, AnalyzeOptions, SpargeResult};
use crate::checkpoint;
use crate::config::StageName;
use anyhow::{bail, Context};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Measurements of the settled sample, by their checkpoint names.
pub const SAMPLE_COLUMNS: &[&str] = &[
    "porosity",
    "bed_height_m",
    "coordination_number",
    "converged",
    "target_porosity",
    "target_setting",
];

/// Counts of the sparge result (MODEL.md §7), by their checkpoint names.
pub const SPARGE_COLUMNS: &[&str] = &[
    "requested",
    "injected",
    "dropped",
    "vented",
    "in_box",
    "removed_soil",
];

/// What a case cost, from its checkpoints: pack and settle wall time of its sample,
/// the sparge's wall time, simulated time and steps, its latest threads and host.
pub const COST_COLUMNS: &[&str] = &[
    "sample_wall_s",
    "sparge_wall_s",
    "sparge_time_s",
    "sparge_steps",
    "sparge_threads",
    "sparge_host",
];

/// Quantities of `analyze`'s summary (docs/ANALYZE.md), by their summary names.
pub const ANALYSIS_COLUMNS: &[&str] = &[
    "alpha_deg",
    "alpha_ci95_low_deg",
    "alpha_ci95_high_deg",
    "width_50pct_m",
    "width_80pct_m",
    "width_95pct_m",
    "x_sigma_m",
    "hist_normal_r2",
    "ks_p_value",
    "ad_p_value",
    "steady_reached",
];

/// What `collect` wrote.
#[derive(Clone, Debug)]
pub struct Collected {
    /// The table.
    pub table: PathBuf,
    /// The cost table (wall time per case).
    pub cost_table: PathBuf,
    /// Cases with a row of measurements (a settled sample at least).
    pub measured: usize,
    /// Cases with an analysed sparge result (in the figures), here or in a merged
    /// collect.
    pub analysed: usize,
    /// Of those, the rows taken from merged collects.
    pub merged: usize,
    /// Cases done here and in a merged collect: whether their rows agree.
    pub comparisons: Vec<String>,
}

/// One table cell per column name (empty: not measured).
type Cells = BTreeMap<String, String>;

/// Writes the study's table (and figures when some case has a sparge result),
/// taking the cases not done here from the collect directories `merge`.
pub fn collect(study: &Study, merge: &[PathBuf]) -> anyhow::Result<Collected> {
    let out = study.output_dir.join("collect");
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let mut header: Vec<String> = ["task", "case", "state"].iter().map(|s| s.to_string()).collect();
    header.extend(study.keys.iter().cloned());
    header.extend(SAMPLE_COLUMNS.iter().map(|s| s.to_string()));
    header.extend(SPARGE_COLUMNS.iter().map(|s| s.to_string()));
    for c in ANALYSIS_COLUMNS {
        header.push(c.to_string());
        if matches!(*c, "alpha_deg" | "x_sigma_m") {
            header.push(format!("{c}_err"));
        }
    }
    let mut lines = vec![csv_line(&header, |h| h)];
    // One row of cells per case for both tables: each writes only its own columns.
    let cost_header: Vec<&str> = ["task", "case", "state"]
        .iter()
        .chain(COST_COLUMNS)
        .copied()
        .collect();
    let mut cost_lines = vec![csv_line(&cost_header, |h| h)];
    let earlier = merge
        .iter()
        .map(|dir| EarlierCollect::read(dir, &header, &cost_header))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let (mut measured, mut merged, mut comparisons) = (0, 0, Vec::new());
    let (mut entries, mut points) = (Vec::new(), Vec::new());
    for case in &study.cases {
        let mut cells = Cells::new();
        cells.insert("task".into(), case.index.to_string());
        cells.insert("case".into(), case.name.clone());
        cells.insert("state".into(), case_state(study, case).as_str().into());
        for a in &case.assignments {
            cells.insert(a.key.clone(), a.value_text.clone());
        }
        let outputs = stage_outputs(study, case);
        let output = |stage: StageName| outputs.iter().find(|(s, _)| *s == stage).map(|(_, p)| p.clone());
        if let Some(settled) = output(StageName::Settle).filter(|p| p.exists()) {
            let c = read_checkpoint(&settled)?;
            put_numbers(&mut cells, &c.measurements, SAMPLE_COLUMNS);
            let packed = match output(StageName::Pack).filter(|p| p.exists()) {
                Some(p) => Some(read_checkpoint(&p)?),
                None => None,
            };
            let sample_wall_s = [Some(&c), packed.as_ref()]
                .into_iter()
                .flatten()
                .filter_map(|c| c.provenance.wall_time_s)
                .reduce(|a, b| a + b);
            if let Some(wall_s) = sample_wall_s {
                cells.insert("sample_wall_s".into(), fmt_num(wall_s));
            }
        }
        let mut analysed_here = false;
        if let Some(sparged) = output(StageName::Sparge).filter(|p| p.exists()) {
            let c = read_checkpoint(&sparged)?;
            put_numbers(&mut cells, &c.measurements, SPARGE_COLUMNS);
            let pv = &c.provenance;
            for (column, value) in [
                ("sparge_wall_s", pv.wall_time_s.map(fmt_num)),
                ("sparge_time_s", Some(fmt_num(c.state.time_s))),
                ("sparge_steps", Some(c.state.step.to_string())),
                ("sparge_threads", pv.threads.map(|t| t.to_string())),
                ("sparge_host", pv.host.clone()),
            ] {
                if let Some(value) = value {
                    cells.insert(column.into(), value);
                }
            }
            let r = SpargeResult::open(&sparged)?;
            let analysis = analyze(&r, &AnalyzeOptions::default());
            for row in summary_rows(&analysis) {
                if ANALYSIS_COLUMNS.contains(&row.key.as_str()) {
                    let text = match &row.value {
                        Value::Num(v) => fmt_num(*v),
                        Value::Missing => String::new(),
                        Value::Text(t) => t.clone(),
                    };
                    cells.insert(row.key.clone(), text);
                    if let Some(e) = row.err {
                        cells.insert(format!("{}_err", row.key), fmt_num(e));
                    }
                }
            }
            entries.push(SweepEntry {
                param: number(&cells, "porosity").unwrap_or(case.index as f64),
                analysis,
            });
            analysed_here = true;
        }
        let done_elsewhere = earlier
            .iter()
            .find_map(|t| t.done_row(&case.name).map(|row| (t, row)));
        if let Some((table, row)) = done_elsewhere {
            if analysed_here {
                comparisons.push(table.compare(&case.name, &cells, &header));
            } else {
                for a in &case.assignments {
                    let theirs = row.get(&a.key).map_or("", String::as_str);
                    if theirs != a.value_text {
                        bail!(
                            "{}: case {} has {} = {}, this study has {}: not a collect of this study",
                            table.study_csv.display(),
                            case.name,
                            a.key,
                            theirs,
                            a.value_text
                        );
                    }
                }
                cells = row.clone();
                cells.insert("task".into(), case.index.to_string());
                merged += 1;
            }
        }
        if cells.get("porosity").is_some_and(|p| !p.is_empty()) {
            measured += 1;
        }
        if analysed_here || cells.get("state").is_some_and(|s| s == "done") {
            if let Some(porosity) = number(&cells, "porosity") {
                points.push(super::figure::Point {
                    group: case
                        .assignments
                        .iter()
                        .filter(|a| a.key != "seed")
                        .map(|a| format!("{}={}", a.key, a.value_text))
                        .collect::<Vec<_>>()
                        .join(" "),
                    porosity,
                    alpha_deg: number(&cells, "alpha_deg"),
                    alpha_err_deg: number(&cells, "alpha_deg_err"),
                    width_50pct_m: number(&cells, "width_50pct_m"),
                    steady: cells.get("steady_reached").is_some_and(|s| s == "true"),
                });
            }
        }
        let cell = |h: &str| cells.get(h).map_or("", String::as_str);
        lines.push(csv_line(&header, cell));
        cost_lines.push(csv_line(&cost_header, cell));
    }
    let table = out.join("study.csv");
    super::sample::write_atomically(&table, &(lines.join("\n") + "\n"))?;
    let cost_table = out.join("cost.csv");
    super::sample::write_atomically(&cost_table, &(cost_lines.join("\n") + "\n"))?;
    let analysed = entries.len() + merged;
    if !entries.is_empty() {
        write_sweep(&entries, Some("porosity"), &out, false, &FigureStyle::default())?;
    }
    if !points.is_empty() {
        super::figure::write_figures(&points, &out)?;
    }
    Ok(Collected {
        table,
        cost_table,
        measured,
        analysed,
        merged,
        comparisons,
    })
}

/// The tables of an earlier collect of the same study, made elsewhere
/// (`DIR/study.csv`, and `DIR/cost.csv` where it exists): one map of cells per case.
pub struct EarlierCollect {
    study_csv: PathBuf,
    rows: BTreeMap<String, Cells>,
}

impl EarlierCollect {
    /// Reads `dir`'s tables; their columns must be this study's (`header`,
    /// `cost_header`), so a table of another study or program version is refused.
    fn read(dir: &Path, header: &[String], cost_header: &[&str]) -> anyhow::Result<Self> {
        let study_csv = dir.join("study.csv");
        let mut rows: BTreeMap<String, Cells> = BTreeMap::new();
        let header: Vec<&str> = header.iter().map(String::as_str).collect();
        for (path, columns) in [
            (study_csv.clone(), &header[..]),
            (dir.join("cost.csv"), cost_header),
        ] {
            if path != study_csv && !path.exists() {
                continue;
            }
            let text =
                std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
            let table = parse_csv(&text);
            let Some((head, body)) = table.split_first() else {
                bail!("{} is empty", path.display());
            };
            if let Some(i) = (0..head.len().max(columns.len()))
                .find(|&i| head.get(i).map(String::as_str) != columns.get(i).copied())
            {
                bail!(
                    "{}: column {} is {:?}, a collect of this study has {:?}: not a collect of this study (or of another program version)",
                    path.display(),
                    i + 1,
                    head.get(i).map_or("", String::as_str),
                    columns.get(i).copied().unwrap_or("")
                );
            }
            for (line, row) in body.iter().enumerate() {
                if row.len() != head.len() {
                    bail!(
                        "{}: line {}: {} fields, the header has {}",
                        path.display(),
                        line + 2,
                        row.len(),
                        head.len()
                    );
                }
                let cells = head.iter().cloned().zip(row.iter().cloned());
                rows.entry(row[1].clone()).or_default().extend(cells);
            }
        }
        Ok(EarlierCollect { study_csv, rows })
    }

    /// The row of `case` when it is done there.
    fn done_row(&self, case: &str) -> Option<&Cells> {
        self.rows
            .get(case)
            .filter(|c| c.get("state").is_some_and(|s| s == "done"))
    }

    /// One line saying whether `case`'s row here (`cells`) is the one there, and
    /// where not, in which of the study table's columns.
    fn compare(&self, case: &str, cells: &Cells, header: &[String]) -> String {
        let field = |c: &Cells, h: &str| c.get(h).map_or("", String::as_str).to_string();
        let theirs = &self.rows[case];
        let differing: Vec<&str> = header
            .iter()
            .filter(|h| field(cells, h) != field(theirs, h))
            .map(String::as_str)
            .collect();
        if differing.is_empty() {
            format!(
                "{case}: done here, the same row as in {}",
                self.study_csv.display()
            )
        } else {
            format!(
                "{case}: done here, the row here differs from {} in {} (the one here is kept)",
                self.study_csv.display(),
                differing.join(", ")
            )
        }
    }
}

/// A number of `cells` (`None` when empty or not one).
fn number(cells: &Cells, column: &str) -> Option<f64> {
    cells.get(column).and_then(|v| v.parse().ok())
}

/// One CSV line: `field` of each column, quoted where needed.
fn csv_line<'a, S: AsRef<str>>(columns: &'a [S], field: impl Fn(&'a str) -> &'a str) -> String {
    columns
        .iter()
        .map(|c| csv_field(field(c.as_ref())))
        .collect::<Vec<_>>()
        .join(",")
}

fn read_checkpoint(path: &Path) -> anyhow::Result<checkpoint::Checkpoint> {
    checkpoint::read(path).with_context(|| format!("reading {}", path.display()))
}

fn put_numbers(cells: &mut Cells, m: &BTreeMap<String, f64>, names: &[&str]) {
    for &n in names {
        if let Some(v) = m.get(n) {
            cells.insert(n.to_string(), fmt_num(*v));
        }
    }
}
