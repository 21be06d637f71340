//! The `analyze` stage: measures a sparge result as the study does (MODEL.md §6).
//!
//! Owns the pipeline read → time window → aeration angle → radius of influence →
//! outputs (tables, HDF5, figures) and the sweep over several results. Submodules:
//! `input` (the result schema), `timing` (rates, rise times, steady-state window),
//! `angle` (α), `roi` (radius of influence), `stats` (tests and fits), `output`
//! (CSV, HDF5, terminal summary), `plot` (figures), `sweep` (several results); keys
//! of a result's configuration are read through the configuration's own generic tree
//! (`config::Node`). To add a measure: a module computing a plain
//! result struct from [`SpargeResult`] and the window, a field in [`Analysis`], and
//! its rows in `output` (and a figure in `plot`). Definitions: `docs/ANALYZE.md`.

pub mod angle;
pub mod input;
pub mod limits;
pub mod output;
pub mod plot;
pub mod roi;
pub mod stats;
pub mod sweep;
pub mod timing;

pub use input::SpargeResult;

use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// All options of `analyze`. The default writes SVG too (as `run` does).
#[derive(Clone, Debug)]
pub struct AnalyzeOptions {
    /// Time behaviour and the statistics window.
    pub time: timing::TimeOptions,
    /// Aeration angle.
    pub angle: angle::AngleOptions,
    /// Radius of influence.
    pub roi: roi::RoiOptions,
    /// Also write SVG next to each PNG.
    pub svg: bool,
    /// Size, DPI and text size of the figures.
    pub figures: plot::FigureStyle,
}

impl Default for AnalyzeOptions {
    fn default() -> Self {
        AnalyzeOptions {
            time: Default::default(),
            angle: Default::default(),
            roi: Default::default(),
            svg: true,
            figures: Default::default(),
        }
    }
}

/// Everything measured on one result.
#[derive(Clone, Debug)]
pub struct Analysis {
    /// The input file.
    pub path: PathBuf,
    /// Time behaviour and window.
    pub time: timing::TimeResult,
    /// Aeration angle.
    pub angle: angle::AngleResult,
    /// Radius of influence.
    pub roi: roi::RoiResult,
    /// Exits in the whole file.
    pub vented_total: usize,
    /// Injected at the end of the run, from the counters (None: no counters).
    pub injected_total: Option<u64>,
    /// In the box at the end, from the counters.
    pub in_box_end: Option<u64>,
    /// Box size, m.
    pub box_m: [f64; 3],
    /// Nozzle centre, m.
    pub nozzle_center_m: [f64; 3],
    /// Nozzle size, m.
    pub nozzle_size_m: [f64; 3],
    /// Water surface height, m.
    pub surface_z_m: f64,
    /// Bed surface height, m (None: no soil in the file).
    pub bed_height_m: Option<f64>,
}

/// Measures one read result.
pub fn analyze(r: &SpargeResult, opt: &AnalyzeOptions) -> Analysis {
    let time = timing::analyze_time(r, &opt.time);
    let angle = angle::analyze_angle(r, &time.steady, &opt.angle);
    let roi = roi::analyze_roi(r, &time.steady, &opt.roi);
    Analysis {
        path: r.path.clone(),
        vented_total: r.exits.len(),
        injected_total: r.counters.injected.last().copied(),
        in_box_end: r.counters.in_box.last().copied(),
        box_m: r.box_m,
        nozzle_center_m: r.nozzle_center_m,
        nozzle_size_m: r.nozzle_size_m,
        surface_z_m: r.surface_z_m,
        bed_height_m: r.bed_height_m,
        time,
        angle,
        roi,
    }
}

/// Reads, measures and writes one result into `dir` (summary.csv, analysis.h5,
/// figures). Returns the analysis.
pub fn analyze_file(path: &Path, dir: &Path, opt: &AnalyzeOptions) -> Result<Analysis> {
    let r = SpargeResult::open(path)?;
    limits::check(&r, opt)?;
    let a = analyze(&r, opt);
    write_outputs(&a, dir, opt)?;
    Ok(a)
}

/// Writes every output of one analysis into `dir` (created if needed).
pub fn write_outputs(a: &Analysis, dir: &Path, opt: &AnalyzeOptions) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    output::write_summary_csv(a, &dir.join("summary.csv"))?;
    output::write_analysis_h5(a, &dir.join("analysis.h5"))?;
    plot::write_figures(a, dir, opt.svg, &opt.figures)?;
    Ok(())
}
