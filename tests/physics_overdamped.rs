//! The time step of overdamped bubbles (issue 11, deliverable 4; docs/MODEL.md,
//! "Time step").
//!
//! Reference: the exact one-step solution of linear drag combined with an explicit
//! contact spring, `v' = a v + (1 − a) F/c`, `x' = x + v' dt`, `F = −k x`,
//! `a = e^{−c dt/m}`, has the characteristic polynomial
//! `λ² − (1 + a − (1 − a) k dt/c) λ + a`, stable while `k dt/c < 2 coth(c dt/(2m))`
//! (`engine::stable_step_limit_s`): `2 sqrt(m/k)` without drag, `2 c/k` when drag
//! dominates. With the source's
//! viscosity as printed (η = 1.3 Pa s) a 1 mm bubble has `c = 6πηR = 0.0245 N s/m`
//! and `m/c = 0.26 µs`, so its step may be `c/k`, 17 times the inertial
//! `sqrt(m_c/k)` against a wall. Tolerances: the static overlap and the Stokes
//! velocity to 1e-9 (relative; the update is exact at rest and in free rise), the
//! stability boundary at ±5 % of the derived limit (a perturbation shrinks or grows by
//! three orders of magnitude in 80 steps).

mod support;

use sparge_pipe::config::Config;
use sparge_pipe::engine::{critical_time_step_s, stable_step_limit_s, Engine};
use sparge_pipe::math::Vec3;
use sparge_pipe::particles::{ParticleKind, Particles};
use sparge_pipe::physics::contact_law::normal_stiffness_n_m;
use sparge_pipe::physics::fluid::{sphere_volume_m3, stokes_drag_coefficient_n_s_m};
use sparge_pipe::scene::{ContactKind, Scene};
use support::engine::*;

const BUBBLE_R_M: f64 = 1e-3;
const GRAIN_R_M: f64 = 0.01;
const ETA_PA_S: f64 = 1.3;
const GRAIN_Z_M: f64 = 0.5;

/// MODEL.md's defaults with η = 1.3 Pa s, water to 1 m and frictionless bubbles.
fn overdamped_config(gravity_m_s2: f64) -> Config {
    let mut c = config(gravity_m_s2, Some(1.0));
    c.water.viscosity_pa_s = ETA_PA_S;
    for kind in [
        ContactKind::SoilBubble,
        ContactKind::BubbleBubble,
        ContactKind::BubbleWall,
    ] {
        let p = contact_mut(&mut c, kind);
        (p.friction, p.rolling_friction) = (0.0, 0.0);
    }
    c
}

fn bubble_drag_n_s_m() -> f64 {
    stokes_drag_coefficient_n_s_m(ETA_PA_S, BUBBLE_R_M, 0.0, 1.0)
}

fn bubble_mass_kg() -> f64 {
    sphere_mass_kg(BUBBLE_R_M, 1.5)
}

/// Soil–bubble stiffness of the default table, N/m.
fn soil_bubble_k_n_m(c: &Config) -> f64 {
    normal_stiffness_n_m(
        c.contacts.soil_bubble.effective_modulus_pa,
        BUBBLE_R_M,
        Some(GRAIN_R_M),
    )
}

/// Gap between the bubble and the grain above it (negative: overlap), m.
fn gap_above_m(e: &Engine, bubble: usize) -> f64 {
    GRAIN_Z_M - e.state.particles.position_m[bubble].z - GRAIN_R_M - BUBBLE_R_M
}

/// A bubble touching a fixed grain from below, at zero overlap; no walls.
fn bubble_under_grain(c: &Config) -> (Particles, Scene, usize) {
    let mut p = Particles::default();
    push_fixed_sphere(
        &mut p,
        ParticleKind::Soil,
        GRAIN_R_M,
        1650.0,
        Vec3::new(0.0, 0.0, GRAIN_Z_M),
    );
    let z = GRAIN_Z_M - GRAIN_R_M - BUBBLE_R_M;
    let b = push_sphere(
        &mut p,
        ParticleKind::Bubble,
        BUBBLE_R_M,
        1.5,
        Vec3::new(0.0, 0.0, z),
        Vec3::ZERO,
    );
    let s = scene(c, vec![], &p);
    (p, s, b)
}

#[test]
fn the_automatic_step_of_frictionless_overdamped_bubbles_is_their_drag_bound() {
    let c = overdamped_config(G);
    let (p, s, _) = bubble_under_grain(&c);
    let k_wall = normal_stiffness_n_m(c.contacts.bubble_wall.effective_modulus_pa, BUBBLE_R_M, None);
    let drag = bubble_drag_n_s_m();
    let critical = critical_time_step_s(&p, &s).unwrap();
    // The stiffest contact a bubble can form is the wall's; against it c/k binds.
    assert!(
        rel_err(critical, drag / k_wall) < 1e-12,
        "{critical} vs {}",
        drag / k_wall
    );
    let inertial = (bubble_mass_kg() / k_wall).sqrt();
    assert!(critical / inertial > 17.0, "speed-up {}", critical / inertial);
    // ... half the exact limit of that contact (here coth(c dt/2m) = 1 to double precision).
    let limit = stable_step_limit_s(bubble_mass_kg(), drag, k_wall);
    assert!(
        rel_err(critical, 0.5 * limit) < 1e-12,
        "{critical} vs half of {limit}"
    );

    // Bubbles with friction spin, and their rotation has no drag: the inertial bound.
    let mut frictional = config(G, Some(1.0));
    frictional.water.viscosity_pa_s = ETA_PA_S;
    let (p, s, _) = bubble_under_grain(&frictional);
    let critical = critical_time_step_s(&p, &s).unwrap();
    assert!(rel_err(critical, inertial) < 1e-12, "{critical} vs {inertial}");
    // Water's viscosity leaves the inertial bound: drag is far too weak to matter.
    let mut water = overdamped_config(G);
    water.water.viscosity_pa_s = 1.3e-3;
    let (p, s, _) = bubble_under_grain(&water);
    assert_eq!(critical_time_step_s(&p, &s).unwrap(), inertial);
}

