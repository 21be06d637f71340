//! One bubble in still water without soil (MODEL.md §3, §5; issue 3, first test).
//!
//! Reference: Stokes drag on a sphere, `m dv/dt = (ρ_w − ρ_b) V g − 6 π η R v`,
//! whose solution from `v0` is `v(t) = v_t + (v0 − v_t) e^{−t/τ}` with
//! `τ = m / (6 π η R)` and `v_t = (ρ_w − ρ_b) V g / (6 π η R)` (Stokes 1851; e.g.
//! Batchelor, *An Introduction to Fluid Dynamics*, §4.9). Its integral is the height
//! `z(t) = z0 + v_t t + (v0 − v_t) τ (1 − e^{−t/τ})`.
//!
//! The bubble is the default one (R = 1 mm, 1.5 kg/m³), started at the injection
//! speed of 1.0 m/s upward, inside the box walls of the default configuration (it
//! touches none), at the engine's default automatic time step
//! (`choose_time_step_s`, safety 0.05 × the critical step of a bubble contact).
//! Tolerance: 0.5 % (the issue's), on the velocity at every step relative to
//! |v0 − v_t| and on the terminal velocity; the engine integrates the drag exactly,
//! so the measured errors (printed) are at rounding level.

mod support;

use sparge_pipe::checkpoint::{self, Checkpoint, Provenance, Stage, Status};
use sparge_pipe::config::{Config, SizeDistribution};
use sparge_pipe::engine::{choose_time_step_s, ContactState, Engine, State};
use sparge_pipe::math::Vec3;
use sparge_pipe::particles::{ParticleKind, Particles};
use sparge_pipe::physics::fluid::{sphere_volume_m3, stokes_terminal_velocity_m_s};
use sparge_pipe::scene::{box_walls, Scene};
use std::collections::BTreeMap;
use std::f64::consts::PI;

const R: f64 = 1e-3;
const RHO_B: f64 = 1.5;
const V0: f64 = 1.0;

fn bubble_mass_kg() -> f64 {
    RHO_B * sphere_volume_m3(R)
}

/// The default configuration with viscosity `eta` (box 0.6 × 0.12 × 0.8 m, water to
/// the top).
fn config_with_viscosity(eta: f64) -> Config {
    let mut c = Config::default();
    c.water.viscosity_pa_s = eta;
    support::sparge::checked(c)
}

/// One default bubble at (0, 0, 0.05) m moving up at 1 m/s, in the scene of `c`
/// (box walls, no soil), at the time step `choose_time_step_s` picks for it.
fn free_bubble(c: &Config) -> Engine {
    let mut p = Particles::default();
    p.push(
        0,
        ParticleKind::Bubble,
        R,
        bubble_mass_kg(),
        Vec3::new(0.0, 0.0, 0.05),
        Vec3::new(0.0, 0.0, V0),
        false,
    );
    let scene = Scene::from_config(c, c.sparge.local_damping, R);
    let mut state = State {
        particles: p,
        ..Default::default()
    };
    state.dt_s = choose_time_step_s(&c.numerics.time_step, &state.particles, &scene).expect("time step");
    Engine::new(scene, state, ContactState::default())
}

/// Steps until `t_end`, returning the largest error of the velocity against the
/// exponential relaxation, relative to |v0 − v_t|.
fn run_against_exponential(e: &mut Engine, v_t: f64, tau: f64, t_end: f64) -> f64 {
    let mut worst = 0.0f64;
    support::engine::with_threads(1, || {
        while e.state.time_s < t_end {
            e.step(false).expect("a free bubble never goes unstable");
            let exact = v_t + (V0 - v_t) * (-e.state.time_s / tau).exp();
            let v = e.state.particles.velocity_m_s[0];
            assert!(
                v.is_finite() && e.state.particles.position_m[0].is_finite(),
                "non-finite at step {}",
                e.state.step
            );
            worst = worst.max((v.z - exact).abs() / (V0 - v_t).abs());
        }
    });
    worst
}

