//! Cross-check of sparge-pipe against an established DEM code, LIGGGHTS-PUBLIC 3.8
//! (Debian's `liggghts` package), run on the same scenes (docs/LIGGGHTS.md).
//!
//! Each test builds a scene through the library API, runs the LIGGGHTS input of the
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

mod common;

use common::*;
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

// ---------------------------------------------------------------------------------
// Scene 1: head-on collision of two spheres
// ---------------------------------------------------------------------------------

/// The collision seen in a series of (time, gap, opening rate) samples after each
/// step, measured as `common::observe_collision` does.
fn collision_from_series(samples: &[(f64, f64, f64)], before: (f64, f64, f64)) -> Collision {
    let (mut previous_time, mut previous_gap, mut previous_rate) = before;
    assert!(previous_gap > 0.0, "the bodies must start apart");
    let mut start: Option<(f64, f64)> = None;
    let mut steps_in_contact = 0;
    for &(t, g, rate) in samples {
        let crossing = previous_time + (t - previous_time) * previous_gap / (previous_gap - g);
        match start {
            None if g < 0.0 => {
                start = Some((crossing, -previous_rate));
                steps_in_contact = 1;
            }
            Some((start_s, approach_speed_m_s)) if g >= 0.0 => {
                return Collision {
                    start_s,
                    end_s: crossing,
                    approach_speed_m_s,
                    separation_speed_m_s: rate,
                    steps_in_contact,
                }
            }
            Some(_) => steps_in_contact += 1,
            None => {}
        }
        (previous_time, previous_gap, previous_rate) = (t, g, rate);
    }
    panic!("no complete collision in the LIGGGHTS output (started: {start:?})");
}

struct PairCase {
    name: &'static str,
    radii_m: [f64; 2],
    densities: [f64; 2],
    beta: f64,
    /// Assert the analytic values within 1 % (β = 0.1 only, see the module doc).
    check_analytic: bool,
}

const APPROACH_M_S: f64 = 0.1;

/// One head-on collision in both codes, compared and asserted; returns the LIGGGHTS version line.
fn compare_pair(bin: &Path, case: &PairCase) -> String {
    let pair = head_on_pair(
        case.radii_m,
        case.densities,
        case.beta,
        APPROACH_M_S,
        default_safety(),
        10.5,
    );
    let p = &pair.config.contacts.soil_soil;
    let (modulus, kappa, friction) = (p.effective_modulus_pa, p.stiffness_ratio, p.friction);
    let ([r1, r2], [m1, m2], dt, gap) = (case.radii_m, pair.masses_kg, pair.dt_s, pair.gap_m);
    let k_n = PI * r1.min(r2).powi(2) * modulus / (r1 + r2);
    let m_c = m1 * m2 / (m1 + m2);
    let duration = collision_duration_s(k_n, m_c, case.beta);
    let nsteps = ((gap / APPROACH_M_S + 2.0 * duration) / dt).ceil() as u64;

    let mut run = start(
        bin,
        &format!("pair_collision_{}", case.name.replace("β=", "beta")),
        "pair_collision.in",
        &[
            ("r1", num(r1)),
            ("r2", num(r2)),
            ("rho1", num(case.densities[0])),
            ("rho2", num(case.densities[1])),
            ("E", num(modulus)),
            ("kappa", num(kappa)),
            ("beta", num(case.beta)),
            ("mu", num(friction)),
            ("v", num(APPROACH_M_S)),
            ("dt", num(dt)),
            ("gap", num(gap)),
            ("nsteps", nsteps.to_string()),
            ("out", "pair.txt".to_string()),
        ],
    );
    let mut e = engine(pair.scene, pair.particles, dt);
    let ours = with_threads(1, || {
        observe_collision(&mut e, pair_gap, pair_opening_rate, 10 * nsteps)
    });
    let version = run.finish();
    let series: Vec<(f64, f64, f64)> = run
        .rows("pair.txt")
        .iter()
        .map(|r| (r[0] * dt, r[1], r[2]))
        .collect();
    let theirs = collision_from_series(&series, (0.0, gap, -APPROACH_M_S));

    let scene_name = format!("1 head-on {}", case.name);
    let restitution = restitution_coefficient(case.beta);
    let d_e = row(
        &scene_name,
        "restitution e",
        ours.restitution(),
        theirs.restitution(),
        Some(restitution),
    );
    let d_t = row(
        &scene_name,
        "contact duration, s",
        ours.duration_s(),
        theirs.duration_s(),
        Some(duration),
    );
    row(
        &scene_name,
        "steps in contact",
        ours.steps_in_contact as f64,
        theirs.steps_in_contact as f64,
        None,
    );
    assert!(
        d_e < 1e-6,
        "{}: restitution differs from LIGGGHTS by {d_e:.3e}",
        case.name
    );
    assert!(
        d_t < 1e-6,
        "{}: contact duration differs from LIGGGHTS by {d_t:.3e}",
        case.name
    );
    if case.check_analytic {
        for (what, value, expected) in [
            ("restitution", ours.restitution(), restitution),
            ("duration", ours.duration_s(), duration),
        ] {
            assert!(
                rel_err(value, expected) < 0.01,
                "{}: {what} off the analytic value by more than 1 %",
                case.name
            );
        }
    }
    version
}

