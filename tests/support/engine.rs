//! Engine scenes of the physics verification tests (`physics_*.rs`,
//! `liggghts_compare`, `sparge_free_bubble`): small scenes built through the
//! library API only (`Scene::from_config` with gravity and water adjusted and the
//! walls replaced, `Engine::new` on a hand-made `State`).
//!
//! Every helper works in SI units. The time step of a test comes from the physics:
//! [`default_dt`] is what the engine's automatic step would choose
//! (`safety × critical_time_step_s` with the safety of `TimeStepConfig::default()`),
//! [`dt_with_safety`] the same with another safety factor.

use sparge_pipe::config::{Config, ContactParams, TimeStepConfig};
use sparge_pipe::engine::{critical_time_step_s, ContactState, Engine, State};
use sparge_pipe::math::Vec3;
use sparge_pipe::particles::{ParticleKind, Particles};
use sparge_pipe::physics::fluid::sphere_volume_m3;
use sparge_pipe::scene::{ContactKind, Scene, Wall};

/// Standard gravity used by the model (MODEL.md §3), m/s².
pub const G: f64 = 9.81;

/// A configuration with the MODEL.md defaults, the given gravity, and either the
/// default water (surface at `water_surface_z_m`) or none at all (`None`: the
/// surface is put far below every particle, so there is neither buoyancy nor drag).
pub fn config(gravity_m_s2: f64, water_surface_z_m: Option<f64>) -> Config {
    let mut c = Config {
        gravity_m_s2,
        ..Config::default()
    };
    c.water.surface_z_m = Some(water_surface_z_m.unwrap_or(-1.0e9));
    c
}

/// The contact parameters of one kind in a configuration.
pub fn contact_mut(config: &mut Config, kind: ContactKind) -> &mut ContactParams {
    let t = &mut config.contacts;
    match kind {
        ContactKind::SoilSoil => &mut t.soil_soil,
        ContactKind::SoilWall => &mut t.soil_wall,
        ContactKind::SoilBubble => &mut t.soil_bubble,
        ContactKind::BubbleBubble => &mut t.bubble_bubble,
        ContactKind::BubbleWall => &mut t.bubble_wall,
    }
}

/// Sets the same parameters on every contact kind.
pub fn set_all_contacts(config: &mut Config, f: impl Fn(&mut ContactParams)) {
    for kind in ContactKind::ALL {
        f(contact_mut(config, kind));
    }
}

/// The scene of `config` without local damping, with `walls` instead of the box
/// walls; the Verlet skin is set from the smallest radius of `particles`.
pub fn scene(config: &Config, walls: Vec<Wall>, particles: &Particles) -> Scene {
    let smallest = particles.radius_m.iter().cloned().fold(f64::INFINITY, f64::min);
    let mut s = Scene::from_config(config, 0.0, smallest);
    s.walls = walls;
    s
}

/// The floor wall of the default box: the plane z = 0, inside above.
pub fn floor() -> Wall {
    Wall::new("floor", Vec3::ZERO, Vec3::new(0.0, 0.0, 1.0))
}

/// Mass of a sphere, kg.
pub fn sphere_mass_kg(radius_m: f64, density_kg_m3: f64) -> f64 {
    density_kg_m3 * sphere_volume_m3(radius_m)
}

/// Appends a moving sphere (next id, no spin) and returns its index.
pub fn push_sphere(
    particles: &mut Particles,
    kind: ParticleKind,
    radius_m: f64,
    density_kg_m3: f64,
    position_m: Vec3,
    velocity_m_s: Vec3,
) -> usize {
    let id = particles.next_id();
    particles.push(
        id,
        kind,
        radius_m,
        sphere_mass_kg(radius_m, density_kg_m3),
        position_m,
        velocity_m_s,
        false,
    );
    particles.len() - 1
}

/// Appends a fixed sphere at rest (next id; not integrated, as the soil in
/// `sparge`) and returns its index.
pub fn push_fixed_sphere(
    particles: &mut Particles,
    kind: ParticleKind,
    radius_m: f64,
    density_kg_m3: f64,
    position_m: Vec3,
) -> usize {
    let id = particles.next_id();
    let mass_kg = sphere_mass_kg(radius_m, density_kg_m3);
    particles.push(id, kind, radius_m, mass_kg, position_m, Vec3::ZERO, true);
    particles.len() - 1
}

