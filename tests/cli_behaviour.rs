//! Command-line behaviour of `pack`, `settle`, `run` and `inspect`, through the
//! built binary: no overwrite without `--force`, one-line configuration errors that
//! name file, line and key and leave no output behind, a wall-time pause that
//! resumes to the same bits, `run` skipping up-to-date stages and re-making only what
//! a changed key touches, a SIGTERM that pauses a running stage, the `inspect`
//! summary with its provenance chain, and a closed output pipe.
//!
//! References: issue 2 ("Configuration", "Checkpoints", `inspect`) and the module
//! docs of `src/stages/pipeline.rs`. Tolerances: exact (file bytes, exit codes,
//! message substrings, bit equality of states).

mod support;

use std::path::Path;
use support::{binary::*, bits::*, pipeline::*};

/// A quick pipeline: 100 grains, 0.05 s of settling (about 7,500 steps); the
/// sampling margin is one radius so that the shallow bed has a sampling box.
fn quick_pipeline(dir: &Path) {
    write_config(
        dir,
        "pipe.yaml",
        &small_config(100, 0.06, 0.05, "  sampling_margin_radii: 1.0\n"),
    );
}

/// An existing output is never overwritten without `--force`: `pack` and `settle`
/// onto an existing file fail (non-zero exit), the message names `--force`, and the
/// file's bytes are unchanged; with `--force` the command succeeds.
#[test]
fn existing_output_is_not_overwritten_without_force() {
    let tmp = support::binary::tempdir();
    let dir = tmp.path();
    quick_pipeline(dir);
    sparge(dir, &["pack", "--config", "pipe.yaml", "-o", "pack.h5"]).expect_ok("first pack");
    let before = std::fs::read(dir.join("pack.h5")).unwrap();
    let again = sparge(
        dir,
        &[
            "pack",
            "--config",
            "pipe.yaml",
            "--set",
            "seed=9",
            "-o",
            "pack.h5",
        ],
    )
    .expect_failure("pack onto pack.h5");
    assert!(again.stderr.contains("--force"), "stderr: {}", again.stderr);
    assert_eq!(
        std::fs::read(dir.join("pack.h5")).unwrap(),
        before,
        "pack.h5 must be unchanged"
    );

    // settle onto an existing file (here: the pack file itself as the output).
    std::fs::copy(dir.join("pack.h5"), dir.join("taken.h5")).unwrap();
    let taken = std::fs::read(dir.join("taken.h5")).unwrap();
    let settle = sparge(dir, &["settle", "pack.h5", "-o", "taken.h5"]).expect_failure("settle onto taken.h5");
    assert!(settle.stderr.contains("--force"), "stderr: {}", settle.stderr);
    assert_eq!(
        std::fs::read(dir.join("taken.h5")).unwrap(),
        taken,
        "taken.h5 must be unchanged"
    );
    assert!(
        !dir.join("taken.periodic.h5").exists(),
        "a refused settle must not start"
    );

    sparge(
        dir,
        &[
            "pack",
            "--config",
            "pipe.yaml",
            "--set",
            "seed=9",
            "-o",
            "pack.h5",
            "--force",
        ],
    )
    .expect_ok("pack --force");
    assert_ne!(
        std::fs::read(dir.join("pack.h5")).unwrap(),
        before,
        "--force must replace the file"
    );
}

/// Checks one bad configuration: `pack` and `run` fail with a one-line error that
/// starts `error: FILE:LINE: KEY` and contains `expected`, and no output (file or
/// directory) is created.
fn check_bad_config(yaml: &str, line: usize, key: &str, expected: &str) {
    let tmp = support::binary::tempdir();
    let dir = tmp.path();
    write_config(dir, "bad.yaml", yaml);
    for args in [
        &["pack", "--config", "bad.yaml", "-o", "out/pack.h5"][..],
        &["run", "--config", "bad.yaml", "-o", "out"][..],
    ] {
        let run = sparge(dir, args).expect_failure(&format!("{args:?} with a bad config"));
        let message = run.stderr.trim_end();
        assert_eq!(
            message.lines().count(),
            1,
            "{args:?}: expected a one-line error, got:\n{message}"
        );
        let head = format!("error: bad.yaml:{line}: {key}");
        assert!(
            message.starts_with(&head),
            "{args:?}: expected `{head}…`, got: {message}"
        );
        assert!(
            message.contains(expected),
            "{args:?}: expected `{expected}` in: {message}"
        );
        assert!(
            !dir.join("out").exists(),
            "{args:?}: nothing may be created for a bad config"
        );
    }
}

