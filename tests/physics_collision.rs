//! Normal collisions against the analytic linear spring–dashpot solution
//! (MODEL.md §2).
//!
//! Reference: a linear spring k_n with a viscous dashpot `2 β sqrt(m_c k_n)` between
//! two bodies of contact mass m_c (m_c = m against a wall) is a damped harmonic
//! oscillator in the overlap. Started from zero overlap, it leaves contact after
//! `π / ω_d`, `ω_d = sqrt(k_n / m_c) sqrt(1 − β²)`, with the normal relative speed
//! scaled by `e = exp(−π β / sqrt(1 − β²))` (e.g. Schäfer, Dippel & Wolf 1996,
//! J. Phys. I France 6, 5). The expected values are recomputed here from the
//! MODEL.md formulas for k_n (`π r² E* / L`) and m_c, independently of the library.
//!
//! Tolerance: 1 % on both, at the engine's default automatic time step
//! (`safety × critical_time_step_s`, safety 0.05 from `TimeStepConfig::default()`),
//! except the restitution at β = 0.3, which needs safety 0.01 for 1 % (see
//! `equal_spheres_strong_damping_match_analytic_collision_at_safety_0_01`).
//! The duration is measured with the zero crossings of the gap interpolated within
//! the step (one step is ~1.6 % of a collision at the default step, so counting
//! steps alone could not resolve 1 %); each case is run for several entry phases
//! (the fraction of a step between the last free position and first contact).

mod support;

use sparge_pipe::engine::Engine;
use sparge_pipe::math::{Aabb, Vec3};
use sparge_pipe::particles::{ParticleKind, Particles};
use sparge_pipe::physics::contact_law::collision_duration_s;
use sparge_pipe::scene::{ContactKind, Wall};
use std::f64::consts::PI;
use support::engine::*;

/// Soil defaults (MODEL.md §4).
const SOIL_RADIUS_M: f64 = 8e-4;
const SOIL_DENSITY: f64 = 1650.0;
const SOIL_MODULUS_PA: f64 = 5.0e7;
/// Approach speed, m/s (a few cm/s: the overlap stays below 1e-3 R).
const APPROACH_M_S: f64 = 0.1;
/// Number of entry phases tried, evenly spread over one step: the first contact
/// step falls at `(k + 0.5) / ENTRY_PHASES` of a step. Dense enough to meet both
/// possible step counts of every collision, so that no case passes by luck.
const ENTRY_PHASES: usize = 16;

fn entry_phases() -> impl Iterator<Item = f64> {
    (0..ENTRY_PHASES).map(|k| (k as f64 + 0.5) / ENTRY_PHASES as f64)
}

/// e = exp(−π β / sqrt(1 − β²)), written out here (not the library's function).
fn analytic_restitution(beta: f64) -> f64 {
    (-PI * beta / (1.0 - beta * beta).sqrt()).exp()
}

/// k_n = π r² E* / L (MODEL.md §2), `r = min`, `L = R1 + R2`; wall: r = L = R.
fn analytic_stiffness(r1: f64, r2: Option<f64>) -> f64 {
    match r2 {
        Some(r2) => PI * r1.min(r2).powi(2) * SOIL_MODULUS_PA / (r1 + r2),
        None => PI * r1 * r1 * SOIL_MODULUS_PA / r1,
    }
}

/// The analytic duration π / ω_d, written out.
fn analytic_duration(k: f64, m_c: f64, beta: f64) -> f64 {
    PI / ((k / m_c).sqrt() * (1.0 - beta * beta).sqrt())
}

struct PairCase {
    radii_m: [f64; 2],
    densities: [f64; 2],
    beta: f64,
}

