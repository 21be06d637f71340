//! `sparge-pipe analyze` (being written).

/// Arguments of `analyze`.
#[derive(Debug, clap::Args)]
pub struct AnalyzeArgs {
    /// Input file(s).
    pub files: Vec<std::path::PathBuf>,
}

/// Runs `analyze`.
pub fn run(_args: AnalyzeArgs) -> anyhow::Result<()> {
    anyhow::bail!("`analyze` is not implemented yet")
}
