//! The scene of the `sparge` stage tests: a tiny settled input made by the real
//! `pack` and `settle` stages, runs of the real `sparge` stage through the library,
//! and the result file read back (the checkpoint and the sparge record).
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

use sparge_pipe::checkpoint::{self, Checkpoint};
use sparge_pipe::config::{self, Config, PackAmount, SizeDistribution, TimeStepConfig};
use sparge_pipe::math::{Aabb, Vec3};
use sparge_pipe::particles::{ParticleKind, Particles};
use sparge_pipe::stages::pack::pack_to_file;
use sparge_pipe::stages::settle::{settle, SettleEnd, SettleOptions};
use sparge_pipe::stages::sparge::record::{read_record, Record};
use sparge_pipe::stages::sparge::{sparge, SpargeEnd, SpargeOptions};
use std::path::{Path, PathBuf};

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
