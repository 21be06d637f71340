//! A checkpoint read first in a child process, so that a file whose HDF5
//! structure is damaged ends in an error naming the file and the object being
//! read, not in a crash of the whole program.
//!
//! libhdf5 trusts the file's metadata: a few changed bytes in an attribute
//! message, a variable-length string's heap entry or an object header make it
//! copy past its buffers (segfaults in `H5HG_read`, `H5O__msg_iterate_real`, or in
//! `H5A__close` when the file is closed; found by fuzzing, issue 15). Nothing a
//! caller checks beforehand can rule that out: the damage is decoded inside the
//! library. So [`probe`] forks, does the same reading in the child (every dataset
//! and attribute the stages go on to read, and the close), and reports a child
//! killed by a signal as [`CheckpointError::Damaged`]; a child that ends
//! normally (read or refused) lets the caller read the file itself, which then
//! behaves as the child did. The child notes each object before reading it
//! ([`note`]), through a pipe: the last note names where the library crashed.
//!
//! A read that does not end (libhdf5 looping on damaged metadata, found by
//! fuzzing as well) is caught by time: when the child has read one object for
//! [`STALL_ENV`] seconds (default [`DEFAULT_STALL_S`]) without a note of the next,
//! it is killed and the read is [`CheckpointError::Stalled`]. The child dies with
//! its parent, so an interrupted program leaves no reader spinning.
//!
//! What it costs: the file is read twice (the probe in a child, then for real).
//! Only where the program asks for it ([`enable`]: the command line does).

use super::CheckpointError;
use std::path::Path;
use std::sync::atomic::{AtomicI32, Ordering};

/// The write end of the pipe of the probe this process is the child of (-1: not
/// a probe's child).
static TRAIL: AtomicI32 = AtomicI32::new(-1);

/// Whether reads are probed. Off unless the program turns it on ([`enable`]): a
/// fork copies only the forking thread, so a child of a process whose other threads
/// may hold a lock (a library user running stages on several threads, as the test
/// binaries do) can wait on it for ever. The command line turns it on at start,
/// where one thread reads at a time.
static ENABLED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// The environment variable with the seconds one object's read may take in the
/// probe before the file is taken as damaged.
pub const STALL_ENV: &str = "SPARGE_PIPE_PROBE_STALL_S";

/// The default of [`STALL_ENV`]: far longer than any object of a checkpoint takes
/// to read (the largest, a long run's trajectory record, about a second).
pub const DEFAULT_STALL_S: u64 = 120;

fn stall_limit_s() -> u64 {
    std::env::var(STALL_ENV)
        .ok()
        .and_then(|v| v.parse::<u64>().ok())
        .filter(|&s| s > 0)
        .unwrap_or(DEFAULT_STALL_S)
}

/// Turns the probe on for this process (the `sparge-pipe` binary does, at start).
pub fn enable() {
    ENABLED.store(true, Ordering::Relaxed);
}

/// In a probe's child, notes the object about to be read (`/group/name`); a
/// no-op elsewhere.
pub(super) fn note(object: &str) {
    let fd = TRAIL.load(Ordering::Relaxed);
    if fd >= 0 {
        let line = format!("{object}\n");
        // SAFETY: `fd` is the open write end of the pipe; the buffer lives across the call.
        // A short or failed write only loses a note.
        let _ = unsafe { libc::write(fd, line.as_ptr().cast(), line.len()) };
    }
}

