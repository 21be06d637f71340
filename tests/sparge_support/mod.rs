//! Helpers of the `sparge` stage tests: a tiny settled input made by the real
//! `pack` and `settle` stages, runs of the real `sparge` stage (library or binary),
//! and readers of the result file (the checkpoint, the sparge record, a scan of
//! every float in a file).
//!
//! The scene is small so that every test is quick: a 0.06 × 0.04 × 0.10 m box, the
//! water surface at 0.03 m, 200 soil grains of 5 mm diameter packed by RSA in the
//! bottom 2 cm (solid fraction ≈ 0.27, so about fourteen grains cut the default
//! 1 cm nozzle box) and settled briefly (`settle.max_time_s` = 0.01 s: the result
//! is not converged, which is a valid input; in `sparge` the soil is fixed anyway).
//! A free bubble takes about 0.012 s to vent. The time step is the automatic one
//! with a safety of 0.25 (instead of 0.05): these tests check bookkeeping, walls,
//! determinism and instability handling, not restitution, and five times fewer
//! steps keep them fast.
#![allow(dead_code, reason = "each test binary uses a different part of the helpers")]

use sparge_pipe::checkpoint::{self, Checkpoint};
use sparge_pipe::config::{self, Config, PackAmount, SizeDistribution, TimeStepConfig};
use sparge_pipe::math::Aabb;
use sparge_pipe::math::Vec3;
use sparge_pipe::particles::{ParticleKind, Particles};
use sparge_pipe::stages::pack::pack_to_file;
use sparge_pipe::stages::settle::{settle, SettleEnd, SettleOptions};
use sparge_pipe::stages::sparge::record::{read_record, Record};
use sparge_pipe::stages::sparge::{sparge, SpargeEnd, SpargeOptions};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Water surface height of the test scene, m.
pub const SURFACE_Z_M: f64 = 0.03;

/// The test scene (see the module doc), validated. Sparge settings: one injection
/// due every 2e-5 s (a quarter of the default rate), 0.01 s of sparging,
/// checkpoints (with a bubble snapshot) every 0.005 s.
pub fn scene_config() -> Config {
    let mut c = Config {
        seed: 7,
        ..Config::default()
    };
    c.r#box.x_m = 0.06;
    c.r#box.y_m = 0.04;
    c.r#box.z_m = 0.10;
    c.water.surface_z_m = Some(SURFACE_Z_M);
    c.soil.size = SizeDistribution::Monosize { radius_m: 2.5e-3 };
    c.pack.amount = PackAmount::Count(200);
    c.pack.region.z_max_m = Some(0.02);
    c.settle.max_time_s = 0.01;
    c.settle.min_time_s = 0.005;
    c.settle.checkpoint_interval_s = 1.0;
    c.numerics.time_step = TimeStepConfig::Auto { safety: 0.25 };
    c.sparge.injection_interval_s = 2e-5;
    c.sparge.max_time_s = 0.01;
    c.sparge.checkpoint_interval_s = 0.005;
    c.sparge.counters_every_steps = 100;
    c.sparge.trajectory_every_steps = 50;
    checked(c)
}

/// Validates a configuration through the same path as a file (YAML round trip).
pub fn checked(c: Config) -> Config {
    config::load_str(&config::to_yaml(&c), "test config", &[]).expect("test configuration is valid")
}

/// Packs and settles `config` into `dir/settled.h5` with the real stages; returns
/// its path.
pub fn make_settled(dir: &Path, config: &Config) -> PathBuf {
    let packed = dir.join("packed.h5");
    let settled = dir.join("settled.h5");
    pack_to_file(config, &packed, false).expect("pack");
    let options = SettleOptions {
        input: packed,
        resume: false,
        config: None,
        output: settled.clone(),
        force: false,
        stop_at_step: None,
        wall_time_limit: None,
    };
    match settle(&options).expect("settle") {
        SettleEnd::Finished(_) => settled,
        SettleEnd::Paused { .. } => panic!("settle paused without being asked to"),
    }
}

/// Options of a fresh sparge run of `input` into `output`.
pub fn options(input: &Path, output: &Path, config: Option<Config>) -> SpargeOptions {
    SpargeOptions {
        input: input.to_path_buf(),
        resume: false,
        config,
        output: output.to_path_buf(),
        force: false,
        stop_at_step: None,
        wall_time_limit: None,
    }
}

/// Runs sparge through the library to the end; panics if it paused or failed.
pub fn run_to_end(options: &SpargeOptions) -> sparge_pipe::stages::sparge::SpargeReport {
    match sparge(options) {
        Ok(SpargeEnd::Finished(r)) => r,
        Ok(SpargeEnd::Paused { step, .. }) => panic!("paused at step {step} without being asked to"),
        Err(e) => panic!("sparge failed: {e:#}"),
    }
}

/// A sparge result file read back: the checkpoint and the sparge record.
pub struct SpargeFile {
    /// Particles, contacts, provenance, measurements.
    pub ckpt: Checkpoint,
    /// Exits, trajectories, counters, snapshots, injection bookkeeping.
    pub record: Record,
}

