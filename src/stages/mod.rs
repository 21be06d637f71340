//! Pipeline stages, each thin over the shared engine: `pack` (RSA placement),
//! `settle` (gravity settling to equilibrium), `pipeline` (runs a whole pipeline
//! file, skipping stages that are up to date).
//!
//! Helpers shared by the stages live here: provenance of a child checkpoint and the
//! refusal to overwrite a result without `--force`.

pub mod pack;
pub mod pipeline;
pub mod settle;

use crate::checkpoint::{self, Checkpoint, Provenance};
use anyhow::{bail, Context};
use std::path::Path;

/// The program version recorded in checkpoints.
pub const PROGRAM_VERSION: &str = concat!("sparge-pipe ", env!("CARGO_PKG_VERSION"));

/// The command line of this process, for provenance.
pub fn command_line() -> String {
    std::env::args().collect::<Vec<_>>().join(" ")
}

/// Provenance of a checkpoint made from `parent` (read from `parent_path`).
pub fn child_provenance(seed: u64, parent_path: &Path, parent: &Checkpoint) -> anyhow::Result<Provenance> {
    Ok(Provenance {
        program_version: PROGRAM_VERSION.to_string(),
        seed,
        parent_path: Some(parent_path.display().to_string()),
        parent_sha256: Some(
            checkpoint::file_sha256(parent_path).with_context(|| format!("checksumming {}", parent_path.display()))?,
        ),
        parent_stage: Some(parent.stage.clone()),
        command_line: command_line(),
    })
}

/// Fails early, before any work, when `path` exists and `force` is not set.
pub fn refuse_overwrite(path: &Path, force: bool) -> anyhow::Result<()> {
    if path.exists() && !force {
        bail!("{} exists; pass --force to overwrite it", path.display());
    }
    Ok(())
}

/// Creates the parent directory of an output file.
pub fn create_parent_dir(path: &Path) -> anyhow::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    Ok(())
}