/// An unknown key is a one-line error naming file:line and the key, with what is
/// allowed; nothing is written.
#[test]
fn unknown_key_is_a_one_line_error_and_writes_nothing() {
    let yaml = "version: 1\nsoil:\n  densty_kg_m3: 1600\noutput: {dir: out}\n";
    check_bad_config(yaml, 3, "soil.densty_kg_m3", "density_kg_m3");
}

/// A negative radius is a one-line error naming file:line, the key and the allowed
/// range; nothing is written.
#[test]
fn negative_radius_is_a_one_line_error_and_writes_nothing() {
    let yaml = "version: 1\nsoil:\n  size:\n    kind: monosize\n    radius_m: -0.005\noutput: {dir: out}\n";
    check_bad_config(yaml, 5, "soil.size.radius_m", "> 0");
}

/// `settle --wall-time-limit-s 0` pauses after its first step with a periodic
/// checkpoint and exit code 0, says how to continue, writes no result; `settle
/// --resume` then finishes, removes the periodic file and ends in the same bits as
/// one uninterrupted run. Tolerance: zero (bit equality).
#[test]
fn wall_time_limit_pauses_with_a_periodic_checkpoint_that_resumes() {
    let tmp = support::binary::tempdir();
    let dir = tmp.path();
    quick_pipeline(dir);
    sparge(dir, &["pack", "--config", "pipe.yaml", "-o", "pack.h5"]).expect_ok("pack");
    let paused = sparge(
        dir,
        &["settle", "pack.h5", "-o", "s.h5", "--wall-time-limit-s", "0"],
    )
    .expect_paused("settle with limit 0");
    assert!(
        paused.stdout.contains("paused at step"),
        "stdout: {}",
        paused.stdout
    );
    assert!(paused.stdout.contains("--resume"), "stdout: {}", paused.stdout);
    assert!(!dir.join("s.h5").exists());
    let periodic = read(&dir.join("s.periodic.h5"));
    assert_eq!(periodic.status, sparge_pipe::checkpoint::Status::Periodic);
    assert!(periodic.state.step >= 1);

    // A window of the paused run, profiled: the timers are reported at the pause.
    let step = periodic.state.step;
    let window = sparge(
        dir,
        &[
            "settle",
            "--resume",
            "s.periodic.h5",
            "-o",
            "s.h5",
            "--stop-at-step",
            &(step + 20).to_string(),
            "--report-timers",
        ],
    )
    .expect_paused("profiled window");
    assert!(
        window.stdout.contains(&format!("paused at step {}", step + 20)),
        "stdout: {}",
        window.stdout
    );
    assert!(
        window.stdout.contains("timers: wall")
            && window.stdout.contains("20 steps of")
            && window.stdout.contains("re-listings"),
        "stdout: {}",
        window.stdout
    );

    sparge(dir, &["settle", "--resume", "s.periodic.h5", "-o", "s.h5"]).expect_ok("resume");
    assert!(!dir.join("s.periodic.h5").exists());
    sparge(dir, &["settle", "pack.h5", "-o", "whole.h5"]).expect_ok("uninterrupted settle");
    assert_same_state(
        &read(&dir.join("whole.h5")),
        &read(&dir.join("s.h5")),
        "paused and resumed vs uninterrupted",
    );
}

