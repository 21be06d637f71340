//! Subcommands. Each file defines its clap `Args` and a `run` that calls the library.

mod analyze;
mod config;
mod inspect;
mod pack;
mod run;
mod settle;
mod sparge;
mod study;
mod values;

use anyhow::Context;
use clap::{Parser, Subcommand};

/// Discrete element simulation of air sparging in saturated granular soil.
#[derive(Debug, Parser)]
#[command(name = "sparge-pipe", version = concat!(env!("CARGO_PKG_VERSION"), " (", env!("SPARGE_PIPE_COMMIT"), ")"), about)]
pub struct Cli {
    /// Worker threads (default: all cores; the result does not depend on it).
    #[arg(long, global = true)]
    pub threads: Option<usize>,
    /// Seconds between plain progress lines on stderr when it is not a terminal
    /// (batch logs); the progress bar is used on a terminal.
    #[arg(long, global = true, default_value_t = sparge_pipe::stages::progress::DEFAULT_LOG_INTERVAL_S)]
    pub log_interval_s: f64,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Place the soil grains by random sequential addition.
    Pack(pack::PackArgs),
    /// Settle a packed sample under gravity in water to equilibrium.
    Settle(settle::SettleArgs),
    /// Inject bubbles into a settled sample and follow them to the surface.
    Sparge(sparge::SpargeArgs),
    /// Run every stage of a pipeline file (skipping those up to date).
    Run(run::RunArgs),
    /// Summarise a checkpoint: stage, counts, time, measurements, provenance chain.
    Inspect(inspect::InspectArgs),
    /// Measure aeration angle, radius of influence and time behaviour of sparge results.
    Analyze(analyze::AnalyzeArgs),
    /// Show the configuration: `config defaults` prints every key, resolved, with its
    /// meaning, unit and default.
    Config(config::ConfigCmdArgs),
    /// A whole study from one file: plan, run (all cases or --task N), status, collect.
    Study(study::StudyArgs),
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    // The whole command runs inside the pool: the engine's parallel loops then
    // start on a worker thread instead of waking the pool from outside at every
    // call, which dominated the cost of a step for small scenes.
    sparge_pipe::stages::interrupt::install_handler()?;
    if !(cli.log_interval_s >= 0.0 && cli.log_interval_s.is_finite()) {
        anyhow::bail!(
            "--log-interval-s {}: expected a number of seconds >= 0",
            cli.log_interval_s
        );
    }
    sparge_pipe::stages::progress::set_log_interval(std::time::Duration::from_secs_f64(cli.log_interval_s));
    if let Some(value) = std::env::var_os("SPARGE_MIN_SHARE_WORK") {
        let items = value
            .to_str()
            .and_then(|v| v.parse::<usize>().ok())
            .filter(|&n| n >= 1);
        let items = items.with_context(|| {
            format!("SPARGE_MIN_SHARE_WORK = {value:?}: expected a whole number of items, at least 1")
        })?;
        sparge_pipe::engine::set_min_share_work(items);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(cli.threads.unwrap_or(0))
        .build()?;
    pool.install(|| dispatch(cli.command))
}

fn dispatch(command: Command) -> anyhow::Result<()> {
    match command {
        Command::Pack(args) => pack::run(args),
        Command::Settle(args) => settle::run(args),
        Command::Sparge(args) => sparge::run(args),
        Command::Run(args) => run::run(args),
        Command::Inspect(args) => inspect::run(args),
        Command::Analyze(args) => analyze::run(args),
        Command::Config(args) => config::run(args),
        Command::Study(args) => study::run(args),
    }
}

/// Where a command's configuration comes from.
#[derive(Debug, clap::Args)]
pub struct ConfigArgs {
    /// Scene/pipeline YAML file (see pipelines/).
    #[arg(short, long)]
    config: Option<std::path::PathBuf>,
    /// Override a key, e.g. --set soil.size.radius_m=0.01 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
}

impl ConfigArgs {
    /// The configuration for a stage reading `input`: the file if given, else the
    /// configuration stored in `input`; `--set` applies on top of either. `None`
    /// when neither a file nor an override was given (the stage uses the input's).
    pub fn load_over(&self, input: &std::path::Path) -> anyhow::Result<Option<sparge_pipe::config::Config>> {
        if self.config.is_some() {
            return Ok(Some(self.load()?));
        }
        if self.overrides.is_empty() {
            return Ok(None);
        }
        let stored = sparge_pipe::checkpoint::read(input)?;
        Ok(Some(sparge_pipe::config::load_str(
            &stored.config_yaml,
            &input.display().to_string(),
            &self.overrides,
        )?))
    }

