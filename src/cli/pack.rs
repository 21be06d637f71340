//! `sparge-pipe pack`: random sequential addition of the soil into a checkpoint.

use super::ConfigArgs;
use sparge_pipe::stages::pack::pack_to_file;
use std::path::PathBuf;

/// Arguments of `pack`.
#[derive(Debug, clap::Args)]
pub struct PackArgs {
    #[command(flatten)]
    config: ConfigArgs,
    /// Output checkpoint (default: OUTPUT_DIR/pack.h5 of the configuration).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Overwrite an existing output.
    #[arg(long)]
    force: bool,
}

/// Runs `pack`.
pub fn run(args: PackArgs) -> anyhow::Result<()> {
    let config = args.config.load()?;
    let output = args
        .output
        .unwrap_or_else(|| PathBuf::from(&config.output.dir).join("pack.h5"));
    let outcome = pack_to_file(&config, &output, args.force)?;
    println!(
        "packed {} grains by random sequential addition into {} (region solid fraction {:.3}, seed {})",
        outcome.particles.len(),
        output.display(),
        outcome.solid_fraction,
        config.seed
    );
    Ok(())
}
