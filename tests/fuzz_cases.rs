//! Regression cases of the checkpoint fuzzer (`scripts/fuzz checkpoint_read`,
//! issue 15): small pack and sparge results with two bytes changed, each of which once
//! crashed the reader (a segfault or an abort inside libhdf5, an allocation of
//! hundreds of terabytes, a read that did not end). Kept in `tests/data/fuzz/`;
//! each is given to the built binary as a child process (`inspect`, `inspect
//! --verify`, `settle`), so that a crash is a failed case, not a crashed test, and
//! must end in exit status 1 with one `error:` line naming the file (and its
//! causes, `  caused by:` lines), nothing else on stderr.
//!
//! The ones marked `libhdf5` crash inside the library itself (on decoding the
//! damaged metadata, which no check of the caller can rule out): the reader
//! probes them in a child process and names the object being read when it
//! crashed (`src/checkpoint/probe.rs`). Another libhdf5 version may refuse them
//! with an HDF5 error instead: both are accepted for those. One makes libhdf5 loop
//! for ever: the probe kills its reader after the stall limit.

mod support;

use std::path::Path;
use support::binary::*;

/// (file in tests/data/fuzz, what the error must say; `None`: libhdf5 crashes on it).
const CASES: &[(&str, Option<&str>)] = &[
    // Once crashed listing attributes (H5Aiterate); now asked by name.
    ("attribute-list-root.h5", Some("root attribute `drag_model` is \"\"")),
    ("attribute-list-rng.h5", Some("/rng/word_pos_hi")),
    // A dataspace claiming 8e14 bytes: refused before allocating.
    (
        "huge-dataspace.h5",
        Some("/contacts/pair_ids has shape [49478023249920, 2] (791648371998720 bytes), more than a file of 22480 bytes can hold"),
    ),
    // A string attribute that is not UTF-8: a panic formatting it.
    ("invalid-utf8.h5", Some("is not valid UTF-8")),
    // A float type of a nonsensical size: libhdf5 converted for minutes; refused by type.
    ("bad-float-size.h5", Some("/particles/position_m")),
    // libhdf5: a variable-length string attribute and dataset whose heap entry is
    // damaged (H5HG_read), attribute messages freed at close (H5A__close), an
    // attribute message decoded while looking one up (H5O__msg_iterate_real), a
    // double free (abort).
    ("vlen-attribute-heap.h5", None),
    ("vlen-dataset-heap.h5", None),
    ("attribute-close.h5", None),
    ("attribute-exists.h5", None),
    ("double-free.h5", None),
    // libhdf5 loops for ever reading the `/format` attribute: killed by the probe
    // after its stall limit (set short here, below).
    ("format-read-loop.h5", Some("libhdf5 read /format for 5 s without finishing")),
];

/// The probe's limit on one object's read, s, for these runs (the default, 120 s,
/// is for real files).
const STALL_S: &str = "5";

fn check(dir: &Path, name: &str, args: &[&str], want: Option<&str>, failures: &mut Vec<String>) {
    let run = run_in(dir, args, &[(sparge_pipe::checkpoint::STALL_ENV, STALL_S)]);
    let errors: Vec<&str> = run.stderr.lines().filter(|l| l.starts_with("error: ")).collect();
    let said = |text: &str| run.stderr.contains(text) || run.stdout.contains(text);
    let expected = match want {
        Some(text) => said(text),
        None => said("damaged HDF5 structure: libhdf5 crashed (") || said("HDF5 error while reading"),
    };
    // `--verify` reports on stdout and exits 1 with its own error line.
    let one_line = errors.len() == 1 && (errors[0].contains(name) || run.stdout.contains(name));
    if run.code != Some(1)
        || !one_line
        || !expected
        || run
            .stderr
            .lines()
            .any(|l| !(l.starts_with("error: ") || l.starts_with("  caused by: ")))
        || run.stderr.contains("panicked")
        || run.stderr.contains("HDF5-DIAG")
    {
        failures.push(format!(
            "{name} {args:?}: status {:?} (expected 1, one error line{})\n  stdout: {}\n  stderr: {}",
            run.code,
            want.map_or(String::new(), |w| format!(" saying {w:?}")),
            run.stdout.trim(),
            run.stderr.trim()
        ));
    }
}

#[test]
fn fuzzed_checkpoints_end_in_one_error_line_never_a_crash() {
    let tmp = tempdir();
    let d = tmp.path();
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz");
    let mut failures = Vec::new();
    for (name, want) in CASES {
        std::fs::copy(data.join(name), d.join(name)).unwrap();
        check(d, name, &["inspect", name], *want, &mut failures);
        let out = format!("out-{name}");
        check(d, name, &["settle", name, "-o", &out], *want, &mut failures);
        check(d, name, &["inspect", "--verify", name], *want, &mut failures);
        assert!(!d.join(&out).exists(), "{name}: settle wrote {out}");
    }
    assert!(
        failures.is_empty(),
        "{} of {} runs misbehaved:\n{}",
        failures.len(),
        3 * CASES.len(),
        failures.join("\n")
    );
}
