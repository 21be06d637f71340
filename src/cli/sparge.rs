//! `sparge-pipe sparge`: inject bubbles into a settled sample.

use super::ConfigArgs;
use anyhow::bail;
use sparge_pipe::stages::sparge::{describe, sparge, SpargeEnd, SpargeOptions};
use std::path::PathBuf;
use std::time::Duration;

/// Arguments of `sparge`.
#[derive(Debug, clap::Args)]
pub struct SpargeArgs {
    /// The settled sample (a `settle` checkpoint; only read).
    input: Option<PathBuf>,
    #[command(flatten)]
    config: ConfigArgs,
    /// Continue this periodic sparge checkpoint (with its own configuration).
    #[arg(long, conflicts_with = "input")]
    resume: Option<PathBuf>,
    /// Output result (default: OUTPUT_DIR/sparge.h5 of the configuration).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Overwrite an existing output.
    #[arg(long)]
    force: bool,
    /// Pause at this step, writing the periodic checkpoint (continue with --resume).
    #[arg(long)]
    stop_at_step: Option<u64>,
    /// Pause after this many seconds of wall time, writing the periodic checkpoint.
    #[arg(long)]
    wall_time_limit_s: Option<f64>,
}

/// Runs `sparge`.
pub fn run(args: SpargeArgs) -> anyhow::Result<()> {
    let (input, resume) = match (args.input, args.resume) {
        (Some(i), None) => (i, false),
        (None, Some(r)) => (r, true),
        _ => bail!("give the settled sample to sparge, or --resume PERIODIC_CHECKPOINT"),
    };
    if resume && args.config.is_given() {
        bail!("--resume continues with the checkpoint's own configuration; drop --config/--set");
    }
    let config = if resume { None } else { args.config.load_over(&input)? };
    let output = match args.output {
        Some(o) => o,
        None => match &config {
            Some(c) => PathBuf::from(&c.output.dir).join("sparge.h5"),
            None => input.with_file_name("sparge.h5"),
        },
    };
    let options = SpargeOptions {
        input,
        resume,
        config,
        output,
        force: args.force,
        stop_at_step: args.stop_at_step,
        wall_time_limit: args.wall_time_limit_s.map(Duration::from_secs_f64),
    };
    match sparge(&options)? {
        SpargeEnd::Finished(report) => println!("{}", describe(&report)),
        SpargeEnd::Paused { step, periodic } => {
            println!("paused at step {step}; continue with: sparge-pipe sparge --resume {}", periodic.display())
        }
    }
    Ok(())
}
