//! The harness of the hostile-input catalogue (`tests/hostile_*.rs`, issue 15): a
//! shared directory of small fixtures (a real pack, settle and sparge result made
//! by the stages, a synthetic sparge result, tampered copies), and a table runner
//! that starts the built binary once per case and checks its exact outcome.
//!
//! Every case must end deliberately: exit status 0 (done), 1 (refused, one line
//! `error: …`), 2 (command line refused by clap) or 75 (paused), never a signal,
//! and stderr never holds `panicked` or an HDF5 error dump (`HDF5-DIAG`).

use super::binary::{run_in, tempdir, Run};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// What a case must do.
#[derive(Clone, Copy, Debug)]
pub enum Expect {
    /// Exit 1 with `error:` and this text on stderr.
    Fails(&'static str),
    /// Exit 2 (the argument parser refused) with this text on stderr.
    Usage(&'static str),
    /// Exit 0 with this text on stdout.
    Ok(&'static str),
    /// Exit 0 with this warning text on stderr.
    Warns(&'static str),
    /// Exit 75 (paused) with this text on stdout or stderr.
    Pauses(&'static str),
}

/// One line of a catalogue: a name, the arguments (`{out}` is replaced by an
/// output path unique to the case), and the outcome.
pub type Case = (&'static str, &'static [&'static str], Expect);

/// Why a run does not meet `expect` (`None`: it does).
pub fn mismatch(run: &Run, expect: Expect) -> Option<String> {
    if run.stderr.contains("panicked") || run.stderr.contains("HDF5-DIAG") {
        return Some("panicked or dumped an HDF5 error stack".into());
    }
    let (code, stream, text) = match expect {
        Expect::Fails(t) => (1, &run.stderr, t),
        Expect::Usage(t) => (2, &run.stderr, t),
        Expect::Ok(t) => (0, &run.stdout, t),
        Expect::Warns(t) => (0, &run.stderr, t),
        Expect::Pauses(t) => (75, &run.stdout, t),
    };
    if run.code != Some(code) {
        return Some(format!("exit status {:?}, expected {code}", run.code));
    }
    if let Expect::Fails(_) = expect {
        if !run.stderr.lines().any(|l| l.starts_with("error: ")) {
            return Some("no `error: ` line".into());
        }
    }
    let haystack = if matches!(expect, Expect::Pauses(_)) {
        format!("{}{}", run.stdout, run.stderr)
    } else {
        stream.clone()
    };
    (!haystack.contains(text)).then(|| format!("expected {text:?} in the output"))
}

/// Runs every case in `dir` and fails listing every case that did not behave.
pub fn run_table(dir: &Path, cases: &[Case]) {
    run_table_env(dir, cases, &[]);
}

/// [`run_table`] with extra environment variables.
pub fn run_table_env(dir: &Path, cases: &[Case], env: &[(&str, &str)]) {
    let mut names = std::collections::BTreeSet::new();
    let mut failures = Vec::new();
    for (name, args, expect) in cases {
        assert!(names.insert(*name), "case {name} listed twice");
        let out = format!("out-{name}.h5");
        let args: Vec<String> = args.iter().map(|a| a.replace("{out}", &out)).collect();
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let run = run_in(dir, &args, env);
        if let Some(why) = mismatch(&run, *expect) {
            failures.push(format!(
                "{name}: {why}\n  args: {args:?}\n  status: {:?}\n  stdout: {}\n  stderr: {}",
                run.code,
                run.stdout.trim(),
                run.stderr.trim()
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases misbehaved:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

/// The configuration of the small scene of the fixtures (200 grains of 2.5 mm
/// radius in a 0.06 × 0.04 × 0.10 m box, 0.004 s of settling and of sparging: the
/// scene of `tests/support/sparge.rs`, shorter).
pub const SCENE_YAML: &str = "\
seed: 7
box: {x_m: 0.06, y_m: 0.04, z_m: 0.10}
water: {surface_z_m: 0.03}
soil:
  size: {kind: monosize, radius_m: 2.5e-3}
pack:
  amount: {count: 200}
  region: {z_max_m: 0.02}
settle: {max_time_s: 0.004, min_time_s: 0.002, checkpoint_interval_s: 1.0}
numerics:
  time_step: {mode: auto, safety: 0.25}
sparge:
  injection_interval_s: 2.0e-5
  max_time_s: 0.004
  checkpoint_interval_s: 0.002
  counters_every_steps: 100
  trajectory_every_steps: 50
";

/// The shared fixture directory, made once per test binary: `scene.yaml`,
/// `pack.h5`, `settle.h5`, `sparge.h5` made by the binary from it.
/// `SPARGE_HOSTILE_FIXTURES=DIR` reuses a directory made so by the same build
/// (to run several catalogue files without making the fixtures each time).
pub fn fixtures() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = tempdir().keep();
        if let Some(made) = std::env::var_os("SPARGE_HOSTILE_FIXTURES").map(PathBuf::from) {
            if made.join("sparge.h5").is_file() {
                for f in ["scene.yaml", "pack.h5", "settle.h5", "sparge.h5"] {
                    std::fs::copy(made.join(f), dir.join(f)).unwrap();
                }
                return dir;
            }
        }
        std::fs::write(dir.join("scene.yaml"), SCENE_YAML).unwrap();
        for args in [
            &["pack", "-c", "scene.yaml", "-o", "pack.h5"][..],
            &["settle", "pack.h5", "-o", "settle.h5"],
            &["sparge", "settle.h5", "-o", "sparge.h5"],
        ] {
            let run = run_in(&dir, args, &[]);
            assert_eq!(run.code, Some(0), "fixture {args:?}: {}", run.stderr);
        }
        dir
    })
}

/// Copies fixture `name` to `dir/new_name` and returns the new path.
pub fn copy_fixture(dir: &Path, name: &str, new_name: &str) -> PathBuf {
    let to = dir.join(new_name);
    std::fs::copy(fixtures().join(name), &to).unwrap_or_else(|e| panic!("copying {name}: {e}"));
    to
}