/// Two soil spheres on the x axis, approaching head-on with relative speed
/// `APPROACH_M_S` and zero total momentum; the gap closes after `10 + entry_phase`
/// steps. Returns the engine and the expected (duration, restitution).
fn pair_engine(case: &PairCase, entry_phase: f64, safety: f64) -> (Engine, f64, f64) {
    let pair = head_on_pair(
        case.radii_m,
        case.densities,
        case.beta,
        APPROACH_M_S,
        safety,
        10.0 + entry_phase,
    );
    let ([r1, r2], [m1, m2]) = (case.radii_m, pair.masses_kg);
    let k = analytic_stiffness(r1, Some(r2));
    let m_c = m1 * m2 / (m1 + m2);
    let expected = (
        analytic_duration(k, m_c, case.beta),
        analytic_restitution(case.beta),
    );
    (
        engine(pair.scene, pair.particles, pair.dt_s),
        expected.0,
        expected.1,
    )
}

fn pair_gap(p: &Particles) -> f64 {
    (p.position_m[1] - p.position_m[0]).norm() - p.radius_m[0] - p.radius_m[1]
}

fn pair_opening_rate(p: &Particles) -> f64 {
    let n = p.position_m[1] - p.position_m[0];
    (p.velocity_m_s[1] - p.velocity_m_s[0]).dot(n / n.norm())
}

/// Worst relative errors (duration, restitution) of a pair case over the entry phases.
fn pair_errors(case: &PairCase, safety: f64) -> (f64, f64) {
    let mut worst = (0.0f64, 0.0f64);
    for phase in entry_phases() {
        let (mut e, duration, restitution) = pair_engine(case, phase, safety);
        let hit = with_threads(1, || {
            observe_collision(&mut e, pair_gap, pair_opening_rate, 100_000)
        });
        let errs = (
            rel_err(hit.duration_s(), duration),
            rel_err(hit.restitution(), restitution),
        );
        println!(
            "safety {safety} β {} radii {:?} phase {phase}: duration {:.6e} s (analytic {:.6e}, err {:.3e}, \
             {} steps), e {:.6} (analytic {:.6}, err {:.3e})",
            case.beta,
            case.radii_m,
            hit.duration_s(),
            duration,
            errs.0,
            hit.steps_in_contact,
            hit.restitution(),
            restitution,
            errs.1
        );
        worst = (worst.0.max(errs.0), worst.1.max(errs.1));
    }
    worst
}

fn assert_within_one_percent(what: &str, (duration_err, restitution_err): (f64, f64)) {
    assert!(
        duration_err < 0.01,
        "{what}: contact duration off by {:.3} %",
        100.0 * duration_err
    );
    assert!(
        restitution_err < 0.01,
        "{what}: restitution off by {:.3} %",
        100.0 * restitution_err
    );
}

/// Equal soil spheres, default β = 0.1: duration and restitution within 1 % at the
/// default time step, for every entry phase.
#[test]
fn equal_spheres_default_damping_match_analytic_collision() {
    let case = PairCase {
        radii_m: [SOIL_RADIUS_M; 2],
        densities: [SOIL_DENSITY; 2],
        beta: 0.1,
    };
    assert_within_one_percent("β = 0.1", pair_errors(&case, default_safety()));
}

/// Equal soil spheres, β = 0.3 (e ≈ 0.37): the contact duration within 1 % at the
/// default time step (measured: 0.70 % worst over the entry phases).
#[test]
fn equal_spheres_strong_damping_duration_at_default_step() {
    let case = PairCase {
        radii_m: [SOIL_RADIUS_M; 2],
        densities: [SOIL_DENSITY; 2],
        beta: 0.3,
    };
    let (duration_err, _) = pair_errors(&case, default_safety());
    assert!(
        duration_err < 0.01,
        "β = 0.3: contact duration off by {:.3} %",
        100.0 * duration_err
    );
}

