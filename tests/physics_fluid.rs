//! Body forces from still water (MODEL.md §3: gravity, buoyancy `ρ_w V g`, Stokes
//! drag `−6 π η R v`).
//!
//! References:
//! - Stokes settling: `m dv/dt = (ρ_w − ρ_p) V g − 6 π η R v` has the solution
//!   `v(t) = v_t + (v0 − v_t) e^{−t/τ}` with `v_t = 2/9 (ρ_w − ρ_p) g R² / η` and
//!   `τ = m / (6 π η R)` (Stokes 1851; e.g. Batchelor, *An Introduction to Fluid
//!   Dynamics*, §4.9).
//! - Hydrostatics: a sphere resting on the floor under water carries on the floor
//!   its submerged weight `(ρ_p − ρ_w) V g` (Archimedes).
//!
//! Tolerances: 0.5 % on the terminal velocity, on the trajectory (relative to
//! |v0 − v_t|) and on the floor force. The drag is integrated exactly over a step, so
//! the settling test chooses the step from its motion alone (a move of 0.1 R per
//! step at the largest speed, within the engine's guard of 0.5 R), not from a
//! contact; the
//! floor test uses the default step of its wall contact; the bubble test uses the
//! source's step range (the critical step of a bubble contact and a fraction of it).

mod support;

use sparge_pipe::math::Vec3;
use sparge_pipe::particles::{ParticleKind, Particles};
use sparge_pipe::physics::contact_law::normal_stiffness_n_m;
use sparge_pipe::physics::fluid::{sphere_volume_m3, stokes_terminal_velocity_m_s};
use std::f64::consts::PI;
use support::engine::*;

const WATER_DENSITY: f64 = 1000.0;

/// Stokes terminal velocity written out (positive up): `2/9 (ρ_w − ρ_p) g R² / η`.
fn analytic_terminal_velocity(radius_m: f64, density: f64, viscosity: f64) -> f64 {
    2.0 / 9.0 * (WATER_DENSITY - density) * G * radius_m * radius_m / viscosity
}

/// A single sphere in deep still water (surface 1 km above it, no walls) with the
/// given viscosity, started with vertical velocity `v0`, stepped with `dt_s`.
fn sphere_in_water(
    kind: ParticleKind,
    radius_m: f64,
    density: f64,
    viscosity: f64,
    v0: f64,
    dt_s: f64,
) -> sparge_pipe::engine::Engine {
    let mut c = config(G, Some(1000.0));
    c.water.viscosity_pa_s = viscosity;
    c.water.density_kg_m3 = WATER_DENSITY;
    let mut particles = Particles::default();
    push_sphere(
        &mut particles,
        kind,
        radius_m,
        density,
        Vec3::ZERO,
        Vec3::new(0.0, 0.0, v0),
    );
    let scene = scene(&c, vec![], &particles);
    engine(scene, particles, dt_s)
}

/// A default soil grain (R = 0.8 mm, 1650 kg/m³) in water of 1.3e-3 Pa s, dropped
/// from rest: its velocity follows `v_t + (v0 − v_t) e^{−t/τ}` within 0.5 % of
/// |v_t| at every step, and after 10 τ it settles at v_t (−0.70 m/s) within 0.5 %.
#[test]
fn soil_grain_settles_at_stokes_velocity_along_exponential() {
    let (r, rho, eta) = (8e-4, 1650.0, 1.3e-3);
    let v_t = analytic_terminal_velocity(r, rho, eta);
    assert!(rel_err(stokes_terminal_velocity_m_s(r, rho, WATER_DENSITY, eta, G), v_t) < 1e-12);
    let tau = sphere_mass_kg(r, rho) / (6.0 * PI * eta * r);
    for v0 in [0.0f64, 0.5] {
        let dt = 0.1 * r / v_t.abs().max(v0.abs());
        let mut e = sphere_in_water(ParticleKind::Soil, r, rho, eta, v0, dt);
        let mut worst = 0.0f64;
        with_threads(1, || {
            while e.state.time_s < 10.0 * tau {
                e.step(false).expect("stable step");
                let exact = v_t + (v0 - v_t) * (-e.state.time_s / tau).exp();
                worst = worst.max((e.state.particles.velocity_m_s[0].z - exact).abs() / (v0 - v_t).abs());
            }
        });
        let v = e.state.particles.velocity_m_s[0];
        let err = rel_err(v.z, v_t);
        println!("v0 {v0}, dt {dt:.3e} s = τ/{:.0}: v after 10 τ {:.6} m/s, v_t {:.6} m/s, err {:.3e}; worst trajectory err {:.3e}", tau / dt, v.z, v_t, err, worst);
        assert!(err < 0.005, "terminal velocity off by {:.3} %", 100.0 * err);
        assert!(
            worst < 0.005,
            "trajectory off the exponential by {:.3} % of |v0 − v_t|",
            100.0 * worst
        );
        assert!(v.x == 0.0 && v.y == 0.0, "sideways drift {v:?}");
    }
}