fn pair_gap(p: &Particles) -> f64 {
    (p.position_m[1] - p.position_m[0]).norm() - p.radius_m[0] - p.radius_m[1]
}

fn pair_opening_rate(p: &Particles) -> f64 {
    let n = p.position_m[1] - p.position_m[0];
    (p.velocity_m_s[1] - p.velocity_m_s[0]).dot(n / n.norm())
}

/// Scene 1: restitution and contact duration of head-on collisions (equal soil
/// spheres at β = 0.1 and 0.3, unequal radii and densities at β = 0.1), at the
/// engine's default time step, against LIGGGHTS and the analytic values.
#[test]
fn head_on_collisions_match_liggghts() {
    let Some(bin) = liggghts_or_skip("head-on collisions") else {
        return;
    };
    let cases = [
        PairCase {
            name: "equal β=0.1",
            radii_m: [8e-4; 2],
            densities: [1650.0; 2],
            beta: 0.1,
            check_analytic: true,
        },
        PairCase {
            name: "equal β=0.3",
            radii_m: [8e-4; 2],
            densities: [1650.0; 2],
            beta: 0.3,
            check_analytic: false,
        },
        PairCase {
            name: "unequal β=0.1",
            radii_m: [8e-4, 1.3e-3],
            densities: [1650.0, 2650.0],
            beta: 0.1,
            check_analytic: true,
        },
    ];
    for (i, case) in cases.iter().enumerate() {
        let version = compare_pair(&bin, case);
        if i == 0 {
            println!("(LIGGGHTS: {version})");
        }
    }
}

// ---------------------------------------------------------------------------------
// Scene 2: a sphere sliding on the floor until it rolls
// ---------------------------------------------------------------------------------

const SLIDE_RADIUS_M: f64 = 8e-4;
const SLIDE_DENSITY: f64 = 1650.0;
const SLIDE_FRICTION: f64 = 0.4;
const SLIDE_V0_M_S: f64 = 0.1;
/// Start this far above the floor (see tests/liggghts/sliding_sphere.in).
const SLIDE_GAP0_M: f64 = 1e-9;

/// Time to rolling and the speed at the end, from (time, z, vx, ωy) samples: the
/// slip of the contact point `vx − a ωy` (arm `a = R − δ/2`) first reaching zero,
/// interpolated within the step.
fn rolling_from_series(samples: &[(f64, f64, f64, f64)]) -> (f64, f64) {
    let slip = |&(_, z, vx, wy): &(f64, f64, f64, f64)| {
        let overlap = (SLIDE_RADIUS_M - z).max(0.0);
        vx - (SLIDE_RADIUS_M - 0.5 * overlap) * wy
    };
    let stick = samples
        .windows(2)
        .find(|w| slip(&w[1]) <= 0.0 && slip(&w[0]) > 0.0)
        .map(|w| {
            let (s0, s1) = (slip(&w[0]), slip(&w[1]));
            w[0].0 + (w[1].0 - w[0].0) * s0 / (s0 - s1)
        })
        .expect("the sphere never stopped slipping");
    (stick, samples.last().expect("samples").2)
}

