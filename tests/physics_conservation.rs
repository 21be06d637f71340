//! Conservation laws through collisions (MODEL.md §2), and thread-count
//! determinism of the engine (its module doc: "the same, bit for bit, for any
//! thread count").
//!
//! References: Newton's third law makes the pair forces cancel, so linear momentum
//! is conserved; the normal force acts along the line of centres and the
//! tangential force at one contact point shared by both bodies, with opposite
//! rolling moments, so angular momentum (orbital + spin) is conserved; with no
//! dashpot (β = 0) and no friction the contact is a conservative spring, so the
//! kinetic energy is returned after contact. With leapfrog steps the first two hold
//! exactly in exact arithmetic (the forces of a step sum to zero, and so do their
//! moments about the origin at the positions where they are evaluated), the third
//! to the integrator's error.
//!
//! Tolerances: linear momentum 1e-12 relative (round-off), angular momentum 1e-10
//! relative, kinetic energy and rebound speed 1 % at the default time step.

mod support;

use rand::{Rng, SeedableRng};
use sparge_pipe::engine::Engine;
use sparge_pipe::math::Vec3;
use sparge_pipe::particles::{ParticleKind, Particles};
use sparge_pipe::scene::{ContactKind, Wall};
use support::engine::*;

/// Two soil spheres of different sizes and densities meeting obliquely (impact
/// parameter 0.6 (R1 + R2), some relative motion out of plane) away from the origin,
/// so that the orbital angular momentum about it is not trivial. No gravity, no
/// water, β = 0, the given friction and rolling friction.
fn oblique_pair(friction: f64, rolling_friction: f64) -> Engine {
    let mut c = config(0.0, None);
    let p = contact_mut(&mut c, ContactKind::SoilSoil);
    p.normal_damping_ratio = 0.0;
    p.shear_damping_ratio = 0.0;
    p.friction = friction;
    p.rolling_friction = rolling_friction;
    let (r1, r2) = (8e-4, 1.1e-3);
    let (v1, v2) = (Vec3::new(0.08, 0.01, 0.02), Vec3::new(-0.05, 0.0, -0.01));
    let x1 = Vec3::new(0.01, 0.02, 0.005);
    let mut particles = Particles::default();
    push_sphere(&mut particles, ParticleKind::Soil, r1, 1650.0, x1, v1);
    push_sphere(&mut particles, ParticleKind::Soil, r2, 2650.0, x1, v2);
    particles.angular_velocity_rad_s[0] = Vec3::new(0.0, 0.0, 30.0);
    let scene = scene(&c, vec![], &particles);
    let dt = default_dt(&particles, &scene);
    // Put sphere 2 on the line of relative motion offset by the impact parameter.
    let u = v2 - v1;
    let u_hat = u / u.norm();
    let side = u_hat.cross(Vec3::new(0.0, 0.0, 1.0));
    let side = side / side.norm();
    let b = 0.6 * (r1 + r2);
    let along = ((r1 + r2).powi(2) - b * b).sqrt() + 10.3 * u.norm() * dt;
    particles.position_m[1] = x1 - u_hat * along + side * b;
    engine(scene, particles, dt)
}

fn gap(p: &Particles) -> f64 {
    (p.position_m[1] - p.position_m[0]).norm() - p.radius_m[0] - p.radius_m[1]
}

fn opening_rate(p: &Particles) -> f64 {
    let n = p.position_m[1] - p.position_m[0];
    (p.velocity_m_s[1] - p.velocity_m_s[0]).dot(n / n.norm())
}

struct Balance {
    momentum_err: f64,
    angular_momentum_err: f64,
    energy_change: f64,
    spin_change: f64,
}

