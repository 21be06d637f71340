//! Scene 4: a bubble rising under a fixed grain (`tests/liggghts/bubble_grain.in`).

use super::*;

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