/// η = 1.3e-3 Pa s (the default): τ ≈ 0.26 ms, v_t ≈ 1.675 m/s. Over 10 τ the
/// velocity follows the exponential within 0.5 % of |v0 − v_t| at every step, ends
/// at v_t within 0.5 %, and the height follows `z(t)` within 0.5 % of the rise.
#[test]
fn free_bubble_relaxes_to_the_stokes_velocity_along_the_exponential() {
    let eta = 1.3e-3;
    let c = config_with_viscosity(eta);
    let v_t = stokes_terminal_velocity_m_s(R, RHO_B, 1000.0, eta, support::engine::G);
    assert!(
        support::engine::rel_err(
            v_t,
            2.0 / 9.0 * (1000.0 - RHO_B) * support::engine::G * R * R / eta
        ) < 1e-12
    );
    let tau = bubble_mass_kg() / (6.0 * PI * eta * R);
    let mut e = free_bubble(&c);
    let dt = e.state.dt_s;
    let z0 = e.state.particles.position_m[0].z;
    let worst = run_against_exponential(&mut e, v_t, tau, 10.0 * tau);
    let (t, p) = (e.state.time_s, &e.state.particles);
    let v_err = support::engine::rel_err(p.velocity_m_s[0].z, v_t);
    let z_exact = z0 + v_t * t + (V0 - v_t) * tau * (1.0 - (-t / tau).exp());
    let z_err = (p.position_m[0].z - z_exact).abs() / (z_exact - z0);
    println!(
        "η {eta}: dt {dt:.3e} s (τ/dt {:.0}), {} steps; v {:.9} m/s vs v_t {v_t:.9} (err {v_err:.2e}); worst step err {worst:.2e}; \
         height err {z_err:.2e} of the rise",
        tau / dt,
        e.state.step,
        p.velocity_m_s[0].z
    );
    assert!(
        worst < 0.005,
        "velocity off the exponential by {:.3} % of |v0 − v_t|",
        100.0 * worst
    );
    assert!(v_err < 0.005, "terminal velocity off by {:.3} %", 100.0 * v_err);
    assert!(z_err < 0.005, "height off by {:.3} % of the rise", 100.0 * z_err);
    assert!(
        p.velocity_m_s[0].x == 0.0 && p.velocity_m_s[0].y == 0.0,
        "sideways drift {:?}",
        p.velocity_m_s[0]
    );
}

/// η = 1.3 Pa s (the value printed in the source): τ ≈ 0.26 µs, about the default
/// step itself (explicit drag would be at its stability edge; the exact step is
/// not). At the default automatic step the bubble stays finite, follows the
/// exponential within 0.5 % at every step and then rises at v_t ≈ 1.7 mm/s within
/// 0.5 % for 2000 further steps; the same at the critical step of a bubble contact
/// (dt/τ ≈ 17).
#[test]
fn viscous_bubble_stays_finite_and_correct_at_the_default_time_step() {
    let eta = 1.3;
    let c = config_with_viscosity(eta);
    let v_t = stokes_terminal_velocity_m_s(R, RHO_B, 1000.0, eta, support::engine::G);
    let tau = bubble_mass_kg() / (6.0 * PI * eta * R);
    let default_dt = free_bubble(&c).state.dt_s;
    let safety = support::engine::default_safety();
    for dt in [default_dt, default_dt / safety] {
        let mut e = free_bubble(&c);
        e.state.dt_s = dt;
        let worst = run_against_exponential(&mut e, v_t, tau, 20.0 * tau);
        let (z1, t1) = (e.state.particles.position_m[0].z, e.state.time_s);
        let mut worst_late = 0.0f64;
        support::engine::with_threads(1, || {
            for _ in 0..2000 {
                e.step(false).expect("stable step");
                worst_late =
                    worst_late.max(support::engine::rel_err(e.state.particles.velocity_m_s[0].z, v_t));
            }
        });
        let rise = (e.state.particles.position_m[0].z - z1) / (e.state.time_s - t1);
        let rise_err = support::engine::rel_err(rise, v_t);
        println!(
            "η {eta}: dt {dt:.3e} s (dt/τ {:.2}): worst step err {worst:.2e} of |v0 − v_t|; later |v − v_t|/v_t ≤ {worst_late:.2e}; \
             rise rate err {rise_err:.2e} (v_t {v_t:.4e} m/s)",
            dt / tau
        );
        assert!(
            worst < 0.005,
            "dt {dt:.3e}: velocity off the exponential by {:.3} %",
            100.0 * worst
        );
        assert!(
            worst_late < 0.005,
            "dt {dt:.3e}: terminal velocity off by {:.3} %",
            100.0 * worst_late
        );
        assert!(
            rise_err < 0.005,
            "dt {dt:.3e}: rise rate off by {:.3} %",
            100.0 * rise_err
        );
    }
}

