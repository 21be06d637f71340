//! The checkpoint reader on arbitrary bytes (written to a file of this process,
//! since HDF5 reads files): every input must end in a `Checkpoint` or a
//! `CheckpointError`, never a panic. Reads are probed in a child process, as the
//! binary probes them: damage that crashes libhdf5 itself becomes the reader's
//! `Damaged` error (tests/fuzz_cases.rs keeps such files), so the fuzzer goes on
//! past it to what the reader's own code does with the data.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::PathBuf;
use std::sync::OnceLock;

fn path() -> &'static PathBuf {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| {
        std::env::set_var("HDF5_USE_FILE_LOCKING", "FALSE");
        sparge_pipe::checkpoint::enable_crash_probe();
        // A loop in libhdf5 ends as a stalled read well before the fuzzer's timeout.
        std::env::set_var(sparge_pipe::checkpoint::STALL_ENV, "5");
        std::env::temp_dir().join(format!("sparge-pipe-fuzz-{}.h5", std::process::id()))
    })
}

fuzz_target!(|data: &[u8]| {
    let path = path();
    std::fs::write(path, data).expect("writing the input file");
    let _ = sparge_pipe::checkpoint::read(path);
});
