//! Subcommands. Each file defines its clap `Args` and a `run` that calls the library.

mod analyze;
mod inspect;

use clap::{Parser, Subcommand};

/// Discrete element simulation of air sparging in saturated granular soil.
#[derive(Debug, Parser)]
#[command(name = "sparge-pipe", version, about)]
pub struct Cli {
    /// Worker threads (default: all cores; the result does not depend on it).
    #[arg(long, global = true)]
    pub threads: Option<usize>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Summarise a checkpoint: stage, counts, time, measurements, provenance chain.
    Inspect(inspect::InspectArgs),
    /// Measure aeration angle, radius of influence and time behaviour of sparge results.
    Analyze(analyze::AnalyzeArgs),
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    if let Some(n) = cli.threads {
        rayon::ThreadPoolBuilder::new().num_threads(n).build_global()?;
    }
    match cli.command {
        Command::Inspect(args) => inspect::run(args),
        Command::Analyze(args) => analyze::run(args),
    }
}