fn collide(mut e: Engine) -> Balance {
    let before = e.state.particles.clone();
    let hit = with_threads(1, || observe_collision(&mut e, gap, opening_rate, 100_000));
    let after = &e.state.particles;
    let (p0, p1) = (momentum(&before), momentum(after));
    let (l0, l1) = (angular_momentum(&before), angular_momentum(after));
    let (e0, e1) = (kinetic_energy_j(&before), kinetic_energy_j(after));
    let b = Balance {
        momentum_err: (p1 - p0).norm() / p0.norm(),
        angular_momentum_err: (l1 - l0).norm() / l0.norm(),
        energy_change: (e1 - e0) / e0,
        spin_change: (0..2)
            .map(|i| (after.angular_velocity_rad_s[i] - before.angular_velocity_rad_s[i]).norm())
            .sum(),
    };
    println!(
        "{} steps in contact: momentum err {:.3e}, angular momentum err {:.3e}, energy change {:.3e}, spin change {:.3e} rad/s",
        hit.steps_in_contact, b.momentum_err, b.angular_momentum_err, b.energy_change, b.spin_change
    );
    b
}

/// Frictionless oblique collision with β = 0: momentum to round-off, angular
/// momentum to 1e-10, kinetic energy within 1 % at the default time step.
#[test]
fn frictionless_elastic_oblique_collision_conserves_momentum_and_energy() {
    let b = collide(oblique_pair(0.0, 0.0));
    assert!(
        b.momentum_err < 1e-12,
        "linear momentum changed by {:.3e}",
        b.momentum_err
    );
    assert!(
        b.angular_momentum_err < 1e-10,
        "angular momentum changed by {:.3e}",
        b.angular_momentum_err
    );
    assert!(
        b.energy_change.abs() < 0.01,
        "kinetic energy changed by {:.3} %",
        100.0 * b.energy_change
    );
}

/// The same collision with friction μ = 0.4 and rolling resistance μ_r = 0.3 (still
/// β = 0): the shear force and rolling moment exchange spin, and linear and angular
/// momentum (spin included) are still conserved to round-off. Energy is not: the
/// contact slides and the shear spring is released at separation; it must not grow.
#[test]
fn frictional_oblique_collision_conserves_linear_and_angular_momentum() {
    let b = collide(oblique_pair(0.4, 0.3));
    assert!(
        b.spin_change > 1.0,
        "friction should change the spins (changed by {} rad/s)",
        b.spin_change
    );
    assert!(
        b.momentum_err < 1e-12,
        "linear momentum changed by {:.3e}",
        b.momentum_err
    );
    assert!(
        b.angular_momentum_err < 1e-10,
        "angular momentum changed by {:.3e}",
        b.angular_momentum_err
    );
    assert!(
        b.energy_change < 1e-3,
        "friction created kinetic energy: {:.3e}",
        b.energy_change
    );
}

/// A soil sphere thrown at the floor with β = 0 and no gravity comes back with its
/// speed within 1 % at the default time step.
#[test]
fn elastic_sphere_rebounds_from_the_floor_with_its_speed() {
    let mut c = config(0.0, None);
    contact_mut(&mut c, ContactKind::SoilWall).normal_damping_ratio = 0.0;
    let (r, v0) = (8e-4, 0.1);
    let mut particles = Particles::default();
    push_sphere(
        &mut particles,
        ParticleKind::Soil,
        r,
        1650.0,
        Vec3::ZERO,
        Vec3::new(0.0, 0.0, -v0),
    );
    let scene = scene(&c, vec![floor()], &particles);
    let dt = default_dt(&particles, &scene);
    particles.position_m[0].z = r + v0 * dt * 10.4;
    let mut e = engine(scene, particles, dt);
    let hit = with_threads(1, || {
        observe_collision(
            &mut e,
            |p| p.position_m[0].z - p.radius_m[0],
            |p| p.velocity_m_s[0].z,
            100_000,
        )
    });
    let err = rel_err(hit.separation_speed_m_s, v0);
    println!(
        "rebound speed {:.8} m/s from {v0} m/s: err {err:.3e}",
        hit.separation_speed_m_s
    );
    assert!(err < 0.01, "rebound speed off by {:.3} %", 100.0 * err);
}