/// Scene 2: a soil sphere (R = 0.8 mm) launched at 0.1 m/s along the floor without
/// spin, μ = 0.4, no rolling resistance: time to rolling and rolling speed against
/// LIGGGHTS and against 2 v0 / (7 μ g) and 5/7 v0.
#[test]
fn sliding_sphere_matches_liggghts() {
    let Some(bin) = liggghts_or_skip("sliding sphere") else {
        return;
    };
    let mut c = config(G, None);
    let wall = contact_mut(&mut c, ContactKind::SoilWall);
    wall.friction = SLIDE_FRICTION;
    wall.rolling_friction = 0.0;
    let (modulus, kappa, beta) = (
        wall.effective_modulus_pa,
        wall.stiffness_ratio,
        wall.normal_damping_ratio,
    );
    assert_eq!(wall.shear_damping_ratio, beta, "the input uses one damping ratio");
    let mut particles = Particles::default();
    push_sphere(
        &mut particles,
        ParticleKind::Soil,
        SLIDE_RADIUS_M,
        SLIDE_DENSITY,
        Vec3::new(0.0, 0.0, SLIDE_RADIUS_M + SLIDE_GAP0_M),
        Vec3::new(SLIDE_V0_M_S, 0.0, 0.0),
    );
    let scene = scene(&c, vec![floor()], &particles);
    let dt = default_dt(&particles, &scene);
    let expected_time = 2.0 * SLIDE_V0_M_S / (7.0 * SLIDE_FRICTION * G);
    let nsteps = (1.5 * expected_time / dt).ceil() as u64;

    let mut run = start(
        &bin,
        "sliding_sphere",
        "sliding_sphere.in",
        &[
            ("r", num(SLIDE_RADIUS_M)),
            ("rho", num(SLIDE_DENSITY)),
            ("E", num(modulus)),
            ("kappa", num(kappa)),
            ("beta", num(beta)),
            ("mu", num(SLIDE_FRICTION)),
            ("g", num(G)),
            ("v0", num(SLIDE_V0_M_S)),
            ("dt", num(dt)),
            ("gap0", num(SLIDE_GAP0_M)),
            ("nsteps", nsteps.to_string()),
            ("every", "1".to_string()),
            ("out", "sliding.txt".to_string()),
        ],
    );
    let mut e = engine(scene, particles, dt);
    let ours: Vec<(f64, f64, f64, f64)> = with_threads(1, || {
        (0..nsteps)
            .map(|_| {
                e.step(false).expect("stable step");
                let p = &e.state.particles;
                (
                    e.state.time_s,
                    p.position_m[0].z,
                    p.velocity_m_s[0].x,
                    p.angular_velocity_rad_s[0].y,
                )
            })
            .collect()
    });
    let version = run.finish();
    let theirs: Vec<(f64, f64, f64, f64)> = run
        .rows("sliding.txt")
        .iter()
        .map(|r| (r[0] * dt, r[1], r[2], r[3]))
        .collect();
    assert_eq!(theirs.len() as u64, nsteps, "LIGGGHTS printed every step");
    let (ours_stick, ours_speed) = rolling_from_series(&ours);
    let (theirs_stick, theirs_speed) = rolling_from_series(&theirs);

    println!("(LIGGGHTS: {version})");
    let scene_name = "2 sliding to rolling";
    let d_t = row(
        scene_name,
        "time to rolling, s",
        ours_stick,
        theirs_stick,
        Some(expected_time),
    );
    let d_v = row(
        scene_name,
        "rolling speed, m/s",
        ours_speed,
        theirs_speed,
        Some(5.0 / 7.0 * SLIDE_V0_M_S),
    );
    assert!(d_t < 1e-3, "time to rolling differs from LIGGGHTS by {d_t:.3e}");
    assert!(d_v < 1e-3, "rolling speed differs from LIGGGHTS by {d_v:.3e}");
    assert!(
        rel_err(ours_stick, expected_time) < 0.03,
        "time to rolling off 2 v0 / (7 μ g) by more than 3 %"
    );
    assert!(
        rel_err(ours_speed, 5.0 / 7.0 * SLIDE_V0_M_S) < 0.01,
        "rolling speed off 5/7 v0 by more than 1 %"
    );
}

// ---------------------------------------------------------------------------------
// Scene 3: a small packing settled under gravity
// ---------------------------------------------------------------------------------

const PACK_SMALL_M: f64 = 8e-4;
const PACK_LARGE_M: f64 = 1e-3;
const PACK_DENSITY: f64 = 1650.0;
/// Soft grains keep the run short (the time step scales with sqrt(m / k_n)); the
/// overlaps stay below 1e-3 R under the weight of the bed.
const PACK_MODULUS_PA: f64 = 1e6;
const PACK_FRICTION: f64 = 0.4;
const PACK_DAMPING: f64 = 0.1;
/// Box side, m: 5 × 5 lattice sites per layer, spacing 2.4 mm.
const PACK_BOX_M: f64 = 0.012;
const PACK_LAYERS: usize = 16;
const PACK_SPACING_M: f64 = 2.4e-3;
const PACK_JITTER_M: f64 = 1.5e-4;
/// Time-step safety factor of both runs (twice the default: a statistical scene).
const PACK_SAFETY: f64 = 0.1;
/// Simulated time, s: the bed is at rest after about 0.11 s (kinetic energy below
/// 1e-8 of the potential energy drop).
const PACK_TIME_S: f64 = 0.15;

