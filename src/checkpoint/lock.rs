//! One process per output: an exclusive lock held for the whole run of a stage
//! on `.NAME.lock` beside its output `NAME` (which covers the periodic checkpoint
//! `NAME.periodic.h5` and the trials beside it too), and the cleaning of the
//! temporary files that dead writers left there.
//!
//! The lock is `flock` (through `File::try_lock`): the kernel releases it when
//! the holder exits, however it exits, so a killed run never blocks the next. The
//! file holds the holder's pid, named in the refusal of a second writer. It is
//! removed when the run ends; a waiter that opened the removed file notices (the
//! name no longer points to the file it locked) and tries again. Locks are local
//! to one machine: on a network file system shared by several hosts they may not
//! exclude each other (docs/CHECKPOINT.md).

use anyhow::{bail, Context};
use std::io::{Read, Seek, Write};
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

/// The lock of one output, held until dropped.
#[derive(Debug)]
pub struct OutputLock {
    path: PathBuf,
    file: std::fs::File,
}

/// The lock file of `output`: `.NAME.lock` in the same directory.
pub fn lock_path(output: &Path) -> PathBuf {
    let name = output
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    output.with_file_name(format!(".{name}.lock"))
}

impl OutputLock {
    /// Takes the lock of `output` (creating its directory's lock file), or
    /// refuses naming the process that holds it. Then removes the temporary
    /// files of dead processes beside the output.
    pub fn acquire(output: &Path) -> anyhow::Result<OutputLock> {
        let path = lock_path(output);
        loop {
            let mut file = std::fs::OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .with_context(|| format!("creating the lock file {}", path.display()))?;
            match file.try_lock() {
                Ok(()) => {}
                Err(std::fs::TryLockError::WouldBlock) => {
                    let mut holder = String::new();
                    let _ = file.read_to_string(&mut holder);
                    let holder = holder.trim();
                    bail!(
                        "{} is being written by another process ({}; lock {}): wait for it to end, or write \
                         elsewhere with -o",
                        output.display(),
                        if holder.is_empty() {
                            "pid unknown".to_string()
                        } else {
                            format!("pid {holder}")
                        },
                        path.display()
                    );
                }
                Err(std::fs::TryLockError::Error(e)) => {
                    return Err(e).with_context(|| format!("locking {}", path.display()));
                }
            }
            // The holder before us may have removed the name after we opened it.
            let same = std::fs::metadata(&path)
                .ok()
                .zip(file.metadata().ok())
                .is_some_and(|(a, b)| a.dev() == b.dev() && a.ino() == b.ino());
            if !same {
                continue;
            }
            file.set_len(0)?;
            file.rewind()?;
            write!(file, "{}", std::process::id())?;
            file.flush()?;
            remove_stale_temporaries(output);
            return Ok(OutputLock { path, file });
        }
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        // Remove the name while still holding the lock (see the module doc).
        let _ = std::fs::remove_file(&self.path);
        let _ = self.file.unlock();
    }
}

/// Whether process `pid` is alive on this machine (`/proc`; assumed alive where
/// there is no `/proc`).
fn alive(pid: u32) -> bool {
    if !Path::new("/proc/self").exists() {
        return true;
    }
    Path::new(&format!("/proc/{pid}")).exists()
}

/// The writer pid of a temporary name `.NAME.tmp-PID-N` of one of `names`.
fn temporary_pid(file_name: &str, names: &[String]) -> Option<u32> {
    names.iter().find_map(|name| {
        let rest = file_name.strip_prefix(&format!(".{name}.tmp-"))?;
        let (pid, n) = rest.split_once('-')?;
        n.parse::<u64>().ok()?;
        pid.parse().ok()
    })
}

/// Removes the temporary files (`.NAME.tmp-PID-N`) of `output`, its periodic
/// checkpoint and their sidecars, left by processes no longer alive (a kill or a
/// crash during a write); returns what was removed. Called with the lock held.
pub fn remove_stale_temporaries(output: &Path) -> Vec<PathBuf> {
    let Some(name) = output.file_name().map(|n| n.to_string_lossy().into_owned()) else {
        return Vec::new();
    };
    let periodic = super::periodic_path(output);
    let mut names = vec![name.clone()];
    if let Some(p) = periodic.file_name() {
        names.push(p.to_string_lossy().into_owned());
    }
    for n in names.clone() {
        if let Some(stem) = n.strip_suffix(".h5") {
            names.push(format!("{stem}.xdmf"));
        }
    }
    let dir = match output.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return Vec::new();
    };
    let mut removed = Vec::new();
    for entry in entries.flatten() {
        let file_name = entry.file_name().to_string_lossy().into_owned();
        if let Some(pid) = temporary_pid(&file_name, &names) {
            if pid != std::process::id() && !alive(pid) && std::fs::remove_file(entry.path()).is_ok() {
                eprintln!(
                    "removed {}, left by process {pid} (no longer running)",
                    entry.path().display()
                );
                removed.push(entry.path());
            }
        }
    }
    removed
}

/// Refuses an output that is the input itself (or its periodic checkpoint when
/// starting afresh), with or without `--force`: the run would replace what it
/// reads and name itself as its parent.
pub fn refuse_output_is_input(input: &Path, output: &Path, resume: bool) -> anyhow::Result<()> {
    let same = |a: &Path, b: &Path| {
        std::fs::metadata(a)
            .ok()
            .zip(std::fs::metadata(b).ok())
            .is_some_and(|(a, b)| a.dev() == b.dev() && a.ino() == b.ino())
    };
    if same(input, output) {
        bail!(
            "-o {} is the input itself; a stage never replaces what it reads (not even with --force): \
             give another output",
            output.display()
        );
    }
    if !resume && same(input, &super::periodic_path(output)) {
        bail!(
            "{} is the periodic checkpoint of -o {}: continue it with --resume, or give another output",
            input.display(),
            output.display()
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temporary_names_give_their_writer() {
        let names = vec!["sparge.h5".to_string(), "sparge.periodic.h5".to_string()];
        assert_eq!(temporary_pid(".sparge.h5.tmp-123-0", &names), Some(123));
        assert_eq!(temporary_pid(".sparge.periodic.h5.tmp-77-12", &names), Some(77));
        assert_eq!(temporary_pid(".settle.h5.tmp-77-12", &names), None);
        assert_eq!(temporary_pid(".sparge.h5.tmp-x-1", &names), None);
        assert_eq!(temporary_pid("sparge.h5", &names), None);
    }

    #[test]
    fn a_second_lock_of_one_output_is_refused_naming_the_holder() {
        let dir = std::env::temp_dir().join(format!("sparge-lock-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let out = dir.join("x.h5");
        let held = OutputLock::acquire(&out).unwrap();
        // flock locks belong to the open file: a second open in this process conflicts too.
        let err = OutputLock::acquire(&out).unwrap_err().to_string();
        assert!(err.contains(&format!("pid {}", std::process::id())), "{err}");
        drop(held);
        assert!(!lock_path(&out).exists());
        drop(OutputLock::acquire(&out).unwrap());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