/// A soil grain resting on the floor under water: once the bounce has died out, the
/// floor's normal force `k_n δ` equals the submerged weight `(ρ_p − ρ_w) V g` within
/// 0.5 %. The contact force is also read through the engine's force balance (its
/// applied-force sum is |contact| + |gravity + buoyancy| + |drag|), which must agree.
#[test]
fn grain_on_floor_under_water_carries_its_submerged_weight() {
    let (r, rho) = (8e-4, 1650.0);
    let c = config(G, Some(0.8));
    let mut particles = Particles::default();
    push_sphere(
        &mut particles,
        ParticleKind::Soil,
        r,
        rho,
        Vec3::new(0.0, 0.0, r),
        Vec3::ZERO,
    );
    let scene = scene(&c, vec![floor()], &particles);
    let k_n = normal_stiffness_n_m(c.contacts.soil_wall.effective_modulus_pa, r, None);
    let dt = default_dt(&particles, &scene);
    let m = sphere_mass_kg(r, rho);
    // e-folding time of the bounce: 1 / (β ω) with β = 0.1; wait 40 of them.
    let settle_s = 40.0 / (c.contacts.soil_wall.normal_damping_ratio * (k_n / m).sqrt());
    let mut e = engine(scene, particles, dt);
    let balance = with_threads(1, || {
        run_steps(&mut e, (settle_s / dt) as u64);
        e.step(true).expect("stable step").expect("balance asked for")
    });
    let submerged_weight = (rho - WATER_DENSITY) * sphere_volume_m3(r) * G;
    let overlap = r - e.state.particles.position_m[0].z;
    let spring_force = k_n * overlap;
    let v = e.state.particles.velocity_m_s[0].norm();
    let drag = 6.0 * PI * c.water.viscosity_pa_s * r * v;
    let from_balance = balance.mean_applied_n - submerged_weight - drag;
    println!(
        "k_n δ = {spring_force:.6e} N, from force balance {from_balance:.6e} N, submerged weight {submerged_weight:.6e} N, \
         residual speed {v:.3e} m/s, ratio {:.3e}",
        balance.ratio()
    );
    assert!(
        rel_err(spring_force, submerged_weight) < 0.005,
        "floor force k_n δ off by {:.3} %",
        100.0 * rel_err(spring_force, submerged_weight)
    );
    assert!(
        rel_err(from_balance, submerged_weight) < 0.005,
        "floor force from the balance off by {:.3} %",
        100.0 * rel_err(from_balance, submerged_weight)
    );
}