/// Runs `work` on `path` in a child process first; an error when the child is
/// killed by a signal (naming the last object it noted), else `Ok` (whatever
/// `work` returned: the caller's own read gives the same answer). Without a pipe
/// or a fork (a limit of the system), `Ok`: the caller reads unprobed.
pub(super) fn probe<T, E>(path: &Path, work: impl FnOnce() -> Result<T, E>) -> Result<(), CheckpointError> {
    if TRAIL.load(Ordering::Relaxed) >= 0 || !ENABLED.load(Ordering::Relaxed) {
        return Ok(()); // already the probe's child, or not probing
    }
    let mut fds = [0i32; 2];
    // SAFETY: `fds` is a valid out-array of two descriptors.
    if unsafe { libc::pipe2(fds.as_mut_ptr(), libc::O_CLOEXEC) } != 0 {
        return Ok(());
    }
    let [read_end, write_end] = fds;
    // SAFETY: no preconditions.
    let parent = unsafe { libc::getpid() };
    // Forked holding the library's lock: no other thread of this process is inside
    // libhdf5 (or holds its lock) at the fork, so the child's copy is consistent.
    // SAFETY: fork has no preconditions; the child only reads and then `_exit`s.
    let pid = hdf5::sync::sync(|| unsafe { libc::fork() });
    if pid == 0 {
        // SAFETY: the child's own copies of the descriptors. Its stderr goes to
        // /dev/null: what glibc or a panic would print there is the parent's to say.
        unsafe {
            // Dies with the parent (killed or interrupted while the child reads).
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL);
            if libc::getppid() != parent {
                libc::_exit(3);
            }
            libc::close(read_end);
            let null = libc::open(c"/dev/null".as_ptr(), libc::O_WRONLY);
            if null >= 0 {
                libc::dup2(null, 2);
            }
            // Every other inherited descriptor closed (the parent's open HDF5 files and
            // locks): while the child lived, a file the parent closed and reopened
            // would still be locked by the child's copy (errno 11, seen with tests
            // running stages on several threads of one process).
            let keep = write_end as libc::c_uint;
            if keep > 3 {
                libc::syscall(
                    libc::SYS_close_range,
                    3 as libc::c_uint,
                    keep - 1,
                    0 as libc::c_uint,
                );
            }
            libc::syscall(
                libc::SYS_close_range,
                keep + 1,
                libc::c_uint::MAX,
                0 as libc::c_uint,
            );
            // Default dispositions: a crash handler inherited from the parent (a
            // fuzzer's) must not turn the child's death by a signal into an exit.
            for signal in [
                libc::SIGSEGV,
                libc::SIGBUS,
                libc::SIGABRT,
                libc::SIGFPE,
                libc::SIGILL,
            ] {
                libc::signal(signal, libc::SIG_DFL);
            }
        }
        TRAIL.store(write_end, Ordering::Relaxed);
        let code = match std::panic::catch_unwind(std::panic::AssertUnwindSafe(work)) {
            Ok(Ok(_)) => 0,
            Ok(Err(_)) => 1,
            Err(_) => 2,
        };
        // SAFETY: ends the child at once: no atexit handlers (libhdf5's would flush
        // files of the parent it shares descriptors with), no destructors.
        unsafe { libc::_exit(code) };
    }
    // SAFETY: the parent's copy of the write end, not used by it.
    unsafe { libc::close(write_end) };
    if pid < 0 {
        // SAFETY: our descriptor.
        unsafe { libc::close(read_end) };
        return Ok(());
    }
    // Read the notes to the end before waiting (a child blocked on a full pipe
    // would never exit), each within the stall limit of the one before.
    let limit_s = stall_limit_s();
    let (trail, stalled) = read_trail(read_end, limit_s);
    // SAFETY: our descriptor, read to its end or given up.
    unsafe { libc::close(read_end) };
    if stalled {
        // SAFETY: `pid` is our child, not yet waited for.
        unsafe { libc::kill(pid, libc::SIGKILL) };
    }
    let mut status = 0;
    loop {
        // SAFETY: `pid` is our child; `status` a valid out-pointer.
        let rc = unsafe { libc::waitpid(pid, &mut status, 0) };
        if rc == pid {
            break;
        }
        if rc < 0 && std::io::Error::last_os_error().kind() != std::io::ErrorKind::Interrupted {
            return Ok(());
        }
    }
    let last = String::from_utf8_lossy(&trail)
        .lines()
        .last()
        .map_or_else(|| "the file's first bytes".to_string(), str::to_string);
    if stalled {
        return Err(CheckpointError::Stalled {
            path: path.to_path_buf(),
            object: last,
            seconds: limit_s,
        });
    }
    if !libc::WIFSIGNALED(status) {
        return Ok(());
    }
    let signal = libc::WTERMSIG(status);
    Err(CheckpointError::Damaged {
        path: path.to_path_buf(),
        object: last,
        signal: signal_name(signal),
    })
}