/// Particles after `steps` steps (a multiple of 10), neighbour builds and
/// touching contacts summed over samples every 10 steps, of a small dense scene:
/// `n` soil spheres of random radii (0.6–0.75 mm) on a jittered lattice (1.55 mm,
/// 6 × 6 per layer) with random velocities up to 1 m/s in a 12 mm square box with a floor, under gravity, half immersed in
/// water, with friction and rolling resistance (defaults) and local damping 0.3.
fn crowded_box_run(threads: usize, n: usize, steps: u64) -> (Particles, u64, u32) {
    let mut c = config(G, Some(0.006));
    c.water.viscosity_pa_s = 1.3e-3;
    let half = 0.006;
    let walls = vec![
        floor(),
        Wall::new("x_min", Vec3::new(-half, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0)),
        Wall::new("x_max", Vec3::new(half, 0.0, 0.0), Vec3::new(-1.0, 0.0, 0.0)),
        Wall::new("y_min", Vec3::new(0.0, -half, 0.0), Vec3::new(0.0, 1.0, 0.0)),
        Wall::new("y_max", Vec3::new(0.0, half, 0.0), Vec3::new(0.0, -1.0, 0.0)),
    ];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2024);
    let mut particles = Particles::default();
    let spacing = 1.55e-3;
    let per_side = 6;
    for k in 0..n {
        let (ix, iy, iz) = (k % per_side, (k / per_side) % per_side, k / (per_side * per_side));
        let jitter = |rng: &mut rand_chacha::ChaCha8Rng| (rng.random::<f64>() - 0.5) * 4e-5;
        let pos = Vec3::new(
            (ix as f64 - 2.5) * spacing + jitter(&mut rng),
            (iy as f64 - 2.5) * spacing + jitter(&mut rng),
            1e-3 + iz as f64 * spacing + jitter(&mut rng),
        );
        let vel = Vec3::new(
            rng.random::<f64>() - 0.5,
            rng.random::<f64>() - 0.5,
            rng.random::<f64>() - 0.5,
        ) * 2.0;
        let radius = 6e-4 + 1.5e-4 * rng.random::<f64>();
        push_sphere(&mut particles, ParticleKind::Soil, radius, 1650.0, pos, vel);
    }
    let mut scene = scene(&c, walls, &particles);
    scene.local_damping = 0.3;
    let dt = default_dt(&particles, &scene);
    let mut e = engine(scene, particles, dt);
    // Touching contacts summed over samples every 10 steps: how crowded it was.
    let mut touching = 0;
    with_threads(threads, || {
        for _ in 0..steps / 10 {
            run_steps(&mut e, 10);
            touching += e.contact_counts().iter().sum::<u32>() / 2;
        }
    });
    let timers = e.profile();
    (
        e.state.particles.clone(),
        timers.neighbour_builds + timers.neighbour_relists,
        touching,
    )
}

/// Regression guard for the determinism promise of `engine`: 600 spheres (more than
/// one neighbour-list chunk of 256, so the parallel build splits) colliding in a
/// small box for 3000 steps, their lists changed on the way (rebuilt or, for a few
/// fast particles, re-listed), give the same bits on 1 and 2 rayon threads, for every
/// position, velocity and spin.
#[test]
fn one_and_two_threads_give_identical_bits() {
    let (n, steps) = (600, 3000);
    let (one, builds, touching) = crowded_box_run(1, n, steps);
    let (two, _, _) = crowded_box_run(2, n, steps);
    println!("{n} spheres, {steps} steps: {builds} neighbour builds and re-listings, {touching} touching contacts over the samples");
    assert!(
        builds > 1 && touching > 1000,
        "the scene must change its lists and be crowded ({builds}, {touching})"
    );
    let bits = |v: &[Vec3]| {
        v.iter()
            .flat_map(|x| x.to_array().map(f64::to_bits))
            .collect::<Vec<u64>>()
    };
    assert_eq!(
        bits(&one.position_m),
        bits(&two.position_m),
        "positions differ between 1 and 2 threads"
    );
    assert_eq!(
        bits(&one.velocity_m_s),
        bits(&two.velocity_m_s),
        "velocities differ"
    );
    assert_eq!(
        bits(&one.angular_velocity_rad_s),
        bits(&two.angular_velocity_rad_s),
        "spins differ"
    );
}

