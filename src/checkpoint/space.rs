//! Free space where a checkpoint is written: checked before the write (an
//! estimate of the file's size against what the file system has free), and asked
//! again when HDF5 fails, so that a full disk ends the stage with one line naming
//! the device, the file and the last good checkpoint, never with an HDF5 error
//! dump or a crash inside the library (issue 15).

use std::path::{Path, PathBuf};

/// Free bytes for an unprivileged writer on the file system holding `dir`.
pub fn free_bytes(dir: &Path) -> Option<u64> {
    use std::os::unix::ffi::OsStrExt;
    let c = std::ffi::CString::new(dir.as_os_str().as_bytes()).ok()?;
    let mut s: libc::statvfs = unsafe { std::mem::zeroed() };
    // SAFETY: `c` is NUL-terminated and `s` a valid out-pointer for the call.
    let rc = unsafe { libc::statvfs(c.as_ptr(), &mut s) };
    (rc == 0).then(|| s.f_bavail as u64 * s.f_frsize as u64)
}

/// The device (mount source) and mount point holding `dir`, e.g.
/// `tmpfs (/tmp/small)`, from `/proc/mounts`; the directory itself elsewhere.
pub fn device_of(dir: &Path) -> String {
    let dir = dir.canonicalize().unwrap_or_else(|_| dir.to_path_buf());
    let Ok(mounts) = std::fs::read_to_string("/proc/mounts") else {
        return dir.display().to_string();
    };
    mounts
        .lines()
        .filter_map(|l| {
            let mut f = l.split_whitespace();
            Some((
                f.next()?.to_string(),
                PathBuf::from(f.next()?.replace("\\040", " ")),
            ))
        })
        .filter(|(_, point)| dir.starts_with(point))
        .max_by_key(|(_, point)| point.as_os_str().len())
        .map_or_else(
            || dir.display().to_string(),
            |(source, point)| format!("{source} ({})", point.display()),
        )
}

/// The last complete checkpoint a failed write of `path` leaves: `path` itself
/// when it existed (an atomic write never touched it), else the periodic
/// checkpoint beside it.
pub fn last_good(path: &Path) -> String {
    if path.is_file() {
        return format!("{} (unchanged)", path.display());
    }
    let periodic = super::periodic_path(path);
    if periodic.is_file() {
        return periodic.display().to_string();
    }
    "none (nothing was written yet)".to_string()
}

/// The space a checkpoint needs, as the "no space left" message quotes it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Needed {
    /// The estimate made before writing ([`estimate_bytes`]), bytes.
    About(u64),
    /// The disk filled during the write when the file took this many bytes on
    /// disk: it needs more (the estimate was too low, or the disk filled meanwhile).
    MoreThan(u64),
}

impl Needed {
    /// What to quote when the disk filled with `written` bytes of a file estimated
    /// at `estimate` on disk: the estimate while the write had not yet reached it.
    pub fn after_failed_write(estimate: u64, written: u64) -> Self {
        if written < estimate {
            Needed::About(estimate)
        } else {
            Needed::MoreThan(written)
        }
    }
}

impl std::fmt::Display for Needed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Needed::About(bytes) => write!(f, "about {bytes} bytes"),
            Needed::MoreThan(bytes) => write!(
                f,
                "more than {bytes} bytes (the write had used that much when the disk filled)"
            ),
        }
    }
}

/// A rough size of the file to write, bytes: per particle and contact, plus the
/// larger of the files it replaces or extends (the sparge record and snapshots
/// grow with the run; the last version is the best guess of the next).
pub fn estimate_bytes(path: &Path, particles: usize, contacts: usize) -> u64 {
    let existing = [path.to_path_buf(), super::periodic_path(path)]
        .iter()
        .filter_map(|p| std::fs::metadata(p).ok())
        .map(|m| m.len())
        .max()
        .unwrap_or(0);
    existing + 160 * particles as u64 + 80 * contacts as u64 + 64 * 1024
}

/// The bytes `path` takes on disk (its allocated blocks; 0 if it cannot be read).
pub fn allocated_bytes(path: &Path) -> u64 {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(path).map_or(0, |m| m.blocks() * 512)
}

#[cfg(test)]
mod tests {
    use super::Needed;

    #[test]
    fn a_write_that_outgrew_its_estimate_quotes_what_it_had_reached() {
        assert_eq!(
            Needed::after_failed_write(104_000, 20_000),
            Needed::About(104_000)
        );
        assert_eq!(
            Needed::after_failed_write(104_000, 270_000),
            Needed::MoreThan(270_000)
        );
        assert_eq!(Needed::About(5).to_string(), "about 5 bytes");
        assert!(Needed::MoreThan(7).to_string().starts_with("more than 7 bytes "));
    }
}
