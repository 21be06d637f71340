//! HDF5 checkpoints: the full persistent state of a stage, enough to continue
//! exactly, plus provenance. Layout documented for h5py users in `docs/CHECKPOINT.md`.
//!
//! Owns the `Checkpoint` type, its atomic write (temporary name, fsync, rename,
//! fsync of the directory), its read, and the file checksum used for provenance.

use crate::engine::{ContactState, State};
use crate::physics::contact_law::ContactModel;
use crate::physics::fluid::DragModel;
use crate::scene::Wall;
use std::collections::BTreeMap;

/// Layout version of the HDF5 file; bump on incompatible change.
pub const SCHEMA_VERSION: u32 = 1;

/// The stage that wrote a checkpoint (attribute `stage`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// `pack`: the packed grains.
    Pack,
    /// `settle`: the settled sample.
    Settle,
    /// `sparge`: the soil and the bubbles, with the sparge record.
    Sparge,
}

impl Stage {
    /// The string stored in the `stage` attribute.
    pub fn as_str(self) -> &'static str {
        match self {
            Stage::Pack => "pack",
            Stage::Settle => "settle",
            Stage::Sparge => "sparge",
        }
    }
    /// Inverse of [`Stage::as_str`].
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "pack" => Some(Stage::Pack),
            "settle" => Some(Stage::Settle),
            "sparge" => Some(Stage::Sparge),
            _ => None,
        }
    }
}

impl std::fmt::Display for Stage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Whether a checkpoint is the stage's final result.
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
    /// Each resume that continued it: "version: command line", oldest first.
    pub resumed_by: Vec<String>,
    /// When the run started (its first invocation), UTC ISO 8601
    /// (`2026-12-15T17:20:11Z`); `None` in files written before it was recorded.
    pub run_started_utc: Option<String>,
    /// Host name of the machine of the latest invocation (`None`: older file).
    pub host: Option<String>,
    /// Worker threads of the latest invocation (`None`: older file).
    pub threads: Option<u64>,
    /// Wall time of the run's invocations before this one, s (as read from a
    /// file: all of it up to that checkpoint). The writer records this plus the
    /// time since `invocation_started`.
    pub wall_time_s: Option<f64>,
    /// When this invocation started; not stored (workspace, not state).
    pub invocation_started: Option<std::time::Instant>,
}

impl Provenance {
    /// The recorded parent as a path, a relative one taken against the directory of
    /// `child`, the checkpoint it was read from.
    pub fn parent_from(&self, child: &Path) -> Option<PathBuf> {
        let recorded = Path::new(self.parent_path.as_deref()?);
        Some(match child.parent() {
            Some(dir) if !recorded.is_absolute() => dir.join(recorded),
            _ => recorded.to_path_buf(),
        })
    }

    /// The wall time to record in a checkpoint written now, s: earlier
    /// invocations plus this one so far (`None` when neither is known).
    pub fn wall_time_now_s(&self) -> Option<f64> {
        match (self.wall_time_s, self.invocation_started) {
            (None, None) => None,
            (before, started) => {
                Some(before.unwrap_or(0.0) + started.map_or(0.0, |s| s.elapsed().as_secs_f64()))
            }
        }
    }
}

/// The unit of a measurement, from the suffix of its name (the convention of the
/// whole file): `_m_s` m/s, `_m` m, `_s` s, `_deg` deg, `_kg` kg, `_pa` Pa,
/// anything else `1` (ratios, fractions, counts, yes/no).
pub fn measurement_unit(name: &str) -> &'static str {
    const SUFFIXES: [(&str, &str); 6] = [
        ("_m_s", "m/s"),
        ("_m", "m"),
        ("_s", "s"),
        ("_deg", "deg"),
        ("_kg", "kg"),
        ("_pa", "Pa"),
    ];
    SUFFIXES
        .iter()
        .find(|(suffix, _)| name.ends_with(suffix))
        .map_or("1", |(_, unit)| unit)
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

/// The models a checkpoint was made with (root attributes `contact_model` and
/// `drag_model`; files written before they were recorded read as the defaults, the
/// only models there were). Its contact history has the contact model's layout.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Models {
    /// `contacts.model`.
    pub contact: ContactModel,
    /// `water.drag`.
    pub drag: DragModel,
}

impl Models {
    /// The models of a configuration.
    pub fn of(config: &crate::config::Config) -> Self {
        Models {
            contact: config.contacts.model,
            drag: config.water.drag,
        }
    }
}

