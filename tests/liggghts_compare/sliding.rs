//! Scene 2: a sphere sliding on the floor until it rolls
//! (`tests/liggghts/sliding_sphere.in`).

use super::*;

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