/// Mechanical energy of a dry pile, J: translational and rotational kinetic energy
/// (I = 2/5 m R²) plus gravitational potential m g z. The contacts' elastic energy
/// is left out (at rest it is m g δ/2 per contact, δ ~ m g / k_n: about 1e-6 of m g R).
fn mechanical_energy_j(p: &Particles, gravity_m_s2: f64) -> f64 {
    (0..p.len())
        .map(|i| {
            let (m, r) = (p.mass_kg[i], p.radius_m[i]);
            0.5 * m * p.velocity_m_s[i].norm_sq()
                + 0.2 * m * r * r * p.angular_velocity_rad_s[i].norm_sq()
                + m * gravity_m_s2 * p.position_m[i].z
        })
        .sum()
}

/// A damped settle loses energy on average (BENCHMARKS.md, the stability issue's energy
/// checks): 27 grains dropped onto the floor from a jittered lattice with the default
/// soil contacts (β = 0.1, μ = 0.4, μ_r = 0.3) made softer (E* = 5 MPa, as the demo's)
/// and a step of 0.2 of the critical one, so that 0.25 s takes 60,000 steps; no water. Reference: every dashpot,
/// every sliding contact and the rolling limit only remove energy; the explicit step
/// adds an oscillating error of order (ω dt)², so the energy is compared as means over
/// windows of 1,000 steps, each at most 1e-4 of the energy lost so far above the one
/// before, and at the end the pile has lost more than half of the potential energy
/// above its floor bound (every grain on the floor) and is nearly at rest.
#[test]
fn a_damped_settle_loses_energy_on_average() {
    let g = 9.81;
    let mut c = config(g, None);
    set_all_contacts(&mut c, |p| p.effective_modulus_pa = 5e6);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let r = 1e-3;
    let mut particles = Particles::default();
    for (ix, iy, iz) in (0..27).map(|k| (k % 3, (k / 3) % 3, k / 9)) {
        let jitter = Vec3::new(rng.random_range(-0.2..0.2), rng.random_range(-0.2..0.2), 0.0) * r;
        let x = Vec3::new(ix as f64, iy as f64, iz as f64) * 2.4 * r + Vec3::new(0.0, 0.0, 2.0 * r) + jitter;
        push_sphere(&mut particles, ParticleKind::Soil, r, 1650.0, x, Vec3::ZERO);
    }
    let scene = scene(&c, vec![floor()], &particles);
    let dt = dt_with_safety(&particles, &scene, 0.2);
    let mut e = engine(scene, particles, dt);
    let e0 = mechanical_energy_j(&e.state.particles, g);
    let (windows, per_window) = (60, 1000);
    let mut means = Vec::new();
    with_threads(1, || {
        for _ in 0..windows {
            let mut sum = 0.0;
            for _ in 0..per_window {
                e.step(false).expect("stable step");
                sum += mechanical_energy_j(&e.state.particles, g);
            }
            means.push(sum / per_window as f64);
        }
    });
    let lost = e0 - means.last().unwrap();
    for (k, w) in means.windows(2).enumerate() {
        assert!(
            w[1] <= w[0] + 1e-4 * (e0 - w[0]).max(0.0) + 1e-12 * e0.abs(),
            "window {} gained energy: {:.9e} J after {:.9e} J",
            k + 1,
            w[1],
            w[0]
        );
    }
    let kinetic = kinetic_energy_j(&e.state.particles);
    println!(
        "{} steps of {dt:.3e} s: lost {lost:.3e} J of {e0:.3e} J; kinetic energy at the end {kinetic:.3e} J",
        windows * per_window
    );
    // Lower bound of the potential energy: every grain resting on the floor (z = R).
    let floor_j: f64 = (0..27).map(|i| e.state.particles.mass_kg[i] * g * r).sum();
    assert!(
        lost > 0.5 * (e0 - floor_j),
        "lost only {lost:.3e} J of the {:.3e} J the pile could fall through",
        e0 - floor_j
    );
    assert!(
        kinetic < 1e-3 * lost,
        "not at rest: kinetic {kinetic:.3e} J, lost {lost:.3e} J"
    );
}