    /// The validated configuration (defaults when no file is given).
    pub fn load(&self) -> anyhow::Result<sparge_pipe::config::Config> {
        Ok(match &self.config {
            Some(path) => sparge_pipe::config::load(path, &self.overrides)?,
            None => sparge_pipe::config::load_str("{}", "defaults", &self.overrides)?,
        })
    }
}

/// What the dynamic stages (settle, sparge) share on the command line: where the
/// configuration and the result come from and go, and when to pause.
#[derive(Debug, clap::Args)]
pub struct RunControl {
    #[command(flatten)]
    config: ConfigArgs,
    /// Output file (default: OUTPUT_DIR/STAGE.h5 of the configuration).
    #[arg(short, long)]
    output: Option<std::path::PathBuf>,
    /// Overwrite an existing output.
    #[arg(long)]
    force: bool,
    /// Pause at this step, writing the periodic checkpoint (continue with --resume).
    #[arg(long)]
    stop_at_step: Option<u64>,
    /// Pause after this many seconds of wall time, writing the periodic checkpoint.
    #[arg(long, value_parser = values::wall_time_s)]
    wall_time_limit_s: Option<f64>,
    /// Also print the wall time per phase and the throughput (BENCHMARKS.md).
    #[arg(long)]
    pub report_timers: bool,
}

impl RunControl {
    /// The stage options for `input` (or `--resume PERIODIC`); `what` names the
    /// expected input in messages, `file_name` is the default output's name.
    pub fn options(
        self,
        input: Option<std::path::PathBuf>,
        resume: Option<std::path::PathBuf>,
        what: &str,
        file_name: &str,
    ) -> anyhow::Result<sparge_pipe::stages::StageOptions> {
        let (input, resume) = match (input, resume) {
            (Some(i), None) => (i, false),
            (None, Some(r)) => (r, true),
            _ => anyhow::bail!("give the {what}, or --resume PERIODIC_CHECKPOINT"),
        };
        if resume && self.config.config.is_some() {
            anyhow::bail!("--resume continues with the checkpoint's own configuration; drop --config (--set may change its stop criteria)");
        }
        let config = self.config.load_over(&input)?;
        let output = match self.output {
            Some(o) => o,
            None => match &config {
                Some(c) => std::path::PathBuf::from(&c.output.dir).join(file_name),
                None => input.with_file_name(file_name),
            },
        };
        Ok(sparge_pipe::stages::StageOptions {
            input,
            resume,
            config,
            output,
            force: self.force,
            stop_at_step: self.stop_at_step,
            wall_time_limit: self.wall_time_limit_s.map(std::time::Duration::from_secs_f64),
        })
    }
}

/// Prints how a settle or sparge run ended: its summary, or how to continue it
/// when paused; then, with `--report-timers`, where its wall time went. A paused
/// run ends the command with [`Paused`](sparge_pipe::stages::Paused) (exit
/// status 75).
pub fn print_end<R>(
    stage: &str,
    end: sparge_pipe::stages::StageEnd<R>,
    describe: fn(&R) -> String,
    report_timers: bool,
    describe_timers: fn(&R) -> String,
) -> anyhow::Result<()> {
    let (report, paused) = match end {
        sparge_pipe::stages::StageEnd::Finished(report) => {
            println!("{}", describe(&report));
            (report, None)
        }
        sparge_pipe::stages::StageEnd::Paused {
            step,
            periodic,
            report,
        } => {
            println!(
                "paused at step {step}; continue with: sparge-pipe {stage} --resume {}",
                periodic.display()
            );
            (report, Some((step, periodic)))
        }
    };
    if report_timers {
        println!("{}", describe_timers(&report));
    }
    match paused {
        Some((step, periodic)) => Err(sparge_pipe::stages::Paused(format!(
            "{stage} paused at step {step} with {}",
            periodic.display()
        ))
        .into()),
        None => Ok(()),
    }
}

/// The engine's phases of a `--report-timers` line: time and share of `wall_s`
/// per phase, list builds, and the candidate and touching pairs at the end.
pub fn describe_phases(t: &sparge_pipe::engine::PhaseTimers, wall_s: f64) -> String {
    let (n, c, i) = (
        t.neighbour.as_secs_f64(),
        t.contacts.as_secs_f64(),
        t.integration.as_secs_f64(),
    );
    let pct = |x: f64| 100.0 * x / wall_s;
    format!(
        "neighbour {n:.2} s ({:.1} %, {} builds, {} re-listings, skin {:.3} mm at the end), contacts {c:.2} s ({:.1} %; {} candidate pairs, {} touching), \
         integration {i:.2} s ({:.1} %); threads at work: up to {}",
        pct(n),
        t.neighbour_builds,
        t.neighbour_relists,
        1e3 * t.skin_m,
        pct(c),
        t.candidate_pairs,
        t.touching_pairs,
        pct(i),
        t.most_shares,
    )
}
