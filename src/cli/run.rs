//! `sparge-pipe run`: every stage of a pipeline file, skipping those up to date.

use super::ConfigArgs;
use sparge_pipe::stages::pipeline::{run_pipeline, StageRun};
use sparge_pipe::stages::Paused;
use std::path::PathBuf;

/// Arguments of `run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    #[command(flatten)]
    config: ConfigArgs,
    /// Output directory (default: output.dir of the pipeline).
    // `-o/--output` in every subcommand; the old `--output-dir` is a hidden alias.
    #[arg(short = 'o', long = "output", alias = "output-dir", value_name = "OUTPUT_DIR")]
    output_dir: Option<PathBuf>,
    /// Replace outputs that exist but are out of date (made from another
    /// configuration or parent); stages whose output is up to date are still skipped.
    #[arg(long)]
    force: bool,
}

/// Runs `run`. A paused stage ends it with [`Paused`] (exit status 75).
pub fn run(args: RunArgs) -> anyhow::Result<()> {
    let config = args.config.load()?;
    let dir = args
        .output_dir
        .unwrap_or_else(|| PathBuf::from(&config.output.dir));
    let runs = run_pipeline(&config, &dir, args.force, &mut |stage| match stage {
        StageRun::Ran {
            stage,
            output,
            summary,
        } => println!("{stage:?}: {summary}\n  -> {}", output.display()),
        StageRun::UpToDate { stage, output } => println!("{stage:?}: up to date, {}", output.display()),
        StageRun::Paused { stage, periodic } => {
            println!(
                "{stage:?}: paused; run the same command again to continue from {}",
                periodic.display()
            )
        }
    })?;
    if let Some(StageRun::Paused { stage, .. }) = runs.last() {
        return Err(Paused(format!(
            "{stage:?} paused; run the same command again to continue"
        ))
        .into());
    }
    Ok(())
}
