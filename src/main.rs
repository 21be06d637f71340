//! The `sparge-pipe` command line: each subcommand is a thin file in `cli/` that
//! turns arguments into options and calls the library.

mod cli;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    // A closed pipe (`sparge-pipe study status | head -2`) ends the program as it ends
    // any Unix tool, by the signal, not by a panic at the next print (Rust ignores it).
    // SAFETY: at start, one thread; SIG_DFL is the default a process inherits.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let args = cli::Cli::parse();
    // A damaged file's crash inside libhdf5 becomes an error line (checkpoint/probe.rs).
    sparge_pipe::checkpoint::enable_crash_probe();
    match cli::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) if err.downcast_ref::<sparge_pipe::stages::Paused>().is_some() => {
            eprintln!("paused: {err}");
            ExitCode::from(sparge_pipe::stages::EXIT_PAUSED)
        }
        Err(err) => {
            eprintln!("error: {err}");
            for cause in err.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            ExitCode::FAILURE
        }
    }
}