/// Seed of the lattice jitter and of the grain sizes: 7, or `SPARGE_LIGGGHTS_PACK_SEED`
/// (to see how much two realizations of the same code differ).
fn packing_seed() -> u64 {
    std::env::var("SPARGE_LIGGGHTS_PACK_SEED")
        .map_or(7, |s| s.parse().expect("SPARGE_LIGGGHTS_PACK_SEED: an integer"))
}

/// The grains on a jittered lattice, half small and half large at random (seeded).
fn packing_grains() -> Vec<(f64, Vec3)> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(packing_seed());
    let sites = (PACK_BOX_M / PACK_SPACING_M).round() as usize;
    let mut grains = vec![];
    for k in 0..PACK_LAYERS {
        for j in 0..sites {
            for i in 0..sites {
                let radius = if rng.random::<bool>() {
                    PACK_LARGE_M
                } else {
                    PACK_SMALL_M
                };
                let mut jitter = || PACK_JITTER_M * (2.0 * rng.random::<f64>() - 1.0);
                let site = |n: usize| PACK_SPACING_M * (n as f64 + 0.5);
                let position = Vec3::new(site(i) + jitter(), site(j) + jitter(), site(k) + jitter());
                grains.push((radius, position));
            }
        }
    }
    grains
}

/// LAMMPS data file of the grains (atom_style granular), types 1 small, 2 large.
fn packing_data(grains: &[(f64, Vec3)]) -> String {
    let top = PACK_SPACING_M * (PACK_LAYERS as f64 + 1.0);
    let mut s = format!(
        "sparge-pipe packing scene (tests/liggghts_compare.rs)\n\n{} atoms\n3 atom types\n\n\
         -0.001 {b} xlo xhi\n-0.001 {b} ylo yhi\n-0.001 {top} zlo zhi\n\nAtoms\n\n",
        grains.len(),
        b = PACK_BOX_M + 0.001,
    );
    for (i, (r, x)) in grains.iter().enumerate() {
        let t = if *r == PACK_SMALL_M { 1 } else { 2 };
        s += &format!(
            "{} {t} {:.17e} {PACK_DENSITY} {:.17e} {:.17e} {:.17e}\n",
            i + 1,
            2.0 * r,
            x.x,
            x.y,
            x.z
        );
    }
    s
}

/// Bed statistics of a settled packing.
#[derive(Debug)]
struct Bed {
    /// Mean height of the centres, m.
    mean_z_m: f64,
    /// Porosity of the bed taken as the box up to twice the mean centre height.
    bulk_porosity: f64,
    /// Porosity of the slab between 0.5 and 1.5 mean centre heights (solid volume
    /// cut exactly from each sphere).
    slab_porosity: f64,
    /// Mean grain–grain contacts per grain.
    coordination: f64,
    /// Highest grain top, m.
    top_m: f64,
}

/// Volume of a sphere (centre height `zc`, radius `r`) between the planes z = a and z = b.
fn sphere_slab_volume(zc: f64, r: f64, a: f64, b: f64) -> f64 {
    let (u1, u2) = ((a - zc).max(-r), (b - zc).min(r));
    if u2 <= u1 {
        return 0.0;
    }
    PI * ((r * r * u2 - u2.powi(3) / 3.0) - (r * r * u1 - u1.powi(3) / 3.0))
}

fn bed(grains: &[(f64, f64)], contacts: &[f64]) -> Bed {
    let n = grains.len() as f64;
    let mean_z_m = grains.iter().map(|g| g.1).sum::<f64>() / n;
    let area = PACK_BOX_M * PACK_BOX_M;
    let solid: f64 = grains.iter().map(|g| 4.0 / 3.0 * PI * g.0.powi(3)).sum();
    let (a, b) = (0.5 * mean_z_m, 1.5 * mean_z_m);
    let slab_solid: f64 = grains.iter().map(|&(r, z)| sphere_slab_volume(z, r, a, b)).sum();
    Bed {
        mean_z_m,
        bulk_porosity: 1.0 - solid / (area * 2.0 * mean_z_m),
        slab_porosity: 1.0 - slab_solid / (area * (b - a)),
        coordination: contacts.iter().sum::<f64>() / n,
        top_m: grains.iter().map(|g| g.1 + g.0).fold(f64::MIN, f64::max),
    }
}

