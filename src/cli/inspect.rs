//! `sparge-pipe inspect` (being written).

/// Arguments of `inspect`.
#[derive(Debug, clap::Args)]
pub struct InspectArgs {
    /// Input file(s).
    pub files: Vec<std::path::PathBuf>,
}

/// Runs `inspect`.
pub fn run(_args: InspectArgs) -> anyhow::Result<()> {
    anyhow::bail!("`inspect` is not implemented yet")
}
