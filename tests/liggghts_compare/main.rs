//! Cross-check of sparge-pipe against an established DEM code, LIGGGHTS-PUBLIC 3.8
//! (Debian's `liggghts` package), run on the same scenes (docs/LIGGGHTS.md).
//!
//! This file is the harness (running LIGGGHTS, the table of results); each scene is
//! a module of its own (`head_on`, `sliding`, `packing`, `bubble_grain`). Each test
//! builds a scene through the library API, runs the LIGGGHTS input of the
//! same scene from `tests/liggghts/` with the same parameters and time step (passed
//! with `-var`), measures both runs the same way and prints a table row per
//! quantity (`| scene | quantity | sparge-pipe | LIGGGHTS | analytic | rel. diff |`,
//! shown with `--nocapture`; `scripts/liggghts-compare` prints it).
//!
//! LIGGGHTS side: `pair_style gran model hooke/stiffness tangential history
//! absolute_damping on`, with k_n, k_t and the dashpots `gamma = 2 β sqrt(m_c k)`
//! set per atom-type pair from the MODEL.md §2 formulas. Its velocity-Verlet
//! `nve/sphere` and our leapfrog give the same positions step for step when the
//! run starts without contact force (the dashpot sees the half-step velocity in
//! both), so the two-body scenes agree to round-off, not just to the analytic
//! tolerance.
//!
//! Tolerances:
//! - head-on collisions: restitution and contact duration agree to 1e-6 (relative)
//!   between the codes (same algorithm; measured ~1e-12), and within 1 % of the
//!   analytic values at β = 0.1 (physics_collision.rs shows the larger dt error of
//!   β = 0.3 at the default step, which both codes share, so it is reported only);
//! - sliding to rolling: time to rolling and rolling speed agree to 1e-3 between the
//!   codes (the laws differ in small ways: LIGGGHTS caps the shear spring with the
//!   total normal force, dashpot included), and within 3 % / 1 % of 2 v0/(7 μ g) and
//!   5/7 v0;
//! - packing (statistical, chaotic): bed porosity and mean centre height agree
//!   within 3 %, mean coordination within 10 %.
//! - bubble under a fixed grain: departure time and deflection within 1e-5
//!   (frictionless) to 1e-3 (with friction; 1e-2 released near the rolling limit),
//!   the rise speed within 1e-6 of each other and of the Stokes velocity; a held
//!   bubble's overlap and angle within 1e-4 / 1e-3, its overlap within 1e-6 of
//!   F cos φ / k_n and its angle inside the rolling limit.
//!
//! When LIGGGHTS is missing the tests fail and say to run `scripts/test` (which
//! installs it), unless `SPARGE_SKIP_LIGGGHTS=1`, which turns them into a printed
//! skip. `LIGGGHTS=/path/to/binary` picks another binary; `SPARGE_LIGGGHTS_OUT=DIR`
//! keeps every LIGGGHTS run directory under DIR.

#[path = "../support/mod.rs"]
mod support;

mod bubble_grain;
mod head_on;
mod packing;
mod sliding;

use rand::{Rng, SeedableRng};
use sparge_pipe::config::Config;
use sparge_pipe::math::Vec3;
use sparge_pipe::particles::{ParticleKind, Particles};
use sparge_pipe::physics::contact_law::collision_duration_s;
use sparge_pipe::physics::contact_law::restitution_coefficient;
use sparge_pipe::physics::fluid::sphere_volume_m3;
use sparge_pipe::scene::{ContactKind, Wall};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use support::engine::*;

const SKIP_ENV: &str = "SPARGE_SKIP_LIGGGHTS";
const KEEP_ENV: &str = "SPARGE_LIGGGHTS_OUT";

// ---------------------------------------------------------------------------------
// Running LIGGGHTS
// ---------------------------------------------------------------------------------

/// The LIGGGHTS binary: `$LIGGGHTS` when set, else `liggghts` on the PATH.
fn find_liggghts() -> Option<PathBuf> {
    if let Some(path) = std::env::var_os("LIGGGHTS") {
        let path = PathBuf::from(path);
        assert!(path.is_file(), "LIGGGHTS={} is not a file", path.display());
        return Some(path);
    }
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|dir| dir.join("liggghts"))
        .find(|p| p.is_file())
}

/// The binary, or `None` (after printing a skip notice) when it is missing and
/// `SPARGE_SKIP_LIGGGHTS=1`. Panics when it is missing otherwise.
fn liggghts_or_skip(scene: &str) -> Option<PathBuf> {
    if let Some(bin) = find_liggghts() {
        return Some(bin);
    }
    if std::env::var(SKIP_ENV).as_deref() == Ok("1") {
        println!("SKIPPED {scene}: LIGGGHTS is not installed and {SKIP_ENV}=1 (no comparison made)");
        return None;
    }
    panic!(
        "LIGGGHTS not found (no `liggghts` on the PATH, LIGGGHTS unset): run scripts/test, which installs \
         Debian's `liggghts` package, or set {SKIP_ENV}=1 to skip the LIGGGHTS comparison"
    );
}

