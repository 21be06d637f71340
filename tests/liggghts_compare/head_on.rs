//! Scene 1: head-on collision of two spheres (`tests/liggghts/pair_collision.in`).

use super::*;

/// The collision seen in a series of (time, gap, opening rate) samples after each
/// step, measured as `support::engine::observe_collision` does.
fn collision_from_series(samples: &[(f64, f64, f64)], before: (f64, f64, f64)) -> Collision {
    let (mut previous_time, mut previous_gap, mut previous_rate) = before;
    assert!(previous_gap > 0.0, "the bodies must start apart");
    let mut start: Option<(f64, f64)> = None;
    let mut steps_in_contact = 0;
    for &(t, g, rate) in samples {
        let crossing = previous_time + (t - previous_time) * previous_gap / (previous_gap - g);
        match start {
            None if g < 0.0 => {
                start = Some((crossing, -previous_rate));
                steps_in_contact = 1;
            }
            Some((start_s, approach_speed_m_s)) if g >= 0.0 => {
                return Collision {
                    start_s,
                    end_s: crossing,
                    approach_speed_m_s,
                    separation_speed_m_s: rate,
                    steps_in_contact,
                }
            }
            Some(_) => steps_in_contact += 1,
            None => {}
        }
        (previous_time, previous_gap, previous_rate) = (t, g, rate);
    }
    panic!("no complete collision in the LIGGGHTS output (started: {start:?})");
}

struct PairCase {
    name: &'static str,
    radii_m: [f64; 2],
    densities: [f64; 2],
    beta: f64,
    /// Assert the analytic values within 1 % (β = 0.1 only, see the module doc).
    check_analytic: bool,
}

const APPROACH_M_S: f64 = 0.1;

/// One head-on collision in both codes, compared and asserted; returns the LIGGGHTS version line.
fn compare_pair(bin: &Path, case: &PairCase) -> String {
    let pair = head_on_pair(
        case.radii_m,
        case.densities,
        case.beta,
        APPROACH_M_S,
        default_safety(),
        10.5,
    );
    let p = &pair.config.contacts.soil_soil;
    let (modulus, kappa, friction) = (p.effective_modulus_pa, p.stiffness_ratio, p.friction);
    let ([r1, r2], [m1, m2], dt, gap) = (case.radii_m, pair.masses_kg, pair.dt_s, pair.gap_m);
    let k_n = PI * r1.min(r2).powi(2) * modulus / (r1 + r2);
    let m_c = m1 * m2 / (m1 + m2);
    let duration = collision_duration_s(k_n, m_c, case.beta);
    let nsteps = ((gap / APPROACH_M_S + 2.0 * duration) / dt).ceil() as u64;

    let mut run = start(
        bin,
        &format!("pair_collision_{}", case.name.replace("β=", "beta")),
        "pair_collision.in",
        &[
            ("r1", num(r1)),
            ("r2", num(r2)),
            ("rho1", num(case.densities[0])),
            ("rho2", num(case.densities[1])),
            ("E", num(modulus)),
            ("kappa", num(kappa)),
            ("beta", num(case.beta)),
            ("mu", num(friction)),
            ("v", num(APPROACH_M_S)),
            ("dt", num(dt)),
            ("gap", num(gap)),
            ("nsteps", nsteps.to_string()),
            ("out", "pair.txt".to_string()),
        ],
    );
    let mut e = engine(pair.scene, pair.particles, dt);
    let ours = with_threads(1, || {
        observe_collision(&mut e, pair_gap, pair_opening_rate, 10 * nsteps)
    });
    let version = run.finish();
    let series: Vec<(f64, f64, f64)> = run
        .rows("pair.txt")
        .iter()
        .map(|r| (r[0] * dt, r[1], r[2]))
        .collect();
    let theirs = collision_from_series(&series, (0.0, gap, -APPROACH_M_S));

    let scene_name = format!("1 head-on {}", case.name);
    let restitution = restitution_coefficient(case.beta);
    let d_e = row(
        &scene_name,
        "restitution e",
        ours.restitution(),
        theirs.restitution(),
        Some(restitution),
    );
    let d_t = row(
        &scene_name,
        "contact duration, s",
        ours.duration_s(),
        theirs.duration_s(),
        Some(duration),
    );
    row(
        &scene_name,
        "steps in contact",
        ours.steps_in_contact as f64,
        theirs.steps_in_contact as f64,
        None,
    );
    assert!(
        d_e < 1e-6,
        "{}: restitution differs from LIGGGHTS by {d_e:.3e}",
        case.name
    );
    assert!(
        d_t < 1e-6,
        "{}: contact duration differs from LIGGGHTS by {d_t:.3e}",
        case.name
    );
    if case.check_analytic {
        for (what, value, expected) in [
            ("restitution", ours.restitution(), restitution),
            ("duration", ours.duration_s(), duration),
        ] {
            assert!(
                rel_err(value, expected) < 0.01,
                "{}: {what} off the analytic value by more than 1 %",
                case.name
            );
        }
    }
    version
}

fn pair_gap(p: &Particles) -> f64 {
    (p.position_m[1] - p.position_m[0]).norm() - p.radius_m[0] - p.radius_m[1]
}

fn pair_opening_rate(p: &Particles) -> f64 {
    let n = p.position_m[1] - p.position_m[0];
    (p.velocity_m_s[1] - p.velocity_m_s[0]).dot(n / n.norm())
}

/// Scene 1: restitution and contact duration of head-on collisions (equal soil
/// spheres at β = 0.1 and 0.3, unequal radii and densities at β = 0.1), at the
/// engine's default time step, against LIGGGHTS and the analytic values.
#[test]
fn head_on_collisions_match_liggghts() {
    let Some(bin) = liggghts_or_skip("head-on collisions") else {
        return;
    };
    let cases = [
        PairCase {
            name: "equal β=0.1",
            radii_m: [8e-4; 2],
            densities: [1650.0; 2],
            beta: 0.1,
            check_analytic: true,
        },
        PairCase {
            name: "equal β=0.3",
            radii_m: [8e-4; 2],
            densities: [1650.0; 2],
            beta: 0.3,
            check_analytic: false,
        },
        PairCase {
            name: "unequal β=0.1",
            radii_m: [8e-4, 1.3e-3],
            densities: [1650.0, 2650.0],
            beta: 0.1,
            check_analytic: true,
        },
    ];
    for (i, case) in cases.iter().enumerate() {
        let version = compare_pair(&bin, case);
        if i == 0 {
            println!("(LIGGGHTS: {version})");
        }
    }
}
