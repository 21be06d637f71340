//! Checkpoints written by an earlier build still read, resume and count as up to
//! date: `tests/data/old-nozzle-keys/` holds a pack, a settle and a settle paused at
//! step 3000, made by a build from before the nozzle had its own section, so their
//! stored configurations name the nozzle's keys `sparge.nozzle_*` (kept free, so
//! they shape pack and settle). See that folder's README.md for how they were made.
//!
//! Reference: the old build's own uninterrupted settle, compared bit for bit
//! (tolerance zero) with the paused one resumed by this build.

mod support;

use std::path::Path;
use support::{binary::*, bits::*};

/// The fixtures, copied into `dir`.
fn old_files(dir: &Path) {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/old-nozzle-keys");
    for name in ["config.yaml", "pack.h5", "settle.h5", "split.periodic.h5"] {
        std::fs::copy(data.join(name), dir.join(name)).unwrap();
    }
}

/// The fixture's configuration with the nozzle in its own section.
fn new_config(dir: &Path) -> String {
    let old = std::fs::read_to_string(dir.join("config.yaml")).unwrap();
    let new = old
        .replace("sparge:\n  nozzle_size_m:", "nozzle:\n  size_m:")
        .replace("  nozzle_center_xy_m:", "  center_xy_m:")
        .replace("  nozzle_mode: kept_free\n", "  mode: kept_free\nsparge:\n");
    assert!(new.contains("nozzle:\n  size_m: [0.02, 0.02, 0.01]\n  center_xy_m: [0.005, 0.0]\n  mode: kept_free\nsparge:\n  max_time_s: 0.001\n"), "{new}");
    std::fs::write(dir.join("new.yaml"), &new).unwrap();
    new
}

#[test]
fn an_old_settle_resumes_bit_for_bit_and_old_outputs_are_up_to_date() {
    let tmp = tempdir();
    let dir = tmp.path();
    old_files(dir);
    let stored = read(&dir.join("split.periodic.h5"));
    assert!(
        stored.config_yaml.contains("nozzle_mode: kept_free"),
        "the fixture must store the old names"
    );
    let old = sparge_pipe::config::load_str(&stored.config_yaml, "stored", &[]).unwrap();
    let new = sparge_pipe::config::load_str(&new_config(dir), "new.yaml", &[]).unwrap();
    assert_eq!(old.nozzle, new.nozzle, "read under the new names");

    sparge(dir, &["inspect", "split.periodic.h5"]).expect_ok("inspect an old checkpoint");
    sparge(
        dir,
        &["settle", "--resume", "split.periodic.h5", "-o", "resumed.h5"],
    )
    .expect_ok("resume an old settle");
    let resumed = read(&dir.join("resumed.h5"));
    assert_same_state(
        &read(&dir.join("settle.h5")),
        &resumed,
        "resumed by this build vs the old build's whole run",
    );
    assert!(
        resumed.walls.iter().any(|w| w.name == "nozzle"),
        "still settled around the kept-free nozzle"
    );

    // `run` with the new names finds the old build's outputs up to date.
    std::fs::create_dir(dir.join("out")).unwrap();
    for name in ["pack.h5", "settle.h5"] {
        std::fs::copy(dir.join(name), dir.join("out").join(name)).unwrap();
    }
    let run = sparge(dir, &["run", "--config", "new.yaml", "-o", "out"]).expect_ok("run over old outputs");
    assert!(
        run.stdout.contains("Pack: up to date") && run.stdout.contains("Settle: up to date"),
        "{}",
        run.stdout
    );
}

#[test]
fn an_old_kept_free_sample_is_sparged_with_the_nozzle_it_was_settled_around() {
    let tmp = tempdir();
    let dir = tmp.path();
    old_files(dir);
    // The configuration stored in the old settle.h5, old names and all.
    sparge(dir, &["sparge", "settle.h5", "-o", "sparge.h5"]).expect_ok("sparge an old kept-free sample");
    let result = read(&dir.join("sparge.h5"));
    let config = sparge_pipe::config::load_str(&result.config_yaml, "sparge.h5", &[]).unwrap();
    assert_eq!(config.nozzle.center_xy_m, [0.005, 0.0]);
    assert!(
        result.config_yaml.contains("nozzle:") && !result.config_yaml.contains("nozzle_mode"),
        "written under the new names"
    );
    // Another nozzle than the one it was settled around is refused, naming the key.
    let refused = sparge(
        dir,
        &[
            "sparge",
            "settle.h5",
            "-o",
            "other.h5",
            "--set",
            "sparge.nozzle_center_xy_m=[0.0, 0.0]",
        ],
    )
    .expect_failure("another nozzle");
    assert!(
        refused
            .stderr
            .contains("nozzle.mode: kept_free needs a sample packed and settled with it"),
        "{}",
        refused.stderr
    );
}