/// Equal soil spheres, β = 0.3: duration and restitution within 1 % at safety 0.01.
///
/// Not at the default 0.05: there the restitution is off by up to 2.6 % (1.3 % at
/// 0.02, 1.05 % at 0.015, 0.37 % at 0.01). The error is first order in β ω dt and
/// comes from the explicit dashpot: it acts with the half-step-old velocity, and
/// for a whole step at the first and last contact steps whatever fraction of them
/// the bodies overlap (so the measured e jumps by about 2 β ω dt when the contact
/// gains a step). With the default β = 0.1 the same error is below 1 % at 0.05.
#[test]
fn equal_spheres_strong_damping_match_analytic_collision_at_safety_0_01() {
    let case = PairCase {
        radii_m: [SOIL_RADIUS_M; 2],
        densities: [SOIL_DENSITY; 2],
        beta: 0.3,
    };
    assert_within_one_percent("β = 0.3, safety 0.01", pair_errors(&case, 0.01));
}

/// Unequal radii (0.8 and 1.3 mm) and densities (1650 and 2650 kg/m³): k_n uses the
/// smaller radius and the sum of radii, m_c the reduced mass. Within 1 % at the
/// default time step (which the lighter sphere sets).
#[test]
fn unequal_spheres_match_analytic_collision() {
    let case = PairCase {
        radii_m: [SOIL_RADIUS_M, 1.3e-3],
        densities: [SOIL_DENSITY, 2650.0],
        beta: 0.1,
    };
    assert_within_one_percent("unequal", pair_errors(&case, default_safety()));
}

/// The library's `collision_duration_s` agrees with the formula written out here.
#[test]
fn library_collision_duration_matches_formula() {
    let k = analytic_stiffness(SOIL_RADIUS_M, Some(SOIL_RADIUS_M));
    let m_c = sphere_mass_kg(SOIL_RADIUS_M, SOIL_DENSITY) / 2.0;
    for beta in [0.0, 0.1, 0.3] {
        assert!(
            rel_err(
                collision_duration_s(k, m_c, beta),
                analytic_duration(k, m_c, beta)
            ) < 1e-14
        );
    }
}

/// Throws a soil sphere (no gravity, no water, β = 0.1) at the point `at` of
/// `wall` along the wall's outward direction `out` there, once per entry phase.
/// Asserts it rebounds along `out` (no sideways velocity) and returns the worst
/// relative errors (duration, restitution) against the analytic wall collision:
/// m_c = m and k_n = π R E* (r = L = R).
fn wall_collision_errors(label: &str, wall: &Wall, at: Vec3, out: Vec3) -> (f64, f64) {
    let beta = 0.1;
    let mut c = config(0.0, None);
    contact_mut(&mut c, ContactKind::SoilWall).normal_damping_ratio = beta;
    let r = SOIL_RADIUS_M;
    let m = sphere_mass_kg(r, SOIL_DENSITY);
    let duration = analytic_duration(analytic_stiffness(r, None), m, beta);
    let restitution = analytic_restitution(beta);
    let mut worst = (0.0f64, 0.0f64);
    for phase in entry_phases() {
        let mut particles = Particles::default();
        push_sphere(
            &mut particles,
            ParticleKind::Soil,
            r,
            SOIL_DENSITY,
            Vec3::ZERO,
            out * -APPROACH_M_S,
        );
        let scene = scene(&c, vec![wall.clone()], &particles);
        let dt = default_dt(&particles, &scene);
        particles.position_m[0] = at + out * (r + APPROACH_M_S * dt * (10.0 + phase));
        let mut e = engine(scene, particles, dt);
        let hit = with_threads(1, || {
            observe_collision(
                &mut e,
                |p| wall.signed_distance_m(p.position_m[0]) - p.radius_m[0],
                |p| p.velocity_m_s[0].dot(out),
                100_000,
            )
        });
        let v = e.state.particles.velocity_m_s[0];
        let sideways = (v - out * v.dot(out)).norm();
        assert!(
            sideways < 1e-9 * APPROACH_M_S,
            "{label}: rebound has a sideways velocity of {sideways:e} m/s"
        );
        let errs = (
            rel_err(hit.duration_s(), duration),
            rel_err(hit.restitution(), restitution),
        );
        println!(
            "{label} phase {phase}: duration err {:.3e} ({} steps), e {:.6} err {:.3e}",
            errs.0,
            hit.steps_in_contact,
            hit.restitution(),
            errs.1
        );
        worst = (worst.0.max(errs.0), worst.1.max(errs.1));
    }
    worst
}

