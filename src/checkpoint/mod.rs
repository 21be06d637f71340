//! HDF5 checkpoints: the full persistent state of a stage, enough to continue
//! exactly, plus provenance. Layout documented for h5py users in `docs/CHECKPOINT.md`.
//!
//! Owns the `Checkpoint` type, its atomic write (temporary name, fsync, rename,
//! fsync of the directory), its read, and the file checksum used for provenance.

use crate::engine::{ContactState, State};
use crate::scene::Wall;
use std::collections::BTreeMap;

/// Layout version of the HDF5 file; bump on incompatible change.
pub const SCHEMA_VERSION: u32 = 1;

/// Which stage wrote a checkpoint, and whether it is the stage's final result.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// The stage finished; this is its result.
    Final,
    /// A periodic checkpoint of a stage still running (resumable).
    Periodic,
}

/// Where a checkpoint came from.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Provenance {
    /// `sparge-pipe` version that wrote the file.
    pub program_version: String,
    /// Seed of the configuration.
    pub seed: u64,
    /// Path of the parent checkpoint as given, if any.
    pub parent_path: Option<String>,
    /// SHA-256 (hex) of the parent checkpoint file, if any.
    pub parent_sha256: Option<String>,
    /// Stage of the parent checkpoint, if any.
    pub parent_stage: Option<String>,
    /// The command line that produced this file.
    pub command_line: String,
}

/// State of the value-stable random generator (ChaCha8Rng).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RngState {
    /// Seed the generator was created from.
    pub seed: u64,
    /// Stream number.
    pub stream: u64,
    /// Word position in the stream (how far it has advanced).
    pub word_pos: u128,
}

/// A whole checkpoint.
#[derive(Clone, Debug, PartialEq)]
pub struct Checkpoint {
    /// `pack`, `settle`, `sparge`.
    pub stage: String,
    /// Final result or periodic.
    pub status: Status,
    /// The fully resolved configuration, as YAML.
    pub config_yaml: String,
    /// Particles, step, time and time step.
    pub state: State,
    /// Contact history of touching contacts.
    pub contacts: ContactState,
    /// The walls of the scene.
    pub walls: Vec<Wall>,
    /// Generator state, where the stage draws random numbers.
    pub rng: Option<RngState>,
    /// Where it came from.
    pub provenance: Provenance,
    /// Named scalar results (porosity, bed height, …), documented in `docs/CHECKPOINT.md`.
    pub measurements: BTreeMap<String, f64>,
}
