//! The harness of the hostile-input catalogue (`tests/hostile_*.rs`, issue 15): a
//! shared directory of small fixtures (a real pack, settle and sparge result made
//! by the stages, a synthetic sparge result, tampered copies), and a table runner
//! that starts the built binary once per case and checks its exact outcome.
//!
//! Every case must end deliberately: exit status 0 (done), 1 (refused, one line
//! `error: …`), 2 (command line refused by clap) or 75 (paused), never a signal,
//! and stderr never holds `panicked` or an HDF5 error dump (`HDF5-DIAG`).
#![allow(dead_code, reason = "each test binary uses a different part of the helpers")]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// The binary under test.
pub const BIN: &str = env!("CARGO_BIN_EXE_sparge-pipe");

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

/// The result of one run of the binary.
#[derive(Debug)]
pub struct Run {
    /// Exit status; `None` when killed by a signal.
    pub code: Option<i32>,
    /// Standard output.
    pub stdout: String,
    /// Standard error.
    pub stderr: String,
}

/// Runs the binary in `dir` with `args` and extra environment variables.
pub fn run_in(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> Run {
    let mut cmd = Command::new(BIN);
    cmd.args(args)
        .current_dir(dir)
        .env("HDF5_USE_FILE_LOCKING", "FALSE")
        .env("RUST_BACKTRACE", "0")
        .env("SPARGE_MIN_SHARE_WORK", "64");
    for (k, v) in env {
        cmd.env(k, v);
    }
    let out = cmd.output().unwrap_or_else(|e| panic!("starting {BIN}: {e}"));
    Run {
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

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

/// A fresh temporary directory.
pub fn tempdir() -> tempfile::TempDir {
    std::env::set_var("HDF5_USE_FILE_LOCKING", "FALSE");
    tempfile::Builder::new()
        .prefix("sparge-pipe-hostile-")
        .tempdir()
        .expect("temporary directory")
}

/// The configuration of the small scene of the fixtures (200 grains of 2.5 mm
/// radius in a 0.06 × 0.04 × 0.10 m box, 0.004 s of settling and of sparging: the
/// scene of `tests/sparge_support`, shorter).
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

/// Rewrites one value of dataset `dataset` (e.g. `particles/position_m`) of the
/// checkpoint at `path`: element `index` of its values in storage order, of the
/// dataset's own type (`f64`, `u64`, `u8`).
pub fn tamper<T: hdf5::H5Type>(path: &Path, dataset: &str, index: usize, value: T) {
    let file = hdf5::File::open_rw(path).unwrap();
    let ds = file.dataset(dataset).unwrap();
    let mut v: Vec<T> = ds.read_raw().unwrap();
    v[index] = value;
    let a = ndarray::ArrayD::from_shape_vec(ds.shape(), v).unwrap();
    ds.write(a.view()).unwrap();
}

/// Replaces a string attribute of the root group.
pub fn set_root_str_attr(path: &Path, name: &str, value: &str) {
    set_root_attr(path, name, value.parse::<hdf5::types::VarLenUnicode>().unwrap());
}

/// Replaces a scalar attribute of the root group (any type).
pub fn set_root_attr<T: hdf5::H5Type>(path: &Path, name: &str, value: T) {
    let file = hdf5::File::open_rw(path).unwrap();
    if file.attr_names().unwrap().iter().any(|n| n == name) {
        file.delete_attr(name).unwrap();
    }
    file.new_attr::<T>()
        .shape(())
        .create(name)
        .unwrap()
        .write_scalar(&value)
        .unwrap();
}

/// Removes a root attribute.
pub fn delete_root_attr(path: &Path, name: &str) {
    hdf5::File::open_rw(path).unwrap().delete_attr(name).unwrap();
}

/// Removes dataset `name` of group `group`.
pub fn delete_dataset(path: &Path, group: &str, name: &str) {
    let file = hdf5::File::open_rw(path).unwrap();
    file.group(group).unwrap().unlink(name).unwrap();
}

/// Replaces a 1-D f64 dataset with `values` (any length).
pub fn replace_f64(path: &Path, group: &str, name: &str, values: &[f64]) {
    let file = hdf5::File::open_rw(path).unwrap();
    let g = file.group(group).unwrap();
    g.unlink(name).unwrap();
    g.new_dataset_builder().with_data(values).create(name).unwrap();
}

/// Cuts the file at `path` to `fraction` of its length.
pub fn truncate(path: &Path, fraction: f64) {
    let len = std::fs::metadata(path).unwrap().len();
    let f = std::fs::OpenOptions::new().write(true).open(path).unwrap();
    f.set_len((len as f64 * fraction) as u64).unwrap();
}

/// Replaces the contact pairs of a checkpoint with `ids`, each with the shear
/// force `shear` and no rolling moment.
pub fn set_pairs(path: &Path, ids: &[[u64; 2]], shear: [f64; 3]) {
    let file = hdf5::File::open_rw(path).unwrap();
    let g = file.group("contacts").unwrap();
    for name in ["pair_ids", "pair_shear_force_n", "pair_rolling_moment_n_m"] {
        g.unlink(name).unwrap();
    }
    let n = ids.len();
    let flat: Vec<u64> = ids.iter().flatten().copied().collect();
    let a = ndarray::Array2::from_shape_vec((n, 2), flat).unwrap();
    g.new_dataset_builder()
        .with_data(a.view())
        .create("pair_ids")
        .unwrap();
    let s = ndarray::Array2::from_shape_vec((n, 3), shear.repeat(n)).unwrap();
    g.new_dataset_builder()
        .with_data(s.view())
        .create("pair_shear_force_n")
        .unwrap();
    let r = ndarray::Array2::<f64>::zeros((n, 3));
    g.new_dataset_builder()
        .with_data(r.view())
        .create("pair_rolling_moment_n_m")
        .unwrap();
}