/// A LIGGGHTS run directory: a temporary one, or `$SPARGE_LIGGGHTS_OUT/<scene>`.
enum RunDir {
    Temp(tempfile::TempDir),
    Kept(PathBuf),
}

impl RunDir {
    fn new(scene: &str) -> RunDir {
        let scene: String = scene
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '.' {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        match std::env::var_os(KEEP_ENV) {
            Some(root) => {
                let dir = PathBuf::from(root).join(scene);
                std::fs::create_dir_all(&dir).expect("create the kept LIGGGHTS directory");
                RunDir::Kept(dir)
            }
            None => RunDir::Temp(
                tempfile::Builder::new()
                    .prefix(&format!("liggghts-{scene}-"))
                    .tempdir()
                    .expect("temporary directory"),
            ),
        }
    }
    fn path(&self) -> &Path {
        match self {
            RunDir::Temp(t) => t.path(),
            RunDir::Kept(p) => p,
        }
    }
}

/// A LIGGGHTS process started on one input of `tests/liggghts/`.
struct Run {
    dir: RunDir,
    input: &'static str,
    child: Child,
}

/// Number formatting for `-var`: full precision, and never a leading `-` (LIGGGHTS
/// would read it as a command-line switch).
fn num(x: f64) -> String {
    assert!(x >= 0.0, "LIGGGHTS -var values must not start with '-': {x}");
    format!("{x:.17e}")
}

/// Starts `liggghts -in tests/liggghts/<input> -var ...` in a fresh directory.
fn start(bin: &Path, scene: &str, input: &'static str, vars: &[(&str, String)]) -> Run {
    start_with_files(bin, scene, input, vars, &[])
}

/// As [`start`], first writing `files` (name, content) into the run directory.
fn start_with_files(
    bin: &Path,
    scene: &str,
    input: &'static str,
    vars: &[(&str, String)],
    files: &[(&str, String)],
) -> Run {
    let dir = RunDir::new(scene);
    for (name, content) in files {
        std::fs::write(dir.path().join(name), content).expect("write a LIGGGHTS input file");
    }
    let input_path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/liggghts")
        .join(input);
    let mut cmd = Command::new(bin);
    cmd.current_dir(dir.path()).arg("-in").arg(&input_path).args([
        "-log",
        "log.liggghts",
        "-screen",
        "none",
        "-nocite",
    ]);
    for (name, value) in vars {
        cmd.arg("-var").arg(name).arg(value);
    }
    let child = cmd
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start {}: {e}", bin.display()));
    Run { dir, input, child }
}

impl Run {
    /// Waits for the run; panics with the end of its log if it failed. Returns the
    /// LIGGGHTS version line.
    fn finish(&mut self) -> String {
        let status = self.child.wait().expect("wait for LIGGGHTS");
        let log = std::fs::read_to_string(self.dir.path().join("log.liggghts")).unwrap_or_default();
        if !status.success() || log.contains("ERROR") {
            let tail: Vec<&str> = log.lines().rev().take(15).collect();
            panic!(
                "LIGGGHTS failed on {} ({status}) in {}:\n{}",
                self.input,
                self.dir.path().display(),
                tail.into_iter().rev().collect::<Vec<_>>().join("\n")
            );
        }
        log.lines()
            .next()
            .unwrap_or("LIGGGHTS (version unknown)")
            .trim()
            .to_string()
    }
    /// The numeric rows of an output file (lines starting with `#` or a letter skipped).
    fn rows(&self, name: &str) -> Vec<Vec<f64>> {
        let text = std::fs::read_to_string(self.dir.path().join(name))
            .unwrap_or_else(|e| panic!("LIGGGHTS output {name} of {}: {e}", self.input));
        text.lines()
            .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
            .filter_map(|l| {
                l.split_whitespace()
                    .map(|w| w.parse::<f64>().ok())
                    .collect::<Option<Vec<f64>>>()
            })
            .collect()
    }
}

// ---------------------------------------------------------------------------------
// Reporting
// ---------------------------------------------------------------------------------

/// Prints one row of the comparison table and returns |ours − theirs| / |theirs|.
fn row(scene: &str, quantity: &str, ours: f64, theirs: f64, analytic: Option<f64>) -> f64 {
    let diff = rel_err(ours, theirs);
    let analytic = analytic.map_or("—".to_string(), |a| format!("{a:.8e}"));
    println!("| {scene} | {quantity} | {ours:.8e} | {theirs:.8e} | {analytic} | {diff:.2e} |");
    diff
}
