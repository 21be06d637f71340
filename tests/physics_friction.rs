//! A sphere sliding on a wall with Coulomb friction until it rolls (MODEL.md §2,
//! shear spring with the Coulomb limit, no rolling resistance).
//!
//! Reference: a solid sphere (I = 2/5 m R²) launched along a floor with speed v0 and
//! no spin slides under the kinetic friction μ m g, which slows it (`v = v0 − μ g t`)
//! and spins it up (`ω R = 5/2 μ g t`) until the contact point sticks, at
//! `t = 2 v0 / (7 μ g)`, after which it rolls at `5/7 v0` (angular momentum about
//! the contact point is conserved). E.g. Goldstein, or Kleppner & Kolenkow §7.
//!
//! Tolerance: rolling speed within 1 %, time to rolling within 3 %, at the default
//! time step. The sphere starts on the floor at its equilibrium overlap
//! `m g / k_n` so that it does not bounce.

mod support;

use sparge_pipe::math::Vec3;
use sparge_pipe::particles::{ParticleKind, Particles};
use sparge_pipe::physics::contact_law::normal_stiffness_n_m;
use sparge_pipe::scene::ContactKind;
use support::engine::*;

const RADIUS_M: f64 = 8e-4;
const DENSITY: f64 = 1650.0;
const FRICTION: f64 = 0.4;

struct Rolling {
    /// Time the contact point's slip speed first reached zero, s (interpolated).
    stick_time_s: f64,
    /// Centre speed half a rolling time after sticking, m/s.
    rolling_speed_m_s: f64,
    /// Largest |slip| / v0 seen after sticking.
    worst_slip_after: f64,
}

/// Launches a soil sphere on the floor with speed `v0` along the horizontal
/// direction at `heading_rad` from +x, and follows it to rolling.
fn slide_to_rolling(v0: f64, heading_rad: f64) -> Rolling {
    let heading = Vec3::new(heading_rad.cos(), heading_rad.sin(), 0.0);
    let mut c = config(G, None);
    let wall = contact_mut(&mut c, ContactKind::SoilWall);
    wall.friction = FRICTION;
    wall.rolling_friction = 0.0;
    let k_n = normal_stiffness_n_m(wall.effective_modulus_pa, RADIUS_M, None);
    let mut particles = Particles::default();
    let m = sphere_mass_kg(RADIUS_M, DENSITY);
    let overlap = m * G / k_n;
    push_sphere(
        &mut particles,
        ParticleKind::Soil,
        RADIUS_M,
        DENSITY,
        Vec3::new(0.0, 0.0, RADIUS_M - overlap),
        heading * v0,
    );
    let scene = scene(&c, vec![floor()], &particles);
    let dt = default_dt(&particles, &scene);
    let mut e = engine(scene, particles, dt);
    // Slip velocity of the contact point along the heading: (v + ω × a) · heading,
    // with the contact arm a = −(R − δ/2) ẑ.
    let slip = |p: &Particles| {
        let arm = Vec3::new(
            0.0,
            0.0,
            -(p.radius_m[0] - 0.5 * (p.radius_m[0] - p.position_m[0].z)),
        );
        (p.velocity_m_s[0] + p.angular_velocity_rad_s[0].cross(arm)).dot(heading)
    };
    let expected_time = 2.0 * v0 / (7.0 * FRICTION * G);
    let max_steps = (3.0 * expected_time / dt) as u64;
    with_threads(1, || {
        let (mut previous, mut previous_t) = (slip(&e.state.particles), 0.0);
        let mut stick_time = None;
        for _ in 0..max_steps {
            e.step(false).expect("stable step");
            let (s, t) = (slip(&e.state.particles), e.state.time_s);
            if s <= 0.0 {
                stick_time = Some(previous_t + (t - previous_t) * previous / (previous - s));
                break;
            }
            (previous, previous_t) = (s, t);
        }
        let stick_time_s = stick_time.expect("the sphere never stopped slipping");
        let mut worst_slip_after = 0.0f64;
        while e.state.time_s < stick_time_s + 0.5 * expected_time {
            e.step(false).expect("stable step");
            worst_slip_after = worst_slip_after.max(slip(&e.state.particles).abs() / v0);
        }
        Rolling {
            stick_time_s,
            rolling_speed_m_s: e.state.particles.velocity_m_s[0].dot(heading),
            worst_slip_after,
        }
    })
}

/// v0 = 0.1 and 0.05 m/s, along x and along a diagonal heading (30°): rolls at
/// 5/7 v0 within 1 % after 2 v0 / (7 μ g) within 3 %, and stays rolling (slip below
/// 1 % of v0) afterwards.
#[test]
fn sliding_sphere_reaches_five_sevenths_of_launch_speed() {
    for (v0, heading) in [(0.1, 0.0), (0.05, 0.0), (0.1, 30f64.to_radians())] {
        let r = slide_to_rolling(v0, heading);
        let expected_time = 2.0 * v0 / (7.0 * FRICTION * G);
        let (speed_err, time_err) = (
            rel_err(r.rolling_speed_m_s, 5.0 / 7.0 * v0),
            rel_err(r.stick_time_s, expected_time),
        );
        println!(
            "v0 {v0} heading {heading:.3}: rolling speed {:.6} (5/7 v0 = {:.6}, err {:.3e}); stick time {:.6e} s \
             (analytic {:.6e}, err {:.3e}); worst slip after {:.3e} v0",
            r.rolling_speed_m_s,
            5.0 / 7.0 * v0,
            speed_err,
            r.stick_time_s,
            expected_time,
            time_err,
            r.worst_slip_after
        );
        assert!(
            speed_err < 0.01,
            "v0 {v0}: rolling speed off by {:.3} %",
            100.0 * speed_err
        );
        assert!(
            time_err < 0.03,
            "v0 {v0}: time to rolling off by {:.3} %",
            100.0 * time_err
        );
        assert!(
            r.worst_slip_after < 0.01,
            "v0 {v0}: slipped again ({} v0)",
            r.worst_slip_after
        );
    }
}