/// The engine's automatic time step with the given safety factor:
/// `safety × critical_time_step_s(particles, scene)`.
pub fn dt_with_safety(particles: &Particles, scene: &Scene, safety: f64) -> f64 {
    safety * critical_time_step_s(particles, scene).expect("some particle moves")
}

/// The safety factor of the default automatic time step (`TimeStepConfig::default()`).
pub fn default_safety() -> f64 {
    match TimeStepConfig::default() {
        TimeStepConfig::Auto { safety } => safety,
        TimeStepConfig::Fixed { .. } => panic!("the default time step is expected to be automatic"),
    }
}

/// The engine's default automatic time step for this scene.
pub fn default_dt(particles: &Particles, scene: &Scene) -> f64 {
    dt_with_safety(particles, scene, default_safety())
}

/// An engine at step 0 with no contact history.
pub fn engine(scene: Scene, particles: Particles, dt_s: f64) -> Engine {
    Engine::new(
        scene,
        State {
            particles,
            step: 0,
            time_s: 0.0,
            dt_s,
        },
        ContactState::default(),
    )
}

/// Runs `f` inside a rayon pool of `threads` threads (tiny scenes run faster on one
/// thread, and the determinism test compares thread counts).
pub fn with_threads<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
        .install(f)
}

/// Steps `n` times, panicking on an instability.
pub fn run_steps(engine: &mut Engine, n: u64) {
    for _ in 0..n {
        engine.step(false).expect("stable step");
    }
}

/// Relative error |measured − expected| / |expected|.
pub fn rel_err(measured: f64, expected: f64) -> f64 {
    (measured - expected).abs() / expected.abs()
}

/// Kinetic energy, translational plus rotational (solid spheres, I = 2/5 m R²), J.
pub fn kinetic_energy_j(p: &Particles) -> f64 {
    (0..p.len())
        .map(|i| {
            let inertia = 0.4 * p.mass_kg[i] * p.radius_m[i].powi(2);
            0.5 * p.mass_kg[i] * p.velocity_m_s[i].norm_sq()
                + 0.5 * inertia * p.angular_velocity_rad_s[i].norm_sq()
        })
        .sum()
}

/// Linear momentum, kg m/s.
pub fn momentum(p: &Particles) -> Vec3 {
    (0..p.len()).fold(Vec3::ZERO, |acc, i| acc + p.velocity_m_s[i] * p.mass_kg[i])
}

/// Angular momentum about the origin, orbital plus spin, kg m²/s.
pub fn angular_momentum(p: &Particles) -> Vec3 {
    (0..p.len()).fold(Vec3::ZERO, |acc, i| {
        let inertia = 0.4 * p.mass_kg[i] * p.radius_m[i].powi(2);
        acc + p.position_m[i].cross(p.velocity_m_s[i]) * p.mass_kg[i] + p.angular_velocity_rad_s[i] * inertia
    })
}

/// What one collision looked like, measured from the engine's steps.
#[derive(Clone, Copy, Debug)]
pub struct Collision {
    /// Time the surface gap crossed zero on the way in, s (interpolated within the step).
    pub start_s: f64,
    /// Time the gap crossed zero on the way out, s (interpolated within the step).
    pub end_s: f64,
    /// Rate of closing of the gap before contact, m/s (positive).
    pub approach_speed_m_s: f64,
    /// Rate of opening of the gap after contact, m/s (positive when they separate).
    pub separation_speed_m_s: f64,
    /// Steps with a positive overlap.
    pub steps_in_contact: u64,
}

impl Collision {
    /// Contact duration, s.
    pub fn duration_s(&self) -> f64 {
        self.end_s - self.start_s
    }
    /// Measured coefficient of restitution.
    pub fn restitution(&self) -> f64 {
        self.separation_speed_m_s / self.approach_speed_m_s
    }
}