/// SIGTERM (a scheduler's warning before its time limit) pauses a running settle
/// at the end of a step: the process exits normally, says how to continue, leaves
/// a readable periodic checkpoint and no result or temporary file, and `--resume`
/// continues from it. The run would otherwise last 1000 simulated seconds.
#[test]
fn sigterm_pauses_a_running_stage_with_a_periodic_checkpoint() {
    let tmp = support::binary::tempdir();
    let dir = tmp.path();
    quick_pipeline(dir);
    sparge(dir, &["pack", "--config", "pipe.yaml", "-o", "pack.h5"]).expect_ok("pack");
    let mut child = std::process::Command::new(support::binary::BIN)
        .args([
            "settle",
            "pack.h5",
            "-o",
            "s.h5",
            "--set",
            "settle.max_time_s=1000",
            "--set",
            "settle.min_time_s=1000",
        ])
        .current_dir(dir)
        .env("HDF5_USE_FILE_LOCKING", "FALSE")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("starting settle");
    let periodic = dir.join("s.periodic.h5");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(120);
    while !periodic.exists() {
        assert!(
            std::time::Instant::now() < deadline,
            "no periodic checkpoint after 120 s"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let kill = std::process::Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(kill.success());
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while child.try_wait().expect("waiting for settle").is_none() {
        if std::time::Instant::now() > deadline {
            child.kill().ok();
            panic!("settle did not pause within 60 s of SIGTERM");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let out = child.wait_with_output().expect("settle output");
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert_eq!(
        out.status.code(),
        Some(75),
        "a paused run exits 75; stderr: {stderr}"
    );
    assert!(stderr.contains("stop requested"), "stderr: {stderr}");
    assert!(
        stdout.contains("paused at step") && stdout.contains("--resume"),
        "stdout: {stdout}"
    );
    assert!(!dir.join("s.h5").exists(), "a paused run writes no result");
    let leftovers: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
    let paused = read(&periodic);
    assert_eq!(paused.status, sparge_pipe::checkpoint::Status::Periodic);
    let step = paused.state.step;
    let resumed = sparge(
        dir,
        &[
            "settle",
            "--resume",
            "s.periodic.h5",
            "-o",
            "s.h5",
            "--stop-at-step",
            &(step + 10).to_string(),
        ],
    )
    .expect_paused("resume after SIGTERM");
    assert!(
        resumed.stdout.contains(&format!("paused at step {}", step + 10)),
        "stdout: {}",
        resumed.stdout
    );
}

/// `run` makes pack and settle; run again, both are "up to date" and their files are
/// untouched; after `--set settle.max_time_s=…` it refuses to replace settle.h5
/// without `--force` (naming it), and with `--force` re-runs settle but not pack
/// (pack.h5 keeps its bytes, settle.h5 records the new key).
#[test]
fn run_skips_up_to_date_stages_and_reruns_only_settle_after_a_settle_key_changes() {
    let tmp = support::binary::tempdir();
    let dir = tmp.path();
    quick_pipeline(dir);
    let first = sparge(dir, &["run", "--config", "pipe.yaml"]).expect_ok("first run");
    assert!(
        first.stdout.contains("Pack: packed 100 grains"),
        "stdout: {}",
        first.stdout
    );
    assert!(first.stdout.contains("Settle: "), "stdout: {}", first.stdout);
    let (pack_path, settle_path) = (dir.join("out/pack.h5"), dir.join("out/settle.h5"));
    let pack_bytes = std::fs::read(&pack_path).unwrap();
    let settle_bytes = std::fs::read(&settle_path).unwrap();

    let second = sparge(dir, &["run", "--config", "pipe.yaml"]).expect_ok("second run");
    assert!(
        second.stdout.contains("Pack: up to date"),
        "stdout: {}",
        second.stdout
    );
    assert!(
        second.stdout.contains("Settle: up to date"),
        "stdout: {}",
        second.stdout
    );
    assert_eq!(std::fs::read(&pack_path).unwrap(), pack_bytes);
    assert_eq!(std::fs::read(&settle_path).unwrap(), settle_bytes);

    let changed = ["run", "--config", "pipe.yaml", "--set", "settle.max_time_s=0.06"];
    let refused = sparge(dir, &changed).expect_failure("run with a changed settle key, no --force");
    assert!(
        refused.stderr.contains("settle.h5") && refused.stderr.contains("--force"),
        "stderr: {}",
        refused.stderr
    );
    assert_eq!(
        std::fs::read(&settle_path).unwrap(),
        settle_bytes,
        "settle.h5 must be unchanged without --force"
    );

    let forced = sparge(dir, &[&changed[..], &["--force"]].concat())
        .expect_ok("run --force with a changed settle key");
    assert!(
        forced.stdout.contains("Pack: up to date"),
        "pack must not re-run; stdout: {}",
        forced.stdout
    );
    assert!(
        !forced.stdout.contains("Settle: up to date"),
        "settle must re-run; stdout: {}",
        forced.stdout
    );
    assert_eq!(
        std::fs::read(&pack_path).unwrap(),
        pack_bytes,
        "pack.h5 must keep its bytes"
    );
    let settled = read(&settle_path);
    let config = sparge_pipe::config::load_str(&settled.config_yaml, "settle.h5", &[]).unwrap();
    assert_eq!(config.settle.max_time_s, 0.06);
    assert!(
        settled.state.time_s > 0.0595,
        "settled for the new max time: {}",
        settled.state.time_s
    );

    let third = sparge(dir, &changed).expect_ok("run again with the same --set");
    assert!(
        third.stdout.contains("Settle: up to date"),
        "stdout: {}",
        third.stdout
    );
}

/// `inspect` on a settle result prints the stage, the particle counts, the walls,
/// the measured porosity and the provenance chain, with "matches" for the parent's checksum;
/// on the pack file it says there is no parent; after the parent changes it reports
/// the mismatch.
#[test]
fn inspect_prints_stage_counts_porosity_and_provenance() {
    let tmp = support::binary::tempdir();
    let dir = tmp.path();
    quick_pipeline(dir);
    sparge(dir, &["run", "--config", "pipe.yaml"]).expect_ok("run");
    let out = sparge(dir, &["inspect", "out/settle.h5"])
        .expect_ok("inspect settle.h5")
        .stdout;
    for expected in [
        "stage:        settle (final)",
        "particles:    100 = 100 soil",
        "walls:        floor, x_min, x_max, y_min, y_max\n",
        "porosity",
        "provenance:",
        "1. pack.h5",
        "stage pack (final)",
        "SHA-256 matches",
    ] {
        assert!(out.contains(expected), "`{expected}` missing from:\n{out}");
    }
    let pack = sparge(dir, &["inspect", "out/pack.h5"])
        .expect_ok("inspect pack.h5")
        .stdout;
    assert!(
        pack.contains("stage:        pack (final)") && pack.contains("no parent"),
        "{pack}"
    );

    sparge(
        dir,
        &[
            "pack",
            "--config",
            "pipe.yaml",
            "--set",
            "seed=3",
            "-o",
            "out/pack.h5",
            "--force",
        ],
    )
    .expect_ok("repack");
    let out = sparge(dir, &["inspect", "out/settle.h5"])
        .expect_ok("inspect after repack")
        .stdout;
    assert!(
        out.contains("MISMATCH"),
        "a changed parent must be reported:\n{out}"
    );
}

/// A bad `SPARGE_MIN_SHARE_WORK` (the least work a thread gets per step) is a
/// clear error naming the variable and what it takes, before anything runs.
#[test]
fn a_bad_share_size_in_the_environment_is_a_clear_error() {
    let tmp = support::binary::tempdir();
    for bad in ["0", "many", "-5"] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_sparge-pipe"))
            .args(["inspect", "missing.h5"])
            .current_dir(tmp.path())
            .env("SPARGE_MIN_SHARE_WORK", bad)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "SPARGE_MIN_SHARE_WORK={bad} must fail");
        assert!(
            stderr.contains("SPARGE_MIN_SHARE_WORK") && stderr.contains("at least 1"),
            "{bad}: {stderr}"
        );
    }
}

/// Output into a pipe whose reader is gone (`sparge-pipe config defaults | head -1`)
/// ends the program by SIGPIPE, quietly, as any Unix tool: no panic and backtrace.
/// The reader is closed before the program starts, so its first print meets it.
#[test]
fn a_closed_output_pipe_ends_the_program_quietly() {
    use std::os::unix::process::ExitStatusExt;
    let (reader, writer) = std::io::pipe().expect("a pipe");
    drop(reader);
    let out = binary()
        .args(["config", "defaults"])
        .env("RUST_BACKTRACE", "0")
        .stdout(writer)
        .stderr(std::process::Stdio::piped())
        .output()
        .expect("run sparge-pipe");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.signal(),
        Some(libc::SIGPIPE),
        "{:?}: {stderr}",
        out.status
    );
    assert!(stderr.is_empty(), "{stderr}");
}
