//! The configuration reader on arbitrary text: every input must end in a
//! `Config` or a `ConfigError`, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = sparge_pipe::config::load_str(text, "fuzz.yaml", &[]);
    }
});
