//! `sparge-pipe inspect FILE`: prints the summary of a checkpoint (stage, counts,
//! time, measurements, provenance chain). The summary itself is
//! `checkpoint::summary`; this file only parses the argument.

use sparge_pipe::checkpoint;
use std::path::PathBuf;

/// Arguments of `inspect`.
#[derive(Debug, clap::Args)]
pub struct InspectArgs {
    /// Checkpoint file (HDF5) to summarise.
    pub file: PathBuf,
}

/// Runs `inspect`.
pub fn run(args: InspectArgs) -> anyhow::Result<()> {
    print!("{}", checkpoint::summary(&args.file)?);
    Ok(())
}