fn box_walls() -> Vec<Wall> {
    let l = PACK_BOX_M;
    vec![
        floor(),
        Wall::new("x_min", Vec3::ZERO, Vec3::new(1.0, 0.0, 0.0)),
        Wall::new("x_max", Vec3::new(l, 0.0, 0.0), Vec3::new(-1.0, 0.0, 0.0)),
        Wall::new("y_min", Vec3::ZERO, Vec3::new(0.0, 1.0, 0.0)),
        Wall::new("y_max", Vec3::new(0.0, l, 0.0), Vec3::new(0.0, -1.0, 0.0)),
    ]
}

fn packing_config(rolling_friction: f64) -> Config {
    let mut c = config(G, None);
    set_all_contacts(&mut c, |p| {
        p.effective_modulus_pa = PACK_MODULUS_PA;
        p.stiffness_ratio = 1.0;
        p.friction = PACK_FRICTION;
        p.rolling_friction = rolling_friction;
        p.normal_damping_ratio = PACK_DAMPING;
        p.shear_damping_ratio = PACK_DAMPING;
    });
    c
}

/// Scene 3: 400 bidisperse grains (R = 0.8 and 1.0 mm, half each) dropped from a
/// jittered lattice into a 12 mm square box, μ = 0.4, no rolling resistance,
/// settled for 0.15 s: bed porosity, mean centre height and coordination within
/// a few % of LIGGGHTS (the runs diverge grain by grain; only statistics compare).
#[test]
fn settled_packing_matches_liggghts_statistically() {
    if let Some(bin) = liggghts_or_skip("packing") {
        compare_packing(&bin, 0.0);
    }
}

/// Scene 3 with rolling resistance μ_r = 0.3 (the MODEL.md default): ours is PFC's
/// rolling-resistance linear law, LIGGGHTS's `rolling_friction epsd2` has the same
/// stiffness k_t R̄² and limit μ_r R̄ |F_n| (docs/LIGGGHTS.md lists the differences).
#[test]
fn settled_packing_with_rolling_resistance_matches_liggghts_statistically() {
    if let Some(bin) = liggghts_or_skip("packing with rolling resistance") {
        compare_packing(&bin, 0.3);
    }
}

/// Scene 3 in both codes with rolling friction `mur`, compared and asserted.
fn compare_packing(bin: &Path, mur: f64) {
    let grains = packing_grains();
    let mut particles = Particles::default();
    for (r, x) in &grains {
        push_sphere(
            &mut particles,
            ParticleKind::Soil,
            *r,
            PACK_DENSITY,
            *x,
            Vec3::ZERO,
        );
    }
    let scene = scene(&packing_config(mur), box_walls(), &particles);
    let dt = dt_with_safety(&particles, &scene, PACK_SAFETY);
    let nsteps = (PACK_TIME_S / dt).ceil() as u64;

    // LIGGGHTS runs in its own process while sparge-pipe runs here.
    let mut run = start_with_files(
        bin,
        &format!("packing_mur{mur}"),
        "packing.in",
        &[
            ("rs", num(PACK_SMALL_M)),
            ("rl", num(PACK_LARGE_M)),
            ("rho", num(PACK_DENSITY)),
            ("E", num(PACK_MODULUS_PA)),
            ("kappa", num(1.0)),
            ("beta", num(PACK_DAMPING)),
            ("mu", num(PACK_FRICTION)),
            ("mur", num(mur)),
            ("L", num(PACK_BOX_M)),
            ("g", num(G)),
            ("dt", num(dt)),
            ("nsteps", nsteps.to_string()),
            ("data", "packing.data".to_string()),
            ("out", "packing.dump".to_string()),
            ("energy", "packing_energy.txt".to_string()),
        ],
        &[("packing.data", packing_data(&grains))],
    );
    let clock = std::time::Instant::now();
    let mut e = engine(scene, particles, dt);
    run_steps(&mut e, nsteps);
    let ours_wall_s = clock.elapsed().as_secs_f64();
    let p = &e.state.particles;
    let ours_grains: Vec<(f64, f64)> = (0..p.len()).map(|i| (p.radius_m[i], p.position_m[i].z)).collect();
    let ours_contacts: Vec<f64> = e.contact_counts().iter().map(|&c| c as f64).collect();
    let ours_kinetic = kinetic_energy_j(p);
    let ours = bed(&ours_grains, &ours_contacts);

    let version = run.finish();
    // id type radius x y z vx vy vz contacts
    let dump = run.rows("packing.dump");
    let dump: Vec<&Vec<f64>> = dump.iter().filter(|r| r.len() == 10).collect();
    assert_eq!(dump.len(), grains.len(), "LIGGGHTS kept every grain");
    let theirs_grains: Vec<(f64, f64)> = dump.iter().map(|r| (r[2], r[5])).collect();
    let theirs_contacts: Vec<f64> = dump.iter().map(|r| r[9]).collect();
    let theirs_kinetic = run
        .rows("packing_energy.txt")
        .last()
        .map(|r| r[1] + r[2])
        .expect("energy output");
    let theirs = bed(&theirs_grains, &theirs_contacts);

    println!("(LIGGGHTS: {version}; {nsteps} steps of {dt:.4e} s; sparge-pipe took {ours_wall_s:.1} s)");
    let s = &format!("3 packing, 400 grains, μ_r = {mur}, seed {}", packing_seed());
    let d_bulk = row(
        s,
        "bulk porosity (box up to 2 z̄)",
        ours.bulk_porosity,
        theirs.bulk_porosity,
        None,
    );
    let d_slab = row(
        s,
        "slab porosity (0.5–1.5 z̄)",
        ours.slab_porosity,
        theirs.slab_porosity,
        None,
    );
    let d_z = row(s, "mean centre height z̄, m", ours.mean_z_m, theirs.mean_z_m, None);
    row(s, "highest grain top, m", ours.top_m, theirs.top_m, None);
    let d_cn = row(
        s,
        "grain–grain contacts per grain",
        ours.coordination,
        theirs.coordination,
        None,
    );
    row(
        s,
        "kinetic energy at the end, J",
        ours_kinetic,
        theirs_kinetic,
        None,
    );
    assert!(
        d_bulk < 0.03,
        "bulk porosity differs from LIGGGHTS by {:.2} %",
        100.0 * d_bulk
    );
    assert!(
        d_slab < 0.03,
        "slab porosity differs from LIGGGHTS by {:.2} %",
        100.0 * d_slab
    );
    assert!(
        d_z < 0.03,
        "mean centre height differs from LIGGGHTS by {:.2} %",
        100.0 * d_z
    );
    assert!(
        d_cn < 0.10,
        "coordination differs from LIGGGHTS by {:.2} %",
        100.0 * d_cn
    );
    // settled: kinetic energy below 1 % of lifting every grain by one small diameter
    // (a few rattlers keep rolling: there is no rolling resistance)
    let scale = grains.len() as f64 * sphere_mass_kg(PACK_SMALL_M, PACK_DENSITY) * G * 2.0 * PACK_SMALL_M;
    assert!(
        ours_kinetic < 1e-2 * scale && theirs_kinetic < 1e-2 * scale,
        "the bed has not settled"
    );
}