#[test]
fn a_bubble_pressed_against_a_grain_relaxes_to_its_static_overlap_without_overshoot() {
    let c = overdamped_config(G);
    let (p, s, b) = bubble_under_grain(&c);
    let dt = critical_time_step_s(&p, &s).unwrap();
    let mut e = engine(s, p, dt);
    // Buoyancy less weight, balanced by the contact spring alone at rest.
    let lift_n = (1000.0 - 1.5) * sphere_volume_m3(BUBBLE_R_M) * G;
    let static_overlap_m = lift_n / soil_bubble_k_n_m(&c);
    let relaxation_steps = (bubble_drag_n_s_m() / soil_bubble_k_n_m(&c) / dt).ceil() as u64;
    let mut last = 0.0;
    for _ in 0..40 * relaxation_steps {
        run_steps(&mut e, 1);
        let overlap = -gap_above_m(&e, b);
        assert!(
            overlap >= last,
            "the overlap fell back: it oscillates ({overlap} after {last})"
        );
        assert!(
            overlap <= static_overlap_m * (1.0 + 1e-9),
            "overshoot: {overlap} > {static_overlap_m}"
        );
        last = overlap;
    }
    assert!(
        rel_err(last, static_overlap_m) < 1e-9,
        "{last} vs {static_overlap_m}"
    );
}

#[test]
fn a_free_overdamped_bubble_rises_at_its_stokes_velocity_at_the_long_step() {
    let c = overdamped_config(G);
    let (mut p, _, _) = bubble_under_grain(&c);
    p.retain_mask(&[false, true]);
    p.position_m[0].z = 0.2;
    let s = scene(&c, vec![], &p);
    let dt = critical_time_step_s(&p, &s).unwrap();
    let mut e = engine(s, p, dt);
    run_steps(&mut e, 200);
    let stokes = (1000.0 - 1.5) * sphere_volume_m3(BUBBLE_R_M) * G / bubble_drag_n_s_m();
    let v = e.state.particles.velocity_m_s[0];
    assert!(rel_err(v.z, stokes) < 1e-9, "{} vs {stokes}", v.z);
    assert!(v.x == 0.0 && v.y == 0.0);
}

/// A bubble squeezed between two fixed grains (overlap half its radius on each side,
/// no gravity), displaced by `offset_m` from the middle, stepped `steps` times at
/// `factor` times the derived limit for the pair of springs (2k). Returns the
/// offset from the middle at the end, or the engine's instability message.
fn squeezed_bubble_offset_m(factor: f64, offset_m: f64, steps: u64) -> Result<f64, String> {
    let c = overdamped_config(0.0);
    let squeeze_m = 0.5 * BUBBLE_R_M;
    let reach = GRAIN_R_M + BUBBLE_R_M - squeeze_m;
    let mut p = Particles::default();
    for z in [GRAIN_Z_M + reach, GRAIN_Z_M - reach] {
        push_fixed_sphere(
            &mut p,
            ParticleKind::Soil,
            GRAIN_R_M,
            1650.0,
            Vec3::new(0.0, 0.0, z),
        );
    }
    let at = Vec3::new(0.0, 0.0, GRAIN_Z_M + offset_m);
    let b = push_sphere(&mut p, ParticleKind::Bubble, BUBBLE_R_M, 1.5, at, Vec3::ZERO);
    let s = scene(&c, vec![], &p);
    let limit = stable_step_limit_s(bubble_mass_kg(), bubble_drag_n_s_m(), 2.0 * soil_bubble_k_n_m(&c));
    let mut e = engine(s, p, factor * limit);
    for _ in 0..steps {
        e.step(false).map_err(|i| i.to_string())?;
    }
    Ok(e.state.particles.position_m[b].z - GRAIN_Z_M)
}

#[test]
fn the_derived_limit_separates_decay_from_growth() {
    let offset = 1e-8;
    // Step multipliers −0.9 and −1.1: over 80 steps 2e-4 and 2e3.
    let below = squeezed_bubble_offset_m(0.95, offset, 80).expect("stable below the limit");
    let above = squeezed_bubble_offset_m(1.05, offset, 80).expect("linear growth, not yet a blow-up");
    assert!(
        below.abs() < 1e-3 * offset,
        "below the limit the offset decays: {below}"
    );
    assert!(
        above.abs() > 1e3 * offset,
        "above the limit the offset grows: {above}"
    );
}

#[test]
fn past_the_limit_the_run_stops_with_the_instability_message() {
    let message = squeezed_bubble_offset_m(1.5, 1e-8, 400).expect_err("unstable past the limit");
    assert!(
        message.contains("numerical instability") && message.contains("bubble") && message.contains("moved"),
        "{message}"
    );
}
