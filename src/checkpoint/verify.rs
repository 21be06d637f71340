//! `sparge-pipe inspect --verify PATH|DIR`: checks checkpoint files, one or a
//! whole study directory (recursively), and says what to rerun.
//!
//! A file passes when it reads back (every shape and content rule of
//! [`super::validate`]) and its datasets give the stored checksum
//! ([`super::checksum`]); a file without a checksum (written before they were
//! recorded) passes with a notice. A file whose parent exists but no longer has
//! the SHA-256 it was made from is stale. HDF5 files that are not checkpoints
//! (`analysis.h5` of `analyze`) and temporary files (`.NAME.tmp-PID-N`) are
//! skipped. For each bad or stale file the report gives the command that made it
//! (from its provenance) to rerun.

use super::checksum;
use super::read::{open, probe_checkpoint, read_provenance, read_unprobed, Reader};
use super::{file_sha256, CheckpointError};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What was found for one file.
#[derive(Clone, Debug, PartialEq)]
pub enum Finding {
    /// Reads back; `checksum` says whether a checksum was there to match.
    Good {
        /// Stage and status, e.g. `settle, final`.
        what: String,
        /// The file carried a checksum (and it matched).
        checksum: bool,
    },
    /// Not a checkpoint (skipped).
    Skipped(String),
    /// Damaged or invalid: the reason, and what to rerun.
    Bad(String, String),
    /// Its parent changed since it was made: the reason, and what to rerun.
    Stale(String, String),
}

/// The `.h5` files under `path` (itself when a file), sorted; temporary files
/// are left out.
fn files(path: &Path) -> Vec<PathBuf> {
    if !path.is_dir() {
        return vec![path.to_path_buf()];
    }
    let mut out = Vec::new();
    let mut stack = vec![path.to_path_buf()];
    while let Some(dir) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            let name = e.file_name().to_string_lossy().into_owned();
            if p.is_dir() {
                stack.push(p);
            } else if name.ends_with(".h5") && !name.starts_with('.') {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// The command to rerun for a bad file: the one recorded in it, with `--force`.
fn rerun(path: &Path) -> String {
    let command = open(path)
        .ok()
        .and_then(|file| read_provenance(&Reader::new(path), &file).ok())
        .map(|p| p.command_line);
    match command {
        Some(c) if c.contains("--force") => format!("rerun: {c}"),
        Some(c) => format!("rerun: {c} --force"),
        None => "rerun the stage that wrote it (its provenance is unreadable)".into(),
    }
}

/// A parent that no longer is the file its child was made from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParentChanged {
    /// The parent's path (resolved against the child's directory).
    pub parent: PathBuf,
    /// The SHA-256 the child recorded.
    pub recorded: String,
    /// The parent's SHA-256 now.
    pub now: String,
}

impl std::fmt::Display for ParentChanged {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "parent {} changed since it was made (SHA-256 recorded {}, now {})",
            self.parent.display(),
            self.recorded,
            self.now
        )
    }
}

/// Checks the parent recorded in `prov` (of the checkpoint at `child`) against its
/// recorded SHA-256, when both the SHA-256 and the file are there: `Some` when it
/// changed. A missing or unreadable parent is no finding (it is not used).
pub fn parent_changed(child: &Path, prov: &super::Provenance) -> Option<ParentChanged> {
    let (Some(parent), Some(recorded)) = (prov.parent_from(child), &prov.parent_sha256) else {
        return None;
    };
    let now = file_sha256(&parent).ok()?;
    (&now != recorded).then(|| ParentChanged {
        parent,
        recorded: recorded.clone(),
        now,
    })
}

/// Checks one file.
pub fn check_file(path: &Path) -> Finding {
    // A file libhdf5 crashes on is read no further (not even for its provenance).
    if let Err(e) = probe_checkpoint(path) {
        return Finding::Bad(
            e.to_string(),
            "rerun the stage that wrote it (its provenance cannot be read)".into(),
        );
    }
    match open(path) {
        // HDF5 that opens but is not ours is skipped; a file that does not open is damaged.
        Err(CheckpointError::NotCheckpoint { reason, .. })
            if !reason.starts_with("not a readable HDF5 file") =>
        {
            return Finding::Skipped(reason)
        }
        Err(e) => return Finding::Bad(e.to_string(), rerun(path)),
        Ok(_) => {}
    }
    let c = match read_unprobed(path).map(|(c, _)| c) {
        Ok(c) => c,
        Err(e) => return Finding::Bad(e.to_string(), rerun(path)),
    };
    // `read` has checked the checksum when there is one.
    let has_sum = match open(path).map(|f| checksum::stored(&f)) {
        Ok(Ok(stored)) => stored.is_some(),
        Ok(Err(e)) => return Finding::Bad(format!("reading its checksum: {e}"), rerun(path)),
        Err(e) => return Finding::Bad(e.to_string(), rerun(path)),
    };
    if let Some(changed) = parent_changed(path, &c.provenance) {
        return Finding::Stale(format!("its {changed}"), rerun(path));
    }
    Finding::Good {
        what: format!("{}, {}", c.stage, c.status.as_str()),
        checksum: has_sum,
    }
}

/// Checks `path` (a file or a directory) and returns the report and whether
/// everything passed (bad or stale files fail; missing checksums only notify).
pub fn verify(path: &Path) -> (String, bool) {
    let mut out = String::new();
    let (mut good, mut unsummed, mut bad, mut stale, mut skipped) = (0, 0, 0, 0, 0);
    let list = files(path);
    for file in &list {
        let f = file.display();
        // Writing to a String cannot fail.
        let _ = match check_file(file) {
            Finding::Good { what, checksum: true } => {
                good += 1;
                writeln!(out, "ok       {f} ({what}; checksum matches)")
            }
            Finding::Good {
                what,
                checksum: false,
            } => {
                unsummed += 1;
                writeln!(
                    out,
                    "notice   {f} ({what}): no checksum (written before checksums were recorded); contents valid"
                )
            }
            Finding::Skipped(reason) => {
                skipped += 1;
                writeln!(out, "skipped  {f}: {reason}")
            }
            Finding::Bad(why, what) => {
                bad += 1;
                writeln!(out, "BAD      {f}: {why}\n         {what}")
            }
            Finding::Stale(why, what) => {
                stale += 1;
                writeln!(out, "STALE    {f}: {why}\n         {what}")
            }
        };
    }
    if list.is_empty() {
        let _ = writeln!(out, "no .h5 files under {}", path.display());
    }
    let _ = writeln!(
        out,
        "{} checkpoints: {good} ok, {unsummed} without checksum, {bad} bad, {stale} stale; {skipped} other files skipped",
        good + unsummed + bad + stale
    );
    (out, bad + stale == 0 && !list.is_empty())
}
