//! Shared helpers of the whole-pipeline tests (`tests/pipeline_*.rs`,
//! `tests/cli_*.rs`): run the built `sparge-pipe` binary, write small pipeline
//! configurations into a temporary directory, read checkpoints and compare particle
//! state and contact history bit for bit.
//!
//! Every child process gets `HDF5_USE_FILE_LOCKING=FALSE`: HDF5 file locks
//! otherwise leak between the test process and the binaries it starts.

#![allow(dead_code, reason = "each test binary uses a different part of the helpers")]

use sparge_pipe::checkpoint::{self, Checkpoint};
use sparge_pipe::engine::ContactState;
use sparge_pipe::math::Vec3;
use sparge_pipe::particles::Particles;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::Once;

/// The binary under test.
pub const BIN: &str = env!("CARGO_BIN_EXE_sparge-pipe");

/// Sets `HDF5_USE_FILE_LOCKING=FALSE` for this (test) process too, once, before
/// the first HDF5 call of the test process.
pub fn init() {
    static ONCE: Once = Once::new();
    // Set once, before any thread of this process opens an HDF5 file.
    ONCE.call_once(|| std::env::set_var("HDF5_USE_FILE_LOCKING", "FALSE"));
}

/// What one run of the binary produced.
#[derive(Debug)]
pub struct Run {
    /// Exit code (None if killed by a signal).
    pub code: Option<i32>,
    /// Standard output.
    pub stdout: String,
    /// Standard error.
    pub stderr: String,
}

impl Run {
    /// True when the process exited with code 0.
    pub fn ok(&self) -> bool {
        self.code == Some(0)
    }
    /// Panics with both streams unless the run succeeded.
    pub fn expect_ok(self, what: &str) -> Run {
        assert!(
            self.ok(),
            "{what} failed ({:?})\nstdout:\n{}\nstderr:\n{}",
            self.code,
            self.stdout,
            self.stderr
        );
        self
    }
    /// Panics unless the run paused (exit status 75, `stages::EXIT_PAUSED`).
    pub fn expect_paused(self, what: &str) -> Run {
        assert!(
            self.code == Some(i32::from(sparge_pipe::stages::EXIT_PAUSED)),
            "{what} should pause with exit status 75 ({:?})\nstdout:\n{}\nstderr:\n{}",
            self.code,
            self.stdout,
            self.stderr
        );
        self
    }
    /// Panics unless the run failed (non-zero exit).
    pub fn expect_failure(self, what: &str) -> Run {
        assert!(
            self.code.is_some_and(|c| c != 0),
            "{what} should fail ({:?})\nstdout:\n{}\nstderr:\n{}",
            self.code,
            self.stdout,
            self.stderr
        );
        self
    }
}

/// Runs `sparge-pipe ARGS` in `dir` (relative paths are relative to it).
pub fn sparge(dir: &Path, args: &[&str]) -> Run {
    init();
    let out: Output = Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .env("HDF5_USE_FILE_LOCKING", "FALSE")
        // Small scenes split across the threads too, so the parallel path is what runs.
        .env("SPARGE_MIN_SHARE_WORK", "64")
        .output()
        .unwrap_or_else(|e| panic!("starting {BIN}: {e}"));
    Run {
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// A fresh temporary directory (removed when dropped).
pub fn tempdir() -> tempfile::TempDir {
    init();
    tempfile::Builder::new()
        .prefix("sparge-pipe-test-")
        .tempdir()
        .expect("temporary directory")
}

/// Writes `yaml` to `dir/name` and returns the path.
pub fn write_config(dir: &Path, name: &str, yaml: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, yaml).unwrap_or_else(|e| panic!("writing {}: {e}", path.display()));
    path
}

/// Reads a checkpoint, panicking with the file name on error.
pub fn read(path: &Path) -> Checkpoint {
    init();
    checkpoint::read(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()))
}

/// A measurement of a checkpoint, panicking if it is absent.
pub fn measurement(c: &Checkpoint, name: &str) -> f64 {
    *c.measurements
        .get(name)
        .unwrap_or_else(|| panic!("measurement {name} missing; have {:?}", c.measurements))
}

fn vec_bits(v: &[Vec3]) -> Vec<[u64; 3]> {
    v.iter()
        .map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
        .collect()
}

fn f64_bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Asserts that two particle sets are identical to the last bit of every f64
/// (positions, velocities, angular velocities, radii, masses) and in ids, kinds
/// and fixed flags.
pub fn assert_same_particle_bits(a: &Particles, b: &Particles, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: particle count");
    assert_eq!(a.id, b.id, "{what}: ids");
    assert_eq!(a.kind, b.kind, "{what}: kinds");
    assert_eq!(a.fixed, b.fixed, "{what}: fixed flags");
    assert_eq!(
        f64_bits(&a.radius_m),
        f64_bits(&b.radius_m),
        "{what}: radius bits"
    );
    assert_eq!(f64_bits(&a.mass_kg), f64_bits(&b.mass_kg), "{what}: mass bits");
    for (name, x, y) in [
        ("position", &a.position_m, &b.position_m),
        ("velocity", &a.velocity_m_s, &b.velocity_m_s),
        (
            "angular velocity",
            &a.angular_velocity_rad_s,
            &b.angular_velocity_rad_s,
        ),
    ] {
        let (xb, yb) = (vec_bits(x), vec_bits(y));
        if let Some(k) = (0..xb.len()).find(|&k| xb[k] != yb[k]) {
            panic!(
                "{what}: {name} bits differ first at particle id {} ({:?} vs {:?})",
                a.id[k], x[k], y[k]
            );
        }
    }
}