/// The same free bubble through the real `sparge` stage: a hand-written settled
/// checkpoint with no soil, a nozzle exactly one bubble high (so the bubble starts
/// at z = R), one injection (the interval exceeds the run). The bubble vents once,
/// when its top reaches the surface at the time `z(t) + R = z_w` of the Stokes rise
/// above (within 2 steps: the exit is detected at the end of a step), at the x, y of
/// its injection inside the nozzle footprint; afterwards the box is empty and the
/// counters read injected 1 = vented 1.
#[test]
fn single_bubble_through_the_stage_vents_once_at_the_stokes_rise_time() {
    let dir = tempfile::tempdir().unwrap();
    let mut c = Config::default();
    c.r#box.x_m = 0.06;
    c.r#box.y_m = 0.04;
    c.r#box.z_m = 0.10;
    let surface = 0.015;
    c.water.surface_z_m = Some(surface);
    c.bubble.size = SizeDistribution::Monosize { radius_m: R };
    c.nozzle.size_m = [0.01, 0.01, 2.0 * R];
    c.sparge.injection_interval_s = 1.0;
    c.sparge.max_time_s = 0.012;
    c.sparge.counters_every_steps = 1000;
    c.sparge.trajectory_every_bubble = 1;
    let c = support::sparge::checked(c);
    let settled = dir.path().join("settled.h5");
    let ckpt = Checkpoint {
        stage: Stage::Settle,
        status: Status::Final,
        config_yaml: sparge_pipe::config::to_yaml(&c),
        models: sparge_pipe::checkpoint::Models::of(&c),
        state: State {
            particles: Particles::default(),
            step: 0,
            time_s: 0.0,
            dt_s: 1e-6,
        },
        contacts: ContactState::default(),
        walls: box_walls(&c),
        rng: None,
        provenance: Provenance {
            program_version: "test".into(),
            seed: c.seed,
            ..Default::default()
        },
        measurements: BTreeMap::new(),
    };
    checkpoint::write(&settled, &ckpt, false).expect("write the hand-made settled sample");
    let out = dir.path().join("sparge.h5");
    let report = support::binary::timed("single-bubble sparge", || {
        support::engine::with_threads(1, || {
            support::sparge::run_to_end(&support::sparge::options(&settled, &out, None))
        })
    });
    let f = support::sparge::read_sparge(&out);
    let exits = &f.record.exits;
    assert_eq!(exits.len(), 1, "exactly one exit: {exits:?}");
    let ex = exits[0];
    let eta = c.water.viscosity_pa_s;
    let (v_t, tau) = (
        stokes_terminal_velocity_m_s(R, RHO_B, 1000.0, eta, support::engine::G),
        bubble_mass_kg() / (6.0 * PI * eta * R),
    );
    // Solve z0 + R + v_t t + (v0 − v_t) τ (1 − e^{−t/τ}) = z_w for t (Newton; monotone).
    let (z0, mut t) = (R, (surface - 2.0 * R) / v_t);
    for _ in 0..50 {
        let g = z0 + R + v_t * t + (V0 - v_t) * tau * (1.0 - (-t / tau).exp()) - surface;
        t -= g / (v_t + (V0 - v_t) * (-t / tau).exp());
    }
    let dt = report.dt_s;
    println!(
        "exit at {:.9e} s, Stokes rise predicts {t:.9e} s (difference {:.2} steps of {dt:.3e} s)",
        ex.time_s,
        (ex.time_s - t) / dt
    );
    assert_eq!(ex.injection_time_s, 0.0);
    assert!(
        (ex.time_s - t).abs() <= 2.0 * dt,
        "exit at {} s, expected {t} s",
        ex.time_s
    );
    let half = 0.005 - R;
    assert!(
        ex.x_m.abs() <= half && ex.y_m.abs() <= half,
        "a vertical rise exits above the nozzle: {ex:?}"
    );
    let last = f.record.counters.last().unwrap().1;
    assert_eq!((last.injected, last.vented, last.in_box, last.lost), (1, 1, 0, 0));
    assert_eq!(f.ckpt.state.particles.len(), 0, "the vented bubble is gone");
    assert!(f.record.injection.injection_time_s.is_empty());
    assert_eq!(f.record.injection.requested, 1);
}
