//! Rolling resistance on an inclined plane (MODEL.md §2: `|M_r| ≤ μ_r R̄ |F_n|`,
//! R̄ = R against a wall).
//!
//! Reference: on a slope θ a sphere held by friction needs the contact moment
//! `M = F_s R = m g sin θ R`, which the rolling limit `μ_r R m g cos θ` supplies
//! while `tan θ ≤ μ_r` (MODEL.md: "μ_r is the tangent of the steepest slope on which
//! rolling resistance alone holds a ball still"). Above it the moment sits on the
//! limit and the sphere rolls without slipping (friction needs
//! `2/7 tan θ + 5/7 μ_r < μ`) with `a = 5/7 g (sin θ − μ_r cos θ)`.
//!
//! Tolerances: 3° below the critical slope the centre moves less than 1e-4 R in
//! 0.2 s; 3° above it the sphere accelerates down the slope at the analytic rate
//! within 3 %. The sphere starts touching the plane at its equilibrium overlap
//! `m g cos θ / k_n`, at rest, with μ = 0.4 and μ_r = 0.3 at the default time step.
//! The grain is the 10 mm radius of the porosity study (MODEL.md §4), which keeps
//! 0.2 s at about 60,000 steps.

mod support;

use sparge_pipe::math::Vec3;
use sparge_pipe::particles::{ParticleKind, Particles};
use sparge_pipe::physics::contact_law::normal_stiffness_n_m;
use sparge_pipe::scene::{ContactKind, Wall};
use support::engine::*;

const RADIUS_M: f64 = 0.01;
const DENSITY: f64 = 1650.0;
const FRICTION: f64 = 0.4;
const ROLLING_FRICTION: f64 = 0.3;
const DURATION_S: f64 = 0.2;

/// What happened to a sphere left on a slope.
struct SlopeRun {
    /// Displacement of the centre along the downhill direction at the end, m.
    downhill_m: f64,
    /// Largest distance from the start seen, m.
    max_displacement_m: f64,
    /// Mean downhill acceleration over the second half of the run, m/s².
    late_acceleration_m_s2: f64,
}

/// A soil sphere left at rest on a plane through the origin tilted by `theta` about
/// y (downhill towards +x), gravity along −z.
fn leave_on_slope(theta_rad: f64) -> SlopeRun {
    let mut c = config(G, None);
    let wall = contact_mut(&mut c, ContactKind::SoilWall);
    wall.friction = FRICTION;
    wall.rolling_friction = ROLLING_FRICTION;
    let k_n = normal_stiffness_n_m(wall.effective_modulus_pa, RADIUS_M, None);
    let normal = Vec3::new(theta_rad.sin(), 0.0, theta_rad.cos());
    let downhill = Vec3::new(theta_rad.cos(), 0.0, -theta_rad.sin());
    let m = sphere_mass_kg(RADIUS_M, DENSITY);
    let overlap = m * G * theta_rad.cos() / k_n;
    let start = normal * (RADIUS_M - overlap);
    let mut particles = Particles::default();
    push_sphere(
        &mut particles,
        ParticleKind::Soil,
        RADIUS_M,
        DENSITY,
        start,
        Vec3::ZERO,
    );
    let scene = scene(&c, vec![Wall::new("slope", Vec3::ZERO, normal)], &particles);
    let dt = default_dt(&particles, &scene);
    let mut e = engine(scene, particles, dt);
    let steps = (DURATION_S / dt).round() as u64;
    with_threads(1, || {
        let mut max_displacement_m = 0.0f64;
        let mut halfway_velocity = 0.0;
        for n in 0..steps {
            e.step(false).expect("stable step");
            let p = &e.state.particles;
            max_displacement_m = max_displacement_m.max((p.position_m[0] - start).norm());
            if n + 1 == steps / 2 {
                halfway_velocity = p.velocity_m_s[0].dot(downhill);
            }
        }
        let p = &e.state.particles;
        let late = (p.velocity_m_s[0].dot(downhill) - halfway_velocity) / (dt * (steps - steps / 2) as f64);
        SlopeRun {
            downhill_m: (p.position_m[0] - start).dot(downhill),
            max_displacement_m,
            late_acceleration_m_s2: late,
        }
    })
}

/// 3° below atan μ_r (about 13.7°): the sphere stays put.
#[test]
fn rolling_resistance_holds_a_sphere_below_the_critical_slope() {
    let theta = ROLLING_FRICTION.atan() - 3f64.to_radians();
    let r = leave_on_slope(theta);
    println!(
        "θ {:.2}°: max displacement {:.3e} m = {:.3e} R, downhill {:.3e} m",
        theta.to_degrees(),
        r.max_displacement_m,
        r.max_displacement_m / RADIUS_M,
        r.downhill_m
    );
    assert!(
        r.max_displacement_m < 1e-4 * RADIUS_M,
        "moved {:.3e} m on a slope it should hold",
        r.max_displacement_m
    );
}

/// 3° above atan μ_r (about 19.7°): the sphere rolls down at `5/7 g (sin θ − μ_r cos θ)`.
#[test]
fn sphere_rolls_down_above_the_critical_slope() {
    let theta = ROLLING_FRICTION.atan() + 3f64.to_radians();
    let r = leave_on_slope(theta);
    let expected = 5.0 / 7.0 * G * (theta.sin() - ROLLING_FRICTION * theta.cos());
    let err = rel_err(r.late_acceleration_m_s2, expected);
    println!(
        "θ {:.2}°: downhill {:.4e} m (½ a t² = {:.4e}), acceleration {:.5} m/s² (analytic {:.5}, err {:.3e})",
        theta.to_degrees(),
        r.downhill_m,
        0.5 * expected * DURATION_S * DURATION_S,
        r.late_acceleration_m_s2,
        expected,
        err
    );
    assert!(
        r.downhill_m > 0.5 * 0.5 * expected * DURATION_S * DURATION_S,
        "did not roll down: {:.3e} m",
        r.downhill_m
    );
    assert!(err < 0.03, "rolling acceleration off by {:.3} %", 100.0 * err);
}