// ---------------------------------------------------------------------------------
// Scene 4: a bubble rising under a fixed grain
// ---------------------------------------------------------------------------------

const BUBBLE_RADIUS_M: f64 = 1e-3;
/// Bubble density, kg/m³ (MODEL.md §5).
const BUBBLE_DENSITY: f64 = 1.5;
const GRAIN_RADIUS_M: f64 = 5e-3;
const GRAIN_DENSITY: f64 = 2650.0;
/// Initial gap between bubble and grain, m: released at rest just short of contact.
const BUBBLE_GAP0_M: f64 = 1e-7;

struct BubbleCase {
    name: &'static str,
    friction: f64,
    rolling_friction: f64,
    /// Release angle off the grain's bottom pole, degrees.
    theta_deg: f64,
    /// Simulated time of both runs, s: long enough for a bubble that leaves to be
    /// past the grain at its Stokes velocity (τ = 0.26 ms).
    time_s: f64,
    /// Relative tolerance of the departure time and the deflection against
    /// LIGGGHTS (`None`: the rolling limit holds the bubble under the grain).
    leaves_within: Option<f64>,
}

/// A bubble sample after a step: (time, x, z, vx, vz, ωy).
type BubbleSample = (f64, f64, f64, f64, f64, f64);

/// The step time at which the bubble last leaves the grain (centre distance past
/// R_s + R_b, interpolated within the step), or `None` if it ends touching.
fn separation_time_s(samples: &[BubbleSample]) -> Option<f64> {
    let gap = |s: &BubbleSample| s.1.hypot(s.2) - GRAIN_RADIUS_M - BUBBLE_RADIUS_M;
    if gap(samples.last()?) <= 0.0 {
        return None;
    }
    let w = samples.windows(2).rev().find(|w| gap(&w[0]) <= 0.0)?;
    let (g0, g1) = (gap(&w[0]), gap(&w[1]));
    Some(w[0].0 + (w[1].0 - w[0].0) * -g0 / (g1 - g0))
}