/// A whole checkpoint.
#[derive(Clone, Debug, PartialEq)]
pub struct Checkpoint {
    /// The stage that wrote it.
    pub stage: Stage,
    /// Final result or periodic.
    pub status: Status,
    /// The fully resolved configuration, as YAML.
    pub config_yaml: String,
    /// The contact and drag models of that configuration.
    pub models: Models,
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

mod attribute;
pub mod checksum;
mod layout;
pub mod lock;
mod probe;
/// Reads are probed in a child process only once the program asks (`probe::enable`).
pub use probe::enable as enable_crash_probe;
pub use probe::STALL_ENV;
mod read;
pub mod settle_state;
pub mod space;
pub mod sparge_layout;
mod summary;
pub mod validate;
pub mod verify;
mod write;

pub use read::{read, read_with_digests};
pub use settle_state::{SettlePhase, SettleProgress};

/// Reads every attribute and string dataset of the HDF5 file at `path` first in a
/// child process (before `analyze` reads a sparge result): an error naming the
/// object when libhdf5 crashes on it (see `probe.rs`), else `Ok`. The numeric
/// datasets are left to the caller's one pass.
pub fn probe_file(path: &Path) -> Result<(), CheckpointError> {
    probe::probe(path, || probe::read_everything(path, false))
}
pub use summary::summary;
/// Dataset and attribute writers for the stages' extra groups (same conventions:
/// chunked and compressed when large, a `units` attribute).
pub(crate) use write::{dataset, scalar_attr, str_attr, vec3_dataset};
pub use write::{write, write_with, write_with_held, Stamp};

use std::path::{Path, PathBuf};

/// Path of the periodic checkpoint written beside `output` (`NAME.periodic.h5`).
pub fn periodic_path(output: &Path) -> PathBuf {
    let stem = output
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    output.with_file_name(format!("{stem}.periodic.h5"))
}

impl Status {
    /// The string stored in the `status` attribute.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Final => "final",
            Status::Periodic => "periodic",
        }
    }
    /// Inverse of [`Status::as_str`].
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "final" => Some(Status::Final),
            "periodic" => Some(Status::Periodic),
            _ => None,
        }
    }
}

/// Why a checkpoint could not be written, read or summarised. Every variant names
/// the file concerned; messages include their cause, so that one line (as in the
/// summary of a broken parent) says everything.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// The output exists and overwriting was not asked for.
    #[error("{}: already exists; pass --force to overwrite it", path.display())]
    Exists {
        /// The output path.
        path: PathBuf,
    },
    /// The checkpoint holds a NaN or infinite value; nothing was written.
    #[error("{}: refusing to write a checkpoint holding a non-finite value: {what}", path.display())]
    NonFinite {
        /// The output path.
        path: PathBuf,
        /// Which value (field, particle id or contact).
        what: String,
    },
    /// The data is inconsistent (array lengths, unsorted ids, unknown codes).
    #[error("{}: invalid checkpoint: {what}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        what: String,
    },
    /// The file is HDF5 (or not even that) but not a sparge-pipe checkpoint.
    #[error("{}: not a sparge-pipe checkpoint: {reason}", path.display())]
    NotCheckpoint {
        /// The file.
        path: PathBuf,
        /// Why it was not recognised.
        reason: String,
    },
    /// A checkpoint of another layout version.
    #[error(
        "{}: checkpoint schema version {found}, but this sparge-pipe reads version {expected}; \
         use the sparge-pipe version that wrote it",
        path.display()
    )]
    SchemaVersion {
        /// The file.
        path: PathBuf,
        /// Version in the file.
        found: u64,
        /// Version this program reads ([`SCHEMA_VERSION`]).
        expected: u32,
    },
    /// The file system is full (or nearly): nothing was written under the real
    /// name, the temporary file is removed.
    #[error(
        "no space left on {device} writing {}: {free} bytes free, needs {needed}; the last good checkpoint is \
         {last_good}",
        path.display()
    )]
    NoSpace {
        /// The file being written.
        path: PathBuf,
        /// Device and mount point.
        device: String,
        /// Free bytes.
        free: u64,
        /// What the file needs: the estimate made before writing, or, when the
        /// disk filled during the write, more than the bytes it had reached.
        needed: space::Needed,
        /// The last complete checkpoint left.
        last_good: String,
    },
    /// A file-system operation failed.
    #[error("{}: {action}: {cause}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// What was being done.
        action: &'static str,
        /// The cause.
        cause: std::io::Error,
    },
    /// libhdf5 crashed reading the file (in a probe's child process): its HDF5
    /// structure is damaged.
    #[error(
        "{}: damaged HDF5 structure: libhdf5 crashed ({signal}) reading {object}; the file cannot be read \
         (restore it, or rerun the stage that wrote it)",
        path.display()
    )]
    Damaged {
        /// The file.
        path: PathBuf,
        /// The object being read (`/group/name`, `/group@attribute`).
        object: String,
        /// The signal that ended the reading.
        signal: String,
    },
    /// libhdf5 read one object of the file (in a probe's child process) for longer
    /// than the probe allows without finishing it: a damaged structure it loops on.
    #[error(
        "{}: damaged HDF5 structure: libhdf5 read {object} for {seconds} s without finishing (a loop in \
         damaged metadata); the file cannot be read (restore it, or rerun the stage that wrote it; \
         {STALL_ENV} sets the limit)",
        path.display()
    )]
    Stalled {
        /// The file.
        path: PathBuf,
        /// The object being read.
        object: String,
        /// The limit, s.
        seconds: u64,
    },
    /// The HDF5 library reported an error.
    #[error("{}: HDF5 error while {action}: {cause}", path.display())]
    Hdf5 {
        /// The file.
        path: PathBuf,
        /// What was being done.
        action: String,
        /// The cause.
        cause: hdf5::Error,
    },
}

/// SHA-256 of a file's bytes, as lower-case hex (for `provenance.parent_sha256`).
pub fn file_sha256(path: &Path) -> Result<String, CheckpointError> {
    use sha2::{Digest, Sha256};
    let io_err = |cause| CheckpointError::Io {
        path: path.to_path_buf(),
        action: "reading for checksum",
        cause,
    };
    let mut file = std::fs::File::open(path).map_err(io_err)?;
    let mut hasher = Sha256::new();
    std::io::copy(&mut file, &mut hasher).map_err(io_err)?;
    Ok(hasher.finalize().iter().map(|b| format!("{b:02x}")).collect())
}
