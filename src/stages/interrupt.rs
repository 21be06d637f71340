//! Stop requests from outside the process. A signal (SIGINT from Ctrl-C, SIGTERM
//! or SIGHUP, as a cluster scheduler sends before its time limit) asks a running
//! settle or sparge loop to pause at the end of its step with a periodic
//! checkpoint, as `--wall-time-limit-s` does. Outside those loops, or at a second
//! signal, the process ends at once: checkpoints are written under a temporary
//! name and renamed, so none is left half-written.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);
static LISTENING: AtomicUsize = AtomicUsize::new(0);

/// Exit status of a process ended by a second signal (128 + SIGINT).
const EXIT_AT_ONCE: i32 = 130;

/// Installs the signal handler (once per process; the command line does it).
pub fn install_handler() -> anyhow::Result<()> {
    ctrlc::set_handler(|| {
        if LISTENING.load(Ordering::SeqCst) > 0 && !REQUESTED.swap(true, Ordering::SeqCst) {
            eprintln!("stop requested: pausing after this step with a periodic checkpoint (a second signal ends at once)");
        } else {
            std::process::exit(EXIT_AT_ONCE);
        }
    })?;
    Ok(())
}

/// True once a stop was requested while a loop was listening.
pub fn stop_requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// While alive, a signal pauses the running loop instead of ending the process.
#[must_use = "a signal pauses the loop only while the guard lives"]
pub struct Listening(());

/// Starts listening for stop requests (for the lifetime of the guard).
pub fn listen() -> Listening {
    LISTENING.fetch_add(1, Ordering::SeqCst);
    Listening(())
}

impl Drop for Listening {
    fn drop(&mut self) {
        LISTENING.fetch_sub(1, Ordering::SeqCst);
    }
}