/// A soil sphere thrown at the floor wall: duration and restitution within 1 % at
/// the default time step, for every entry phase.
#[test]
fn sphere_on_floor_wall_matches_analytic_collision() {
    let worst = wall_collision_errors("floor wall", &floor(), Vec3::ZERO, Vec3::new(0.0, 0.0, 1.0));
    assert_within_one_percent("floor wall", worst);
}

/// A sphere against a solid box wall (the nozzle kept free while settling) meets
/// it on a face, an edge or a corner exactly as it meets a plane: the same analytic
/// duration and restitution within 1 % at the default step, and it rebounds along
/// its line of approach (the normal runs from the nearest point of the box to the
/// centre), with no sideways velocity.
#[test]
fn sphere_on_box_wall_face_edge_and_corner_matches_analytic_collision() {
    let wall = Wall::solid_box(
        "nozzle",
        Aabb {
            min_m: Vec3::new(-0.005, -0.005, 0.0),
            max_m: Vec3::new(0.005, 0.005, 0.01),
        },
    );
    let unit = |v: Vec3| v / v.norm();
    // (name, the point of the box it hits, outward direction of approach)
    let targets = [
        (
            "top face",
            Vec3::new(0.001, -0.002, 0.01),
            Vec3::new(0.0, 0.0, 1.0),
        ),
        (
            "side face",
            Vec3::new(-0.005, 0.001, 0.004),
            Vec3::new(-1.0, 0.0, 0.0),
        ),
        (
            "top edge",
            Vec3::new(0.005, 0.002, 0.01),
            unit(Vec3::new(1.0, 0.0, 1.0)),
        ),
        (
            "top corner",
            Vec3::new(0.005, 0.005, 0.01),
            unit(Vec3::new(1.0, 1.0, 1.0)),
        ),
    ];
    for (name, at, out) in targets {
        let label = format!("box wall, {name}");
        assert_within_one_percent(&label, wall_collision_errors(&label, &wall, at, out));
    }
}

/// A soil sphere dropped from rest 0.5 mm above the floor under gravity (no water):
/// it meets the floor at about 0.1 m/s and rebounds with the wall restitution
/// within 1 % at the default time step, the contact lasting π / ω_d within 1 %
/// (gravity shifts both by about g / (ω v) ≈ 5e-4).
#[test]
fn sphere_dropped_on_floor_under_gravity_rebounds_with_analytic_restitution() {
    let beta = 0.1;
    let mut c = config(G, None);
    contact_mut(&mut c, ContactKind::SoilWall).normal_damping_ratio = beta;
    let r = SOIL_RADIUS_M;
    let m = sphere_mass_kg(r, SOIL_DENSITY);
    let mut particles = Particles::default();
    push_sphere(
        &mut particles,
        ParticleKind::Soil,
        r,
        SOIL_DENSITY,
        Vec3::new(0.0, 0.0, r + 5e-4),
        Vec3::ZERO,
    );
    let scene = scene(&c, vec![floor()], &particles);
    let dt = default_dt(&particles, &scene);
    let mut e = engine(scene, particles, dt);
    let hit = with_threads(1, || {
        observe_collision(
            &mut e,
            |p| p.position_m[0].z - p.radius_m[0],
            |p| p.velocity_m_s[0].z,
            1_000_000,
        )
    });
    let errs = (
        rel_err(
            hit.duration_s(),
            analytic_duration(analytic_stiffness(r, None), m, beta),
        ),
        rel_err(hit.restitution(), analytic_restitution(beta)),
    );
    println!(
        "dropped: impact {:.5} m/s, duration err {:.3e} ({} steps), e {:.6} err {:.3e}",
        hit.approach_speed_m_s,
        errs.0,
        hit.steps_in_contact,
        hit.restitution(),
        errs.1
    );
    assert!(
        (hit.approach_speed_m_s - (2.0 * G * 5e-4f64).sqrt()).abs() < 1e-3,
        "impact speed {}",
        hit.approach_speed_m_s
    );
    assert_within_one_percent("dropped on the floor", errs);
}