/// Steps `engine` through one collision and measures it. `gap` is the surface gap
/// (negative when overlapping) and `opening_rate` its time derivative from the
/// velocities. Between two steps the positions move on a straight line (the engine
/// moves every particle by `v dt` with one velocity per step), so the time the gap
/// crosses zero is interpolated linearly within the step where it changes sign.
/// The approach speed is the one that carried the bodies into contact (read before
/// the first step that ends overlapping), the separation speed the one that carries
/// them out (read after the first step that ends apart again).
pub fn observe_collision(
    engine: &mut Engine,
    gap: impl Fn(&Particles) -> f64,
    opening_rate: impl Fn(&Particles) -> f64,
    max_steps: u64,
) -> Collision {
    let mut previous_gap = gap(&engine.state.particles);
    assert!(previous_gap > 0.0, "the bodies must start apart");
    let mut previous_rate = opening_rate(&engine.state.particles);
    let mut previous_time = engine.state.time_s;
    let mut start: Option<(f64, f64)> = None;
    let mut steps_in_contact = 0;
    for _ in 0..max_steps {
        engine.step(false).expect("stable step");
        let g = gap(&engine.state.particles);
        let t = engine.state.time_s;
        let crossing = || previous_time + (t - previous_time) * previous_gap / (previous_gap - g);
        match start {
            None if g < 0.0 => {
                start = Some((crossing(), -previous_rate));
                steps_in_contact = 1;
            }
            Some((start_s, approach_speed_m_s)) if g >= 0.0 => {
                assert!(approach_speed_m_s > 0.0, "the bodies must meet approaching");
                return Collision {
                    start_s,
                    end_s: crossing(),
                    approach_speed_m_s,
                    separation_speed_m_s: opening_rate(&engine.state.particles),
                    steps_in_contact,
                };
            }
            Some(_) => steps_in_contact += 1,
            None => {}
        }
        previous_gap = g;
        previous_rate = opening_rate(&engine.state.particles);
        previous_time = t;
    }
    panic!("no complete collision within {max_steps} steps (started: {start:?})");
}

/// Two soil spheres about to collide head-on (see [`head_on_pair`]).
pub struct HeadOnPair {
    /// The configuration (no gravity, no water, soil–soil damping β).
    pub config: Config,
    /// Sphere 0 at the origin, sphere 1 on +x, approaching with zero total momentum.
    pub particles: Particles,
    /// The scene without walls.
    pub scene: Scene,
    /// The time step, s.
    pub dt_s: f64,
    /// The two masses, kg.
    pub masses_kg: [f64; 2],
    /// The initial gap, m.
    pub gap_m: f64,
}

/// Two soil spheres of `radii_m` and `densities` on the x axis, closing at
/// `approach_m_s` with zero total momentum, soil–soil normal and shear damping
/// ratio `beta`, the time step `safety` × critical, and the gap closing after
/// `steps_to_contact` steps.
pub fn head_on_pair(
    radii_m: [f64; 2],
    densities: [f64; 2],
    beta: f64,
    approach_m_s: f64,
    safety: f64,
    steps_to_contact: f64,
) -> HeadOnPair {
    let mut config = config(0.0, None);
    let p = contact_mut(&mut config, ContactKind::SoilSoil);
    p.normal_damping_ratio = beta;
    p.shear_damping_ratio = beta;
    let [r1, r2] = radii_m;
    let masses_kg = [sphere_mass_kg(r1, densities[0]), sphere_mass_kg(r2, densities[1])];
    // zero total momentum: v1 m1 = -v2 m2, v1 - v2 = approach
    let v1 = approach_m_s * masses_kg[1] / (masses_kg[0] + masses_kg[1]);
    let v2 = v1 - approach_m_s;
    let mut particles = Particles::default();
    push_sphere(
        &mut particles,
        ParticleKind::Soil,
        r1,
        densities[0],
        Vec3::ZERO,
        Vec3::new(v1, 0.0, 0.0),
    );
    push_sphere(
        &mut particles,
        ParticleKind::Soil,
        r2,
        densities[1],
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(v2, 0.0, 0.0),
    );
    let scene = scene(&config, vec![], &particles);
    let dt_s = dt_with_safety(&particles, &scene, safety);
    let gap_m = approach_m_s * dt_s * steps_to_contact;
    particles.position_m[1].x = r1 + r2 + gap_m;
    HeadOnPair {
        config,
        particles,
        scene,
        dt_s,
        masses_kg,
        gap_m,
    }
}