/// A 1 mm bubble (1.5 kg/m³) in water of η = 1.3 Pa s, the viscosity the source
/// prints (MODEL.md §3): τ ≈ 2.6e-7 s, far below the practical steps tried here
/// (the default automatic step, ≈ 2.2e-7 s, and the critical step of a bubble
/// contact, ≈ 4.5e-6 s, i.e. dt/τ up to ≈ 17). Started at the injection speed of
/// 1 m/s, it stays finite and after 20 τ rises at v_t ≈ 1.7 mm/s within 0.5 %, its
/// height then growing at v_t within 0.5 %.
#[test]
fn bubble_in_viscous_water_stays_finite_and_rises_at_terminal_velocity() {
    let (r, rho, eta) = (1e-3, 1.5, 1.3);
    let v_t = analytic_terminal_velocity(r, rho, eta);
    let tau = sphere_mass_kg(r, rho) / (6.0 * PI * eta * r);
    let mut probe = Particles::default();
    push_sphere(&mut probe, ParticleKind::Bubble, r, rho, Vec3::ZERO, Vec3::ZERO);
    let mut c = config(G, Some(1000.0));
    c.water.viscosity_pa_s = eta;
    let probe_scene = scene(&c, vec![], &probe);
    let critical = dt_with_safety(&probe, &probe_scene, 1.0);
    let bubble_wall_k = normal_stiffness_n_m(c.contacts.bubble_wall.effective_modulus_pa, r, None);
    assert!(rel_err(critical, (sphere_mass_kg(r, rho) / bubble_wall_k).sqrt()) < 1e-12);
    for dt in [default_dt(&probe, &probe_scene), critical] {
        let mut e = sphere_in_water(ParticleKind::Bubble, r, rho, eta, 1.0, dt);
        let (z1, t1) = with_threads(1, || {
            while e.state.time_s < 20.0 * tau {
                e.step(false).expect("stable step");
            }
            let start = (e.state.particles.position_m[0].z, e.state.time_s);
            run_steps(&mut e, 1000);
            start
        });
        let p = &e.state.particles;
        assert!(p.position_m[0].is_finite() && p.velocity_m_s[0].is_finite());
        let v_err = rel_err(p.velocity_m_s[0].z, v_t);
        let rise_rate = (p.position_m[0].z - z1) / (e.state.time_s - t1);
        let rise_err = rel_err(rise_rate, v_t);
        println!(
            "dt {dt:.3e} s (dt/τ {:.2}): v {:.6e} m/s, v_t {v_t:.6e}, err {v_err:.3e}; rise rate err {rise_err:.3e}",
            dt / tau,
            p.velocity_m_s[0].z
        );
        assert!(
            v_err < 0.005,
            "dt {dt:.3e}: bubble velocity off by {:.3} %",
            100.0 * v_err
        );
        assert!(
            rise_err < 0.005,
            "dt {dt:.3e}: rise rate off by {:.3} %",
            100.0 * rise_err
        );
    }
}

/// Buoyancy is switched off above the water: a sphere above the surface falls
/// freely (`v = −g t` exactly for a constant force), with neither buoyancy nor drag.
#[test]
fn sphere_above_the_surface_falls_freely() {
    let c = config(G, Some(0.0));
    let mut particles = Particles::default();
    push_sphere(
        &mut particles,
        ParticleKind::Soil,
        8e-4,
        1650.0,
        Vec3::new(0.0, 0.0, 10.0),
        Vec3::ZERO,
    );
    let scene = scene(&c, vec![], &particles);
    let mut e = engine(scene, particles, 1e-4);
    with_threads(1, || run_steps(&mut e, 1000));
    let v = e.state.particles.velocity_m_s[0].z;
    assert!(
        rel_err(v, -G * e.state.time_s) < 1e-12,
        "v {v} after {} s",
        e.state.time_s
    );
}