/// A bubble (R = 1 mm, 1.5 kg/m³) thrown at a fixed soil grain (R = 0.8 mm), no
/// gravity, no water: the soil–bubble contact (E* = 1e5 Pa) with k_n from the
/// smaller radius, and m_c = m_bubble because a fixed body acts as infinitely heavy.
/// Duration and restitution within 1 % at the default time step.
#[test]
fn bubble_on_fixed_grain_matches_analytic_collision() {
    let beta = 0.1;
    let (r_soil, r_bubble) = (SOIL_RADIUS_M, 1e-3);
    let mut c = config(0.0, None);
    let sb = contact_mut(&mut c, ContactKind::SoilBubble);
    sb.normal_damping_ratio = beta;
    let k = PI * r_soil.powi(2) * sb.effective_modulus_pa / (r_soil + r_bubble);
    let m_bubble = sphere_mass_kg(r_bubble, 1.5);
    let duration = analytic_duration(k, m_bubble, beta);
    let restitution = analytic_restitution(beta);
    let mut worst = (0.0f64, 0.0f64);
    for phase in entry_phases() {
        let mut particles = Particles::default();
        push_fixed_sphere(
            &mut particles,
            ParticleKind::Soil,
            r_soil,
            SOIL_DENSITY,
            Vec3::ZERO,
        );
        push_sphere(
            &mut particles,
            ParticleKind::Bubble,
            r_bubble,
            1.5,
            Vec3::ZERO,
            Vec3::new(-APPROACH_M_S, 0.0, 0.0),
        );
        let scene = scene(&c, vec![], &particles);
        let dt = default_dt(&particles, &scene);
        particles.position_m[1].x = r_soil + r_bubble + APPROACH_M_S * dt * (10.0 + phase);
        let mut e = engine(scene, particles, dt);
        let hit = with_threads(1, || {
            observe_collision(&mut e, pair_gap, pair_opening_rate, 100_000)
        });
        assert_eq!(
            e.state.particles.position_m[0],
            Vec3::ZERO,
            "the fixed grain moved"
        );
        let errs = (
            rel_err(hit.duration_s(), duration),
            rel_err(hit.restitution(), restitution),
        );
        println!(
            "bubble phase {phase}: duration err {:.3e} ({} steps), e err {:.3e}",
            errs.0, hit.steps_in_contact, errs.1
        );
        worst = (worst.0.max(errs.0), worst.1.max(errs.1));
    }
    assert_within_one_percent("bubble on fixed grain", worst);
}

/// Convergence of the collision with the time step, and the table of BENCHMARKS.md
/// (printed with `--nocapture`): the worst restitution and duration errors over the
/// entry phases at safety 0.2, 0.1, 0.05 and 0.01, for β = 0.1 and 0.3. The scheme
/// is first order at the contact boundaries, so the error at safety 0.01 must be at
/// most a quarter of that at 0.2, and below 1 % for both dampings.
#[test]
fn collision_error_converges_with_time_step() {
    for beta in [0.1, 0.3] {
        let case = PairCase {
            radii_m: [SOIL_RADIUS_M; 2],
            densities: [SOIL_DENSITY; 2],
            beta,
        };
        let mut errors = vec![];
        for safety in [0.2, 0.1, 0.05, 0.01] {
            let (d, e) = pair_errors(&case, safety);
            println!(
                "SUMMARY β {beta} safety {safety}: worst duration err {:.3} %, worst restitution err {:.3} %",
                100.0 * d,
                100.0 * e
            );
            errors.push((d, e));
        }
        let (coarse, fine) = (errors[0], errors[3]);
        assert!(
            fine.0 < coarse.0 / 4.0 && fine.1 < coarse.1 / 4.0,
            "β {beta}: no convergence: {errors:?}"
        );
        assert_within_one_percent(&format!("β {beta} at safety 0.01"), fine);
    }
}