/// Reads a sparge result or periodic checkpoint.
pub fn read_sparge(path: &Path) -> SpargeFile {
    let ckpt = checkpoint::read(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    let file = hdf5::File::open(path).expect("open result");
    let record = read_record(&file).expect("read the sparge record");
    SpargeFile { ckpt, record }
}

/// The box interior of a configuration.
pub fn interior(c: &Config) -> Aabb {
    let b = &c.r#box;
    Aabb {
        min_m: Vec3::new(-b.x_m / 2.0, -b.y_m / 2.0, 0.0),
        max_m: Vec3::new(b.x_m / 2.0, b.y_m / 2.0, b.z_m),
    }
}

/// True when the point lies inside the box (bounds included).
pub fn inside(p: Vec3, b: &Aabb) -> bool {
    (0..3).all(|k| p.axis(k) >= b.min_m.axis(k) && p.axis(k) <= b.max_m.axis(k))
}

/// Distance from a point to a box (0 inside), m.
pub fn distance_to_box_m(p: Vec3, b: &Aabb) -> f64 {
    let d = |k: usize| {
        (b.min_m.axis(k) - p.axis(k))
            .max(0.0)
            .max(p.axis(k) - b.max_m.axis(k))
    };
    Vec3::new(d(0), d(1), d(2)).norm()
}

/// The bubble radius of a monosize configuration, m.
pub fn bubble_radius_m(c: &Config) -> f64 {
    match c.bubble.size {
        SizeDistribution::Monosize { radius_m } => radius_m,
        SizeDistribution::Uniform { .. } => panic!("the tests use monosize bubbles"),
    }
}

/// Indices of the particles of one kind.
pub fn of_kind(p: &Particles, kind: ParticleKind) -> Vec<usize> {
    (0..p.len()).filter(|&i| p.kind[i] == kind).collect()
}

/// Every float value (datasets and attributes, in every group) of an HDF5 file that
/// is not finite, as "path: count" lines; also returns how many float values were
/// scanned.
pub fn non_finite_floats(path: &Path) -> (Vec<String>, usize) {
    fn is_float(dtype: &hdf5::Datatype) -> bool {
        matches!(dtype.to_descriptor(), Ok(hdf5::types::TypeDescriptor::Float(_)))
    }
    fn scan_attrs(loc: &hdf5::Location, name: &str, bad: &mut Vec<String>, scanned: &mut usize) {
        for a in loc.attr_names().expect("attribute names") {
            let attr = loc.attr(&a).expect("attribute");
            if is_float(&attr.dtype().expect("dtype")) {
                let v: Vec<f64> = attr.read_raw().expect("read float attribute");
                *scanned += v.len();
                let n = v.iter().filter(|x| !x.is_finite()).count();
                if n > 0 {
                    bad.push(format!("{name}@{a}: {n} non-finite"));
                }
            }
        }
    }
    fn walk(g: &hdf5::Group, bad: &mut Vec<String>, scanned: &mut usize) {
        scan_attrs(g, &g.name(), bad, scanned);
        for d in g.datasets().expect("datasets") {
            scan_attrs(&d, &d.name(), bad, scanned);
            if is_float(&d.dtype().expect("dtype")) {
                let v: Vec<f64> = d.read_raw().expect("read float dataset");
                *scanned += v.len();
                let n = v.iter().filter(|x| !x.is_finite()).count();
                if n > 0 {
                    bad.push(format!("{}: {n} non-finite", d.name()));
                }
            }
        }
        for sub in g.groups().expect("groups") {
            walk(&sub, bad, scanned);
        }
    }
    let file = hdf5::File::open(path).expect("open for scan");
    let (mut bad, mut scanned) = (Vec::new(), 0);
    walk(&file, &mut bad, &mut scanned);
    (bad, scanned)
}

/// The `sparge-pipe` binary with HDF5 file locking off (as in the scripts).
pub fn binary() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_sparge-pipe"));
    c.env("HDF5_USE_FILE_LOCKING", "FALSE");
    // Small scenes split across the threads too, so the parallel path is what runs.
    c.env("SPARGE_MIN_SHARE_WORK", "64");
    c
}

/// Runs the binary with `args`; panics with its output unless it succeeds.
pub fn run_binary(args: &[&str]) -> String {
    run_binary_with_status(args, 0)
}

/// Runs the binary, asserts it paused (exit status 75) and returns its stdout.
pub fn run_binary_paused(args: &[&str]) -> String {
    run_binary_with_status(args, i32::from(sparge_pipe::stages::EXIT_PAUSED))
}

fn run_binary_with_status(args: &[&str], status: i32) -> String {
    let out = binary().args(args).output().expect("run sparge-pipe");
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert!(
        out.status.code() == Some(status),
        "sparge-pipe {args:?} ended with {:?}, expected {status}:\n{stdout}\n{stderr}",
        out.status
    );
    stdout.into_owned()
}

/// Wall time of a closure, printed with a label.
pub fn timed<R>(label: &str, f: impl FnOnce() -> R) -> R {
    let t = std::time::Instant::now();
    let r = f();
    eprintln!("{label}: {:.2} s", t.elapsed().as_secs_f64());
    r
}
