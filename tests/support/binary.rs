//! Runs of the built `sparge-pipe` binary: in a directory ([`sparge`], [`run_in`]),
//! or from the test's own directory ([`binary`], [`run_binary`]), and the
//! temporary directories they run in.
//!
//! Every child process gets `HDF5_USE_FILE_LOCKING=FALSE`: HDF5 file locks
//! otherwise leak between the test process and the binaries it starts; and
//! `SPARGE_MIN_SHARE_WORK=64`, so that small scenes split across the threads too
//! and the parallel path is what runs.

use std::path::Path;
use std::process::{Command, Output};
use std::sync::Once;

/// The binary under test.
pub const BIN: &str = env!("CARGO_BIN_EXE_sparge-pipe");

/// Sets `HDF5_USE_FILE_LOCKING=FALSE` for this (test) process too, once, before
/// the first HDF5 call of the test process.
pub fn init() {
    static ONCE: Once = Once::new();
    // Set once, before any thread of this process opens an HDF5 file.
    ONCE.call_once(|| std::env::set_var("HDF5_USE_FILE_LOCKING", "FALSE"));
}

/// What one run of the binary produced.
#[derive(Debug)]
pub struct Run {
    /// Exit code (None if killed by a signal).
    pub code: Option<i32>,
    /// Standard output.
    pub stdout: String,
    /// Standard error.
    pub stderr: String,
}

impl Run {
    /// True when the process exited with code 0.
    pub fn ok(&self) -> bool {
        self.code == Some(0)
    }
    /// Panics with both streams unless the run succeeded.
    pub fn expect_ok(self, what: &str) -> Run {
        assert!(
            self.ok(),
            "{what} failed ({:?})\nstdout:\n{}\nstderr:\n{}",
            self.code,
            self.stdout,
            self.stderr
        );
        self
    }
    /// Panics unless the run paused (exit status 75, `stages::EXIT_PAUSED`).
    pub fn expect_paused(self, what: &str) -> Run {
        assert!(
            self.code == Some(i32::from(sparge_pipe::stages::EXIT_PAUSED)),
            "{what} should pause with exit status 75 ({:?})\nstdout:\n{}\nstderr:\n{}",
            self.code,
            self.stdout,
            self.stderr
        );
        self
    }
    /// Panics unless the run failed (non-zero exit).
    pub fn expect_failure(self, what: &str) -> Run {
        assert!(
            self.code.is_some_and(|c| c != 0),
            "{what} should fail ({:?})\nstdout:\n{}\nstderr:\n{}",
            self.code,
            self.stdout,
            self.stderr
        );
        self
    }
}

/// Runs `sparge-pipe ARGS` in `dir` (relative paths are relative to it).
pub fn sparge(dir: &Path, args: &[&str]) -> Run {
    run_in(dir, args, &[])
}

/// A fresh temporary directory (removed when dropped).
pub fn tempdir() -> tempfile::TempDir {
    init();
    tempfile::Builder::new()
        .prefix("sparge-pipe-test-")
        .tempdir()
        .expect("temporary directory")
}

/// Runs the binary in `dir` with `args` and extra environment variables (no
/// backtrace: a catalogue compares the exact output).
pub fn run_in(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> Run {
    init();
    let mut cmd = binary();
    cmd.args(args).current_dir(dir).env("RUST_BACKTRACE", "0");
    for (k, v) in env {
        cmd.env(k, v);
    }
    let out: Output = cmd.output().unwrap_or_else(|e| panic!("starting {BIN}: {e}"));
    Run {
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// The `sparge-pipe` binary with HDF5 file locking off (as in the scripts).
pub fn binary() -> Command {
    let mut c = Command::new(BIN);
    c.env("HDF5_USE_FILE_LOCKING", "FALSE");
    // Small scenes split across the threads too, so the parallel path is what runs.
    c.env("SPARGE_MIN_SHARE_WORK", "64");
    c
}

/// Runs the binary with `args`; panics with its output unless it succeeds.
pub fn run_binary(args: &[&str]) -> String {
    run_binary_with_status(args, 0)
}

/// Runs the binary, asserts it paused (exit status 75) and returns its stdout.
pub fn run_binary_paused(args: &[&str]) -> String {
    run_binary_with_status(args, i32::from(sparge_pipe::stages::EXIT_PAUSED))
}

fn run_binary_with_status(args: &[&str], status: i32) -> String {
    let out = binary().args(args).output().expect("run sparge-pipe");
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert!(
        out.status.code() == Some(status),
        "sparge-pipe {args:?} ended with {:?}, expected {status}:\n{stdout}\n{stderr}",
        out.status
    );
    stdout.into_owned()
}

/// Wall time of a closure, printed with a label.
pub fn timed<R>(label: &str, f: impl FnOnce() -> R) -> R {
    let t = std::time::Instant::now();
    let r = f();
    eprintln!("{label}: {:.2} s", t.elapsed().as_secs_f64());
    r
}
