//! The `--set` parser: each line of the input is one `--set` argument, applied
//! to a small valid configuration (tests/config/good/minimal.yaml). Every input
//! must end in a `Config` or a `ConfigError`, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

const BASE: &str = include_str!("../../tests/config/good/minimal.yaml");

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let sets: Vec<String> = text.lines().take(16).map(str::to_string).collect();
        let _ = sparge_pipe::config::load_str(BASE, "minimal.yaml", &sets);
    }
});