/// One case in both codes, compared and asserted.
fn compare_bubble(bin: &Path, case: &BubbleCase) {
    let mut c = config(G, Some(1.0));
    let contact = contact_mut(&mut c, ContactKind::SoilBubble);
    contact.friction = case.friction;
    contact.rolling_friction = case.rolling_friction;
    let contact = contact.clone();
    let (rho_w, eta) = (c.water.density_kg_m3, c.water.viscosity_pa_s);
    let theta = case.theta_deg.to_radians();
    let reach_m = GRAIN_RADIUS_M + BUBBLE_RADIUS_M + BUBBLE_GAP0_M;
    let mut particles = Particles::default();
    // The fixed grain first, as in `sparge` (a fixed prefix is not integrated).
    push_fixed_sphere(
        &mut particles,
        ParticleKind::Soil,
        GRAIN_RADIUS_M,
        GRAIN_DENSITY,
        Vec3::ZERO,
    );
    push_sphere(
        &mut particles,
        ParticleKind::Bubble,
        BUBBLE_RADIUS_M,
        BUBBLE_DENSITY,
        Vec3::new(reach_m * theta.sin(), 0.0, -reach_m * theta.cos()),
        Vec3::ZERO,
    );
    let scene = scene(&c, vec![], &particles);
    let dt = default_dt(&particles, &scene);
    let nsteps = (case.time_s / dt).ceil() as u64;

    let mut run = start(
        bin,
        &format!("bubble_grain_{}", case.name),
        "bubble_grain.in",
        &[
            ("rb", num(BUBBLE_RADIUS_M)),
            ("rhob", num(BUBBLE_DENSITY)),
            ("rs", num(GRAIN_RADIUS_M)),
            ("rhos", num(GRAIN_DENSITY)),
            ("E", num(contact.effective_modulus_pa)),
            ("kappa", num(contact.stiffness_ratio)),
            ("betan", num(contact.normal_damping_ratio)),
            ("betas", num(contact.shear_damping_ratio)),
            ("mu", num(case.friction)),
            ("mur", num(case.rolling_friction)),
            ("g", num(G)),
            ("rhow", num(rho_w)),
            ("eta", num(eta)),
            ("theta", num(case.theta_deg)),
            ("gap0", num(BUBBLE_GAP0_M)),
            ("dt", num(dt)),
            ("nsteps", nsteps.to_string()),
            ("every", "1".to_string()),
            ("out", "bubble.txt".to_string()),
        ],
    );
    let mut e = engine(scene, particles, dt);
    let ours: Vec<BubbleSample> = with_threads(1, || {
        (0..nsteps)
            .map(|_| {
                e.step(false).expect("stable step");
                let p = &e.state.particles;
                let (x, v) = (p.position_m[1], p.velocity_m_s[1]);
                (e.state.time_s, x.x, x.z, v.x, v.z, p.angular_velocity_rad_s[1].y)
            })
            .collect()
    });
    assert_eq!(
        e.state.particles.position_m[0],
        Vec3::ZERO,
        "the fixed grain moved"
    );
    run.finish();
    let theirs: Vec<BubbleSample> = run
        .rows("bubble.txt")
        .iter()
        .map(|r| (r[0] * dt, r[1], r[2], r[3], r[4], r[5]))
        .collect();
    assert_eq!(theirs.len() as u64, nsteps, "LIGGGHTS printed every step");

    let scene_name = format!("4 bubble under a grain, {}", case.name);
    let (o, t) = (ours.last().expect("steps"), theirs.last().expect("steps"));
    // Buoyancy minus weight, wholly immersed (MODEL.md §3).
    let net_lift_n = (rho_w - BUBBLE_DENSITY) * sphere_volume_m3(BUBBLE_RADIUS_M) * G;
    let k_n =
        PI * BUBBLE_RADIUS_M.powi(2) * contact.effective_modulus_pa / (BUBBLE_RADIUS_M + GRAIN_RADIUS_M);
    let overlap = |s: &BubbleSample| GRAIN_RADIUS_M + BUBBLE_RADIUS_M - s.1.hypot(s.2);
    let angle_deg = |s: &BubbleSample| s.1.atan2(-s.2).to_degrees();
    // Rolling limit on the grain (MODEL.md §2): held while the friction force's moment
    // F sin φ (R_b − δ/2) stays within μ_r R̄ F cos φ, and sliding within μ.
    let r_bar = 1.0 / (1.0 / BUBBLE_RADIUS_M + 1.0 / GRAIN_RADIUS_M);
    let arm_m = BUBBLE_RADIUS_M - 0.5 * net_lift_n / k_n;
    let limit_deg = (case.rolling_friction * r_bar / arm_m)
        .atan()
        .min(case.friction.atan())
        .to_degrees();
    match case.leaves_within {
        None => {
            // At rest on the grain: the normal spring carries the lift's normal part,
            // k_n δ = F cos φ.
            let analytic = net_lift_n * angle_deg(o).to_radians().cos() / k_n;
            let d_overlap = row(
                &scene_name,
                "overlap at rest, m",
                overlap(o),
                overlap(t),
                Some(analytic),
            );
            let d_angle = row(
                &scene_name,
                "angle at rest φ, °",
                angle_deg(o),
                angle_deg(t),
                None,
            );
            println!("| {scene_name} | rolling limit, ° | | | {limit_deg:.8e} | |");
            assert!(
                d_overlap < 1e-4,
                "{}: overlap {d_overlap:.2e} off LIGGGHTS",
                case.name
            );
            assert!(
                d_angle < 1e-3,
                "{}: rest angle {d_angle:.2e} off LIGGGHTS",
                case.name
            );
            assert!(
                rel_err(overlap(o), analytic) < 1e-6,
                "{}: overlap off F cos φ / k_n",
                case.name
            );
            assert!(
                angle_deg(o) < limit_deg,
                "{}: held beyond the rolling limit",
                case.name
            );
            for (code, s) in [("ours", o), ("LIGGGHTS", t)] {
                assert!(
                    s.3.hypot(s.4) < 1e-9,
                    "{}: the held bubble still moves ({code})",
                    case.name
                );
            }
        }
        Some(tolerance) => {
            assert!(
                case.theta_deg > limit_deg,
                "{}: released inside the rolling limit",
                case.name
            );
            let v_stokes = net_lift_n / (6.0 * PI * eta * BUBBLE_RADIUS_M);
            let ours_leaves = separation_time_s(&ours).expect("our bubble left the grain");
            let theirs_leaves = separation_time_s(&theirs).expect("the LIGGGHTS bubble left the grain");
            let d_t = row(
                &scene_name,
                "time it leaves the grain, s",
                ours_leaves,
                theirs_leaves,
                None,
            );
            let d_x = row(&scene_name, "deflection x at the end, m", o.1, t.1, None);
            let d_v = row(
                &scene_name,
                "rise speed at the end, m/s",
                o.4,
                t.4,
                Some(v_stokes),
            );
            if case.friction > 0.0 {
                row(&scene_name, "spin ω_y at the end, rad/s", o.5, t.5, None);
            }
            assert!(
                d_t < tolerance,
                "{}: leaves the grain {d_t:.2e} off LIGGGHTS",
                case.name
            );
            assert!(
                d_x < tolerance,
                "{}: deflection {d_x:.2e} off LIGGGHTS",
                case.name
            );
            assert!(d_v < 1e-6, "{}: rise speed {d_v:.2e} off LIGGGHTS", case.name);
            assert!(
                rel_err(o.4, v_stokes) < 1e-6,
                "{}: rise speed off the Stokes velocity",
                case.name
            );
        }
    }
}

