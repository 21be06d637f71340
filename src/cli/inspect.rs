//! `sparge-pipe inspect FILE [--config]`: prints the summary of a checkpoint (stage,
//! counts, time, measurements, provenance chain), or with `--config` its fully
//! resolved configuration, each key with its meaning and unit (as `config
//! defaults`). The summary itself is `checkpoint::summary`; this file only parses
//! the arguments.

use sparge_pipe::{checkpoint, config};
use std::path::PathBuf;

/// Arguments of `inspect`.
#[derive(Debug, clap::Args)]
pub struct InspectArgs {
    /// Checkpoint file (HDF5) to summarise.
    pub file: PathBuf,
    /// Print the file's resolved configuration instead, every key with its meaning.
    #[arg(long)]
    pub config: bool,
}

/// Runs `inspect`.
pub fn run(args: InspectArgs) -> anyhow::Result<()> {
    if args.config {
        let c = checkpoint::read(&args.file)?;
        print!("{}", config::annotate(&c.config_yaml).0);
    } else {
        print!("{}", checkpoint::summary(&args.file)?);
    }
    Ok(())
}
