//! `sparge-pipe inspect FILE [--config]`: prints the summary of a checkpoint (stage,
//! counts, time, measurements, provenance chain), or with `--config` its fully
//! resolved configuration, each key with its meaning and unit (as `config
//! defaults`); with `--verify`, checks a file or a whole directory of them
//! (`checkpoint::verify`) and exits 1 when one is bad or stale. The summary itself is `checkpoint::summary`; this file only parses
//! the arguments.

use sparge_pipe::{checkpoint, config};
use std::path::PathBuf;

/// Arguments of `inspect`.
#[derive(Debug, clap::Args)]
pub struct InspectArgs {
    /// Checkpoint file (HDF5) to summarise (with --verify: a file or a directory).
    pub file: PathBuf,
    /// Check the file, or every checkpoint under the directory: contents,
    /// checksum, parent; say what to rerun.
    #[arg(long, conflicts_with = "config")]
    pub verify: bool,
    /// Print the file's resolved configuration instead, every key with its meaning.
    #[arg(long)]
    pub config: bool,
}

/// Runs `inspect`.
pub fn run(args: InspectArgs) -> anyhow::Result<()> {
    if args.verify {
        let (report, ok) = checkpoint::verify::verify(&args.file);
        print!("{report}");
        if !ok {
            anyhow::bail!("{}: verification failed (see above)", args.file.display());
        }
        return Ok(());
    }
    if args.config {
        let c = checkpoint::read(&args.file)?;
        print!("{}", config::annotate(&c.config_yaml).0);
    } else {
        print!("{}", checkpoint::summary(&args.file)?);
    }
    Ok(())
}
