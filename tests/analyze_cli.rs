//! `sparge-pipe analyze` as a user runs it: a sweep over three results writes its
//! table and plots, and a missing sweep key is an error naming file and key.
//!
//! These tests spawn the binary. HDF5 opens files without close-on-exec and locks
//! them, so a child spawned while another test of this process holds an HDF5 file
//! open inherits the lock and makes later opens fail ("unable to lock file"). The
//! tests here therefore run one at a time under [`SERIAL`].

mod support;

use sparge_pipe::analyze::plot;
use std::sync::Mutex;
use support::synthetic::{check_figures, plume};

static SERIAL: Mutex<()> = Mutex::new(());

#[test]
fn sweep_over_three_results_through_the_cli() {
    let _guard = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let tmp = tempfile::tempdir().unwrap();
    let mut files = Vec::new();
    for (i, (por, spread)) in [(0.45, 0.2), (0.35, 0.1), (0.40, 0.15)].iter().enumerate() {
        let p = tmp.path().join(format!("run{i}.h5"));
        plume(
            10 + i as u64,
            *spread,
            &format!("pack:\n  amount:\n    porosity: {por}\n"),
        )
        .write(&p);
        files.push(p);
    }
    let out = tmp.path().join("sweep");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_sparge-pipe"))
        .arg("analyze")
        .args(&files)
        .arg("-o")
        .arg(&out)
        .args([
            "--sweep-key",
            "pack.amount.porosity",
            "--bootstrap",
            "20",
            "--no-svg",
        ])
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let stdout = String::from_utf8_lossy(&status.stdout);
    assert!(stdout.contains("pack.amount.porosity"), "{stdout}");
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 4, "{csv}");
    assert!(lines[0].starts_with("pack.amount.porosity,"));
    // Sorted by the swept value.
    assert!(
        lines[1].starts_with("0.35,") && lines[3].starts_with("0.45,"),
        "{csv}"
    );
    check_figures(&out, &["sweep_alpha", "sweep_width"]);
    for i in 0..3 {
        check_figures(&out.join(format!("run{i}")), &plot::FIGURES);
    }
}

#[test]
fn sweep_key_missing_is_an_error_naming_file_and_key() {
    let _guard = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let tmp = tempfile::tempdir().unwrap();
    let a = tmp.path().join("a.h5");
    let b = tmp.path().join("b.h5");
    plume(1, 0.1, "").write(&a);
    plume(2, 0.1, "").write(&b);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_sparge-pipe"))
        .arg("analyze")
        .args([&a, &b])
        .arg("-o")
        .arg(tmp.path().join("o"))
        .args(["--sweep-key", "pack.amount.porosity"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("pack.amount.porosity") && err.contains("a.h5"),
        "{err}"
    );
}

/// An earlier analysis is a result: a second `analyze` into its directory fails,
/// names `--force` and leaves the summary's bytes as they were; with `--force` it
/// replaces them (here with another share, so the summary changes).
#[test]
fn an_earlier_analysis_is_replaced_only_with_force() {
    let _guard = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let tmp = tempfile::tempdir().unwrap();
    let result = tmp.path().join("r.h5");
    plume(3, 0.1, "").write(&result);
    let out = tmp.path().join("analysis");
    let analyze = |extra: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_sparge-pipe"))
            .arg("analyze")
            .arg(&result)
            .arg("-o")
            .arg(&out)
            .args(["--bootstrap", "20", "--no-svg"])
            .args(extra)
            .output()
            .unwrap()
    };
    let first = analyze(&[]);
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let summary = std::fs::read(out.join("summary.csv")).unwrap();
    let again = analyze(&["--share", "0.8"]);
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(!again.status.success() && err.contains("--force"), "{err}");
    assert_eq!(std::fs::read(out.join("summary.csv")).unwrap(), summary);
    let forced = analyze(&["--share", "0.8", "--force"]);
    assert!(
        forced.status.success(),
        "{}",
        String::from_utf8_lossy(&forced.stderr)
    );
    assert_ne!(std::fs::read(out.join("summary.csv")).unwrap(), summary);
}
