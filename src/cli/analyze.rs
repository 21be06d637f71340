//! `sparge-pipe analyze RESULT.h5 [MORE.h5 ...] -o DIR`: measures sparge results
//! (aeration angle, radius of influence, time behaviour) and writes tables, HDF5 and
//! figures; with several results, also the sweep table and plots. Definitions in
//! `docs/ANALYZE.md`.

use anyhow::{bail, Result};
use sparge_pipe::analyze::{self, sweep, AnalyzeOptions, SpargeResult};
use std::collections::BTreeSet;
use std::path::PathBuf;

/// Most planes for the aeration angle (`--planes`).
const MAX_PLANES: usize = 10_000;
/// Fewest and most time bins (`--rate-bins`): the steady-state test compares 4.
const MIN_RATE_BINS: usize = 4;
const MAX_RATE_BINS: usize = 100_000;
/// Most bootstrap replicates (`--bootstrap`).
const MAX_BOOTSTRAP: usize = 1_000_000;

/// Arguments of `analyze`.
#[derive(Debug, clap::Args)]
pub struct AnalyzeArgs {
    /// Sparge result file(s); several make a sweep.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Output directory (one subdirectory per file for a sweep).
    // `-o/--output` in every subcommand; the old `--out` is a hidden alias.
    #[arg(short = 'o', long = "output", alias = "out", value_name = "OUTPUT_DIR")]
    pub out: PathBuf,
    /// Share of passages the lateral extent contains (aeration angle).
    #[arg(long, default_value_t = 0.9)]
    pub share: f64,
    /// Start of the statistics window, s (default: where the exit rate levels off).
    #[arg(long)]
    pub steady_from_s: Option<f64>,
    /// Dotted config key swept across the files, e.g. pack.amount.porosity.
    #[arg(long)]
    pub sweep_key: Option<String>,
    /// Number of horizontal planes for the aeration angle.
    #[arg(long, default_value_t = 40)]
    pub planes: usize,
    /// Beam–cone transition height above the nozzle, m (default: fitted).
    #[arg(long)]
    pub beam_height_m: Option<f64>,
    /// Bootstrap replicates for the uncertainty of α.
    #[arg(long, default_value_t = 200)]
    pub bootstrap: usize,
    /// Seed of the bootstrap.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Time bins over the run for the exit rate and the steady-state test.
    #[arg(long, default_value_t = 20)]
    pub rate_bins: usize,
    /// Exit bin width along x, m.
    #[arg(long, default_value_t = 0.004)]
    pub bin_width_m: f64,
    /// Do not write SVG copies of the figures.
    #[arg(long)]
    pub no_svg: bool,
    /// Replace the outputs of an earlier analysis in OUTPUT_DIR.
    #[arg(long)]
    pub force: bool,
    /// Figure size in pixels, WIDTHxHEIGHT.
    #[arg(long, default_value = "900x600")]
    pub figure_size: String,
    /// Resolution recorded in the PNGs, dots per inch (how large they print).
    #[arg(long, default_value_t = 150)]
    pub dpi: u32,
    /// Factor on every text size of the figures.
    #[arg(long, default_value_t = 1.0)]
    pub font_scale: f64,
}

/// Runs `analyze`.
pub fn run(args: AnalyzeArgs) -> Result<()> {
    if !(args.share > 0.0 && args.share < 1.0) {
        bail!("--share must lie strictly between 0 and 1 (got {})", args.share);
    }
    if !(args.bin_width_m.is_finite() && args.bin_width_m > 0.0) {
        bail!("--bin-width-m must be positive (got {})", args.bin_width_m);
    }
    if !(1..=MAX_PLANES).contains(&args.planes) {
        bail!("--planes {}: expected 1 to {MAX_PLANES} planes", args.planes);
    }
    if !(MIN_RATE_BINS..=MAX_RATE_BINS).contains(&args.rate_bins) {
        bail!(
            "--rate-bins {}: expected {MIN_RATE_BINS} to {MAX_RATE_BINS} bins (the steady-state test needs {MIN_RATE_BINS})",
            args.rate_bins
        );
    }
    if args.bootstrap > MAX_BOOTSTRAP {
        bail!(
            "--bootstrap {}: expected at most {MAX_BOOTSTRAP} replicates",
            args.bootstrap
        );
    }
    if let Some(t) = args.steady_from_s {
        if !(t.is_finite() && t >= 0.0) {
            bail!("--steady-from-s {t}: expected a finite time >= 0 s");
        }
    }
    if let Some(h) = args.beam_height_m {
        if !(h.is_finite() && h >= 0.0) {
            bail!("--beam-height-m {h}: expected a finite height >= 0 m");
        }
    }
    refuse_earlier_analysis(&args)?;
    let figures = analyze::plot::FigureStyle {
        size_px: analyze::plot::FigureStyle::parse_size(&args.figure_size)?,
        dpi: args.dpi,
        font_scale: args.font_scale,
    }
    .validated()?;
    let mut opt = AnalyzeOptions {
        svg: !args.no_svg,
        figures,
        ..Default::default()
    };
    opt.angle.share = args.share;
    opt.angle.planes = args.planes.max(1);
    opt.angle.beam_height_m = args.beam_height_m;
    opt.angle.bootstrap = args.bootstrap;
    opt.angle.seed = args.seed;
    opt.time.steady_from_s = args.steady_from_s;
    opt.time.rate_bins = args.rate_bins.max(4);
    opt.roi.bin_width_m = args.bin_width_m;

    if args.files.len() == 1 {
        let a = analyze::analyze_file(&args.files[0], &args.out, &opt)?;
        print!("{}", analyze::output::terminal_summary(&a));
        println!("outputs in {}", args.out.display());
        return Ok(());
    }
    let mut used = BTreeSet::new();
    let mut entries = Vec::new();
    for (i, path) in args.files.iter().enumerate() {
        let r = SpargeResult::open(path)?;
        analyze::limits::check(&r, &opt)?;
        let param = match &args.sweep_key {
            Some(k) => sweep::sweep_value(&r, k)?,
            None => i as f64,
        };
        let stem = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("result")
            .to_string();
        let name = if used.insert(stem.clone()) {
            stem
        } else {
            format!("{stem}-{i}")
        };
        used.insert(name.clone());
        let a = analyze::analyze(&r, &opt);
        analyze::write_outputs(&a, &args.out.join(&name), &opt)?;
        print!("{}", analyze::output::terminal_summary(&a));
        entries.push(sweep::SweepEntry { param, analysis: a });
    }
    if args.sweep_key.is_some() {
        entries.sort_by(|a, b| a.param.total_cmp(&b.param));
    }
    sweep::write_sweep(
        &entries,
        args.sweep_key.as_deref(),
        &args.out,
        opt.svg,
        &opt.figures,
    )?;
    println!();
    print!("{}", sweep::terminal_table(&entries, args.sweep_key.as_deref()));
    println!("outputs in {}", args.out.display());
    Ok(())
}

/// An earlier analysis in the output directory (its summary, HDF5 file or sweep
/// table) is a result: replaced only with `--force`, as every stage's output is.
fn refuse_earlier_analysis(args: &AnalyzeArgs) -> Result<()> {
    if args.force {
        return Ok(());
    }
    let earlier = ["summary.csv", "analysis.h5", "sweep.csv"]
        .iter()
        .map(|name| args.out.join(name))
        .find(|path| path.exists());
    if let Some(path) = earlier {
        bail!(
            "{} holds an earlier analysis ({} exists); pass --force to replace it, or another --output",
            args.out.display(),
            path.display()
        );
    }
    Ok(())
}