/// Two soil grains stacked on the floor under water (0.8 and 1.0 mm, the lighter
/// on top): at rest the floor carries both submerged weights, `k_wall δ_wall =
/// W1 + W2`, and the grain–grain contact the upper one, `k_pair δ_pair = W_top`,
/// with `k_pair = π min(R)² E* / (R1 + R2)`; both within 0.5 %.
#[test]
fn stacked_grains_under_water_pass_their_submerged_weights_down() {
    let (r_bottom, r_top, rho) = (1e-3, 8e-4, 1650.0);
    let c = config(G, Some(0.8));
    let mut particles = Particles::default();
    push_sphere(
        &mut particles,
        ParticleKind::Soil,
        r_bottom,
        rho,
        Vec3::new(0.0, 0.0, r_bottom),
        Vec3::ZERO,
    );
    push_sphere(
        &mut particles,
        ParticleKind::Soil,
        r_top,
        rho,
        Vec3::new(0.0, 0.0, 2.0 * r_bottom + r_top),
        Vec3::ZERO,
    );
    let scene = scene(&c, vec![floor()], &particles);
    let dt = default_dt(&particles, &scene);
    let e_star = c.contacts.soil_soil.effective_modulus_pa;
    let k_wall = PI * r_bottom * c.contacts.soil_wall.effective_modulus_pa;
    let k_pair = PI * r_top * r_top * e_star / (r_bottom + r_top);
    let submerged = |r: f64| (rho - WATER_DENSITY) * sphere_volume_m3(r) * G;
    // The slowest mode is the top grain on the pair spring; wait 60 e-foldings of it.
    let omega = (k_pair / sphere_mass_kg(r_top, rho)).sqrt();
    let settle_s = 60.0 / (c.contacts.soil_soil.normal_damping_ratio * omega);
    let mut e = engine(scene, particles, dt);
    with_threads(1, || run_steps(&mut e, (settle_s / dt) as u64));
    let p = &e.state.particles;
    let wall_force = k_wall * (r_bottom - p.position_m[0].z);
    let pair_force = k_pair * (r_bottom + r_top - (p.position_m[1] - p.position_m[0]).norm());
    let (wall_expected, pair_expected) = (submerged(r_bottom) + submerged(r_top), submerged(r_top));
    println!(
        "floor {wall_force:.6e} N (expected {wall_expected:.6e}), pair {pair_force:.6e} N (expected {pair_expected:.6e}), \
         lateral drift {:.3e} m",
        p.position_m[1].x.hypot(p.position_m[1].y)
    );
    assert!(
        rel_err(wall_force, wall_expected) < 0.005,
        "floor force off by {:.3} %",
        100.0 * rel_err(wall_force, wall_expected)
    );
    assert!(
        rel_err(pair_force, pair_expected) < 0.005,
        "pair force off by {:.3} %",
        100.0 * rel_err(pair_force, pair_expected)
    );
}

/// Partial immersion (exact cap buoyancy, drag scaled by the immersed fraction): a
/// sphere of half the water's density floats with its centre at the surface, where
/// the immersed cap is half the sphere. Within 0.5 % of R, after the heave
/// oscillation (ω = sqrt(ρ_w g π R² / m)) has been damped by the drag for 40 τ.
/// No contacts, so the step is ω dt = 0.01.
#[test]
fn half_density_sphere_floats_with_its_centre_at_the_surface() {
    let (r, rho, eta, surface) = (8e-4, 500.0, 1.3e-3, 0.5);
    let mut c = config(G, Some(surface));
    c.water.viscosity_pa_s = eta;
    let mut particles = Particles::default();
    push_sphere(
        &mut particles,
        ParticleKind::Soil,
        r,
        rho,
        Vec3::new(0.0, 0.0, surface - 0.7 * r),
        Vec3::ZERO,
    );
    let scene = scene(&c, vec![], &particles);
    let m = sphere_mass_kg(r, rho);
    let omega = (WATER_DENSITY * G * PI * r * r / m).sqrt();
    // The drag acts on the immersed half only: relaxation time 2 τ.
    let tau = m / (6.0 * PI * eta * r);
    let dt = 0.01 / omega;
    let mut e = engine(scene, particles, dt);
    with_threads(1, || run_steps(&mut e, (40.0 * tau / dt) as u64));
    let z = e.state.particles.position_m[0].z;
    println!(
        "floating centre {:.6e} R from the surface (ω {omega:.1} rad/s, τ {tau:.3e} s)",
        (z - surface) / r
    );
    assert!(
        (z - surface).abs() < 0.005 * r,
        "floats at {:.4} R from the surface",
        (z - surface) / r
    );
}