/// The bits of one contact's shear force and rolling moment.
type HistoryBits = [u64; 6];
/// Pair and wall contact histories as bits, each sorted by key.
type ContactBits = (Vec<([u64; 2], HistoryBits)>, Vec<((u64, u16), HistoryBits)>);

/// Bits of a contact history, sorted by key (the row order carries no meaning).
fn contact_bits(c: &ContactState) -> ContactBits {
    let h = |s: Vec3, m: Vec3| [s.x, s.y, s.z, m.x, m.y, m.z].map(f64::to_bits);
    let mut pairs: Vec<_> = c
        .pairs
        .iter()
        .map(|(k, v)| (*k, h(v.shear_force_n, v.rolling_moment_n_m)))
        .collect();
    let mut walls: Vec<_> = c
        .walls
        .iter()
        .map(|(k, v)| (*k, h(v.shear_force_n, v.rolling_moment_n_m)))
        .collect();
    pairs.sort();
    walls.sort();
    (pairs, walls)
}

/// Asserts that two contact histories hold the same contacts with the same bits.
pub fn assert_same_contact_bits(a: &ContactState, b: &ContactState, what: &str) {
    let (pa, wa) = contact_bits(a);
    let (pb, wb) = contact_bits(b);
    assert_eq!(pa.len(), pb.len(), "{what}: particle–particle contact count");
    assert_eq!(wa.len(), wb.len(), "{what}: particle–wall contact count");
    assert!(pa == pb, "{what}: particle–particle contact history differs");
    assert!(wa == wb, "{what}: particle–wall contact history differs");
}

/// Asserts that two checkpoints hold the same dynamic state: step, time and time
/// step bits, particle bits and contact history bits.
pub fn assert_same_state(a: &Checkpoint, b: &Checkpoint, what: &str) {
    assert_eq!(a.state.step, b.state.step, "{what}: step");
    assert_eq!(
        a.state.time_s.to_bits(),
        b.state.time_s.to_bits(),
        "{what}: time bits"
    );
    assert_eq!(a.state.dt_s.to_bits(), b.state.dt_s.to_bits(), "{what}: dt bits");
    assert_same_particle_bits(&a.state.particles, &b.state.particles, what);
    assert_same_contact_bits(&a.contacts, &b.contacts, what);
}

/// A small pipeline configuration for quick tests: `count` monosize grains of
/// radius 5 mm packed by RSA into the lower `pack_z_max_m` of a 6 × 6 cm box (the
/// grains fall onto each other within a few hundredths of a second), settling
/// bounded by `max_time_s`, plus `settle_extra` YAML lines (indented two spaces)
/// under `settle:`.
pub fn small_config(count: usize, pack_z_max_m: f64, max_time_s: f64, settle_extra: &str) -> String {
    scene_config(
        &Scene {
            count,
            pack_z_max_m,
            max_time_s,
            ..Scene::default()
        },
        settle_extra,
    )
}

/// The knobs of [`scene_config`].
#[derive(Clone, Debug)]
pub struct Scene {
    /// Grain radius, m.
    pub radius_m: f64,
    /// Box width in x and y, m.
    pub box_xy_m: f64,
    /// Box height, m.
    pub box_z_m: f64,
    /// Number of grains.
    pub count: usize,
    /// Top of the pack region, m.
    pub pack_z_max_m: f64,
    /// `settle.max_time_s`, s.
    pub max_time_s: f64,
    /// Soil–soil and soil–wall effective modulus, Pa (None: MODEL.md's 50 MPa).
    pub modulus_pa: Option<f64>,
    /// `settle.checkpoint_interval_s`, s.
    pub checkpoint_interval_s: f64,
}

impl Default for Scene {
    fn default() -> Self {
        Scene {
            radius_m: 0.005,
            box_xy_m: 0.06,
            box_z_m: 0.3,
            count: 100,
            pack_z_max_m: 0.06,
            max_time_s: 0.1,
            modulus_pa: None,
            checkpoint_interval_s: 0.01,
        }
    }
}

/// A pipeline configuration (pack then settle, output dir `out`, seed 7, automatic
/// time step with safety 0.2, no minimum settling time) for a [`Scene`], plus `settle_extra` YAML lines under `settle:`.
pub fn scene_config(s: &Scene, settle_extra: &str) -> String {
    let contacts = match s.modulus_pa {
        Some(e) => format!("contacts:\n  soil_soil: {{effective_modulus_pa: {e:e}}}\n  soil_wall: {{effective_modulus_pa: {e:e}}}\n"),
        None => String::new(),
    };
    format!(
        "version: 1
seed: 7
box: {{x_m: {xy}, y_m: {xy}, z_m: {z}}}
soil:
  size: {{kind: monosize, radius_m: {r}}}
{contacts}pack:
  amount: {{count: {count}}}
  region: {{z_min_m: 0.0, z_max_m: {zmax}}}
numerics:
  time_step: {{mode: auto, safety: 0.2}}
settle:
  max_time_s: {t}
  min_time_s: 0.0
  checkpoint_interval_s: {ci}
{settle_extra}
output:
  dir: out
  stages: [pack, settle]
",
        xy = s.box_xy_m,
        z = s.box_z_m,
        r = s.radius_m,
        count = s.count,
        zmax = s.pack_z_max_m,
        t = s.max_time_s,
        ci = s.checkpoint_interval_s,
    )
}