/// Scene 4: a 1 mm bubble released at rest under a fixed 10 mm grain in water
/// (gravity, buoyancy, Stokes drag; the soil–bubble contact, E* = 1e5 Pa), against
/// LIGGGHTS. Frictionless, it slides round the grain and leaves at the Stokes
/// velocity. With the default friction and rolling resistance (μ = 0.4, μ_r = 0.3)
/// the rolling limit holds it within atan(μ_r R̄ / R_b) = 14.0° of the pole (13° is
/// held, 15° rolls off slowly, 40° at once): one grain can trap a bubble for good.
#[test]
fn bubble_under_grain_matches_liggghts() {
    let Some(bin) = liggghts_or_skip("bubble under a grain") else {
        return;
    };
    let case = |name, friction, rolling_friction, theta_deg, time_s, leaves_within| BubbleCase {
        name,
        friction,
        rolling_friction,
        theta_deg,
        time_s,
        leaves_within,
    };
    // Measured: departure 8e-7 and deflection 2e-6 (frictionless), 1.3e-4 and 8e-7
    // (40°); 15° starts near the unstable edge, which amplifies small differences.
    // Held at 13°: overlap 8e-6, rest angle 1.4e-4 (the bubble creeps 0.02° before
    // it sticks; the codes' shear histories differ, docs/LIGGGHTS.md).
    let cases = [
        case("frictionless 20°", 0.0, 0.0, 20.0, 0.01, Some(1e-5)),
        case("default friction 13°", 0.4, 0.3, 13.0, 0.01, None),
        case("default friction 15°", 0.4, 0.3, 15.0, 0.025, Some(1e-2)),
        case("default friction 40°", 0.4, 0.3, 40.0, 0.01, Some(1e-3)),
    ];
    for case in &cases {
        compare_bubble(&bin, case);
    }
}