/// The child's notes from `fd` until it closes, and whether it stalled instead:
/// nothing arrived (neither a note nor the end) for `limit_s` seconds.
fn read_trail(fd: i32, limit_s: u64) -> (Vec<u8>, bool) {
    let mut trail = Vec::new();
    let mut buf = [0u8; 4096];
    let limit_ms = i32::try_from(limit_s.saturating_mul(1000)).unwrap_or(i32::MAX);
    loop {
        let mut ready = libc::pollfd {
            fd,
            events: libc::POLLIN,
            revents: 0,
        };
        // SAFETY: one valid pollfd.
        let rc = unsafe { libc::poll(&mut ready, 1, limit_ms) };
        if rc == 0 {
            return (trail, true);
        }
        let interrupted = || std::io::Error::last_os_error().kind() == std::io::ErrorKind::Interrupted;
        if rc < 0 {
            if interrupted() {
                continue;
            }
            return (trail, false);
        }
        // SAFETY: `buf` is valid for its length.
        let n = unsafe { libc::read(fd, buf.as_mut_ptr().cast(), buf.len()) };
        match n {
            0 => return (trail, false),
            n if n < 0 && interrupted() => continue,
            n if n < 0 => return (trail, false),
            n => trail.extend_from_slice(&buf[..n as usize]),
        }
    }
}

fn signal_name(signal: i32) -> String {
    match signal {
        libc::SIGSEGV => "SIGSEGV".into(),
        libc::SIGBUS => "SIGBUS".into(),
        libc::SIGABRT => "SIGABRT".into(),
        libc::SIGFPE => "SIGFPE".into(),
        libc::SIGILL => "SIGILL".into(),
        libc::SIGKILL => "SIGKILL".into(),
        other => format!("signal {other}"),
    }
}

/// Every attribute of every object of the HDF5 file at `path`, every string
/// dataset (their heap is where libhdf5 crashes) and, with `datasets`, every
/// other dataset, read and thrown away (what a probe's child reads
/// besides what its caller reads), noting each object.
pub(super) fn read_everything(path: &Path, datasets: bool) -> hdf5::Result<()> {
    fn attributes(loc: &hdf5::Location, at: &str) -> hdf5::Result<()> {
        use hdf5::types::{TypeDescriptor as T, VarLenAscii, VarLenUnicode};
        note(&format!("{at} (its attribute list)"));
        for name in loc.attr_names()? {
            note(&format!("{at}@{name}"));
            let a = loc.attr(&name)?;
            match a.dtype()?.to_descriptor()? {
                T::Float(_) => drop(a.read_raw::<f64>()?),
                T::Unsigned(_) => drop(a.read_raw::<u64>()?),
                T::Integer(_) => drop(a.read_raw::<i64>()?),
                T::VarLenUnicode => drop(a.read_raw::<VarLenUnicode>()?),
                T::VarLenAscii => drop(a.read_raw::<VarLenAscii>()?),
                _ => {}
            }
        }
        Ok(())
    }
    fn walk(g: &hdf5::Group, at: &str, datasets: bool) -> hdf5::Result<()> {
        attributes(g, if at.is_empty() { "/" } else { at })?;
        note(&format!("{at}/ (its member list)"));
        for name in g.member_names()? {
            let path = format!("{at}/{name}");
            note(&path);
            if let Ok(sub) = g.group(&name) {
                walk(&sub, &path, datasets)?;
            } else if let Ok(ds) = g.dataset(&name) {
                attributes(&ds, &path)?;
                let text = matches!(
                    ds.dtype().and_then(|t| t.to_descriptor()),
                    Ok(hdf5::types::TypeDescriptor::VarLenUnicode | hdf5::types::TypeDescriptor::VarLenAscii)
                );
                if datasets || text {
                    let mut d = super::checksum::Digests::default();
                    let file = ds.file()?;
                    super::checksum::add_from_file(&mut d, &file, &path)?;
                }
            }
        }
        Ok(())
    }
    note(&format!("{} (opening)", path.display()));
    let file = hdf5::File::open(path)?;
    walk(&file, "", datasets)?;
    note(&format!("{} (closing)", path.display()));
    file.close()
}
