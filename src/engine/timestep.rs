//! The critical time step of a scene.
//!
//! Owns the stability bound of the explicit update (`integrate`): leapfrog for the
//! contact springs (at the contact model's critical stiffness), with linear drag
//! (the drag model's coefficient) integrated exactly over the step. For one
//! spring `k` on a contact mass `m_c` with drag coefficient `c_c` the update
//! `v' = a v + (1 − a) F/c_c`, `x' = x + v' dt`, `F = −k x`, `a = e^{−c_c dt/m_c}` is
//! stable while `k dt / c_c < 2 coth(c_c dt / (2 m_c))` ([`stable_step_limit_s`]): the
//! familiar `dt < 2 sqrt(m_c/k)` when drag is weak, `dt < 2 c_c/k` when it dominates
//! (overdamped bubbles, η = 1.3 Pa s). The critical step is half the limit's
//! larger asymptote, `max(sqrt(m_c/k), c_c/k)` ([`contact_critical_time_step_s`]),
//! which stays below the exact limit everywhere (docs/MODEL.md, "Time step").
//!
//! Also owns the choice of a run's step from `numerics.time_step`
//! ([`choose_time_step_s`]): a safety factor times the critical step, or a fixed step
//! checked against it.

use crate::config::TimeStepConfig;
use crate::particles::{ParticleKind, Particles};
use crate::physics::contact_law::contact_mass_kg;
use crate::scene::{ContactKind, Scene};

/// The critical step of one contact: `max(sqrt(m_c / k), c_c / k)`, s, half the
/// inertial limit `2 sqrt(m_c/k)` or half the overdamped limit `2 c_c/k`, whichever is
/// larger. `c_c` is the contact's drag coefficient (the moving body's Stokes
/// coefficient against a fixed body, `c1 c2 / (c1 + c2)` between two moving ones; 0
/// where drag cannot be relied on).
///
/// ```
/// # use sparge_pipe::engine::contact_critical_time_step_s;
/// // weak drag: the inertial bound sqrt(m/k)
/// assert_eq!(contact_critical_time_step_s(1.0, 0.0, 4.0), 0.5);
/// // strong drag: c/k
/// assert_eq!(contact_critical_time_step_s(1e-9, 2.0, 4.0), 0.5);
/// ```
pub fn contact_critical_time_step_s(contact_mass_kg: f64, drag_n_s_m: f64, stiffness_n_m: f64) -> f64 {
    (contact_mass_kg / stiffness_n_m)
        .sqrt()
        .max(drag_n_s_m / stiffness_n_m)
}

/// The exact stable limit of the update for one spring (module docs): the `dt` at
/// which `k dt / c = 2 coth(c dt / (2 m))`, s; `2 sqrt(m/k)` without drag. Used by
/// tests and the stability benchmark; the engine uses [`contact_critical_time_step_s`].
///
/// ```
/// # use sparge_pipe::engine::stable_step_limit_s;
/// assert!((stable_step_limit_s(1.0, 0.0, 4.0) - 1.0).abs() < 1e-12); // 2 sqrt(m/k)
/// assert!((stable_step_limit_s(1e-12, 2.0, 4.0) - 1.0).abs() < 1e-9); // 2 c/k
/// ```
pub fn stable_step_limit_s(mass_kg: f64, drag_n_s_m: f64, stiffness_n_m: f64) -> f64 {
    let (m, c, k) = (mass_kg, drag_n_s_m, stiffness_n_m);
    if c == 0.0 {
        return 2.0 * (m / k).sqrt();
    }
    // g(dt) = k dt / c − 2 coth(c dt / 2m) rises from −∞ through one root, which lies
    // between the larger asymptote and the sum of both.
    let g = |dt: f64| k * dt / c - 2.0 / (c * dt / (2.0 * m)).tanh();
    let (mut lo, mut hi) = (
        (2.0 * (m / k).sqrt()).max(2.0 * c / k),
        2.0 * (m / k).sqrt() + 2.0 * c / k,
    );
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid) < 0.0 {
            lo = mid
        } else {
            hi = mid
        }
    }
    0.5 * (lo + hi)
}

/// The drag a bubble always feels: bubbles exist only under water (they vent when
/// they reach the surface), so their full Stokes coefficient `6 π η R`. Soil may lie
/// above the water, and a kind that spins has an undamped rotation whose inertial
/// limit the translational drag does not lift, so both count no drag here.
fn reliable_drag_n_s_m(kind: ParticleKind, radius_m: f64, scene: &Scene) -> f64 {
    if kind != ParticleKind::Bubble || scene.contacts.can_spin(kind) {
        return 0.0;
    }
    scene
        .water
        .drag
        .coefficient_n_s_m(scene.water.viscosity_pa_s, radius_m, 0.0, f64::INFINITY)
}

/// `min` over the contacts a scene can form of [`contact_critical_time_step_s`]: each
/// moving particle against a wall and against the lightest partner of each kind
/// present, at the partner radius that maximises k_n. A fixed time step must stay
/// below this; the automatic one is a safety factor times this. Returns `None` when no
/// particle moves.
pub fn critical_time_step_s(particles: &Particles, scene: &Scene) -> Option<f64> {
    // Per kind: (lightest mass, smallest radius, largest radius), over all particles.
    let mut extremes: [Option<(f64, f64, f64, bool)>; 2] = [None, None];
    for i in 0..particles.len() {
        let e = &mut extremes[particles.kind[i] as usize];
        let (m, r, fixed) = (particles.mass_kg[i], particles.radius_m[i], particles.fixed[i]);
        *e = Some(match *e {
            None => (m, r, r, fixed),
            Some((m0, r0, r1, f0)) => (m0.min(m), r0.min(r), r1.max(r), f0 && fixed),
        });
    }
    let model = scene.contacts.model;
    let mut best: Option<f64> = None;
    let mut consider = |t: f64| best = Some(best.map_or(t, |b: f64| b.min(t)));
    for i in 0..particles.len() {
        if particles.fixed[i] {
            continue;
        }
        let (kind, m, r) = (particles.kind[i], particles.mass_kg[i], particles.radius_m[i]);
        let drag = reliable_drag_n_s_m(kind, r, scene);
        let wall = scene.contacts.get(ContactKind::between(kind, None));
        let k_wall = model.critical_stiffness_n_m(wall, r, None);
        consider(contact_critical_time_step_s(m, drag, k_wall));
        for (k, e) in extremes.iter().enumerate() {
            let Some((m_other, r_min, r_max, all_fixed)) = *e else {
                continue;
            };
            let other_kind = if k == 0 {
                ParticleKind::Soil
            } else {
                ParticleKind::Bubble
            };
            let material = scene.contacts.get(ContactKind::between(kind, Some(other_kind)));
            let r_other = r.clamp(r_min, r_max);
            let m_c = contact_mass_kg(m, if all_fixed { None } else { Some(m_other) });
            // Two moving bodies relax relative to each other with c1 c2 / (c1 + c2),
            // the drag analogue of the contact mass.
            let drag_c = if all_fixed {
                drag
            } else {
                let other = reliable_drag_n_s_m(other_kind, r_other, scene);
                if drag + other > 0.0 {
                    drag * other / (drag + other)
                } else {
                    0.0
                }
            };
            let k_n = model.critical_stiffness_n_m(material, r, Some(r_other));
            consider(contact_critical_time_step_s(m_c, drag_c, k_n));
        }
    }
    best
}

/// Why no time step could be chosen for a scene.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TimeStepError {
    /// Every particle is fixed: there is no contact to take the step from.
    #[error("nothing moves: every particle is fixed")]
    NothingMoves,
    /// A fixed step (`numerics.time_step.dt_s`) above the critical step.
    #[error(
        "{dt_s:e} s is above the stable limit of this scene, the critical step \
         max(sqrt(m_c/k_n), c_c/k_n) = {critical_s:.3e} s"
    )]
    AboveCritical {
        /// The step asked for, s.
        dt_s: f64,
        /// The scene's [`critical_time_step_s`], s.
        critical_s: f64,
    },
}

/// The time step `rule` gives for these particles in `scene`: `safety` times the
/// [`critical_time_step_s`], or a fixed step, refused above the critical one unless
/// marked `unchecked`.
pub fn choose_time_step_s(
    rule: &TimeStepConfig,
    particles: &Particles,
    scene: &Scene,
) -> Result<f64, TimeStepError> {
    let critical = critical_time_step_s(particles, scene).ok_or(TimeStepError::NothingMoves)?;
    match *rule {
        TimeStepConfig::Auto { safety } => Ok(safety * critical),
        TimeStepConfig::Fixed {
            dt_s,
            unchecked: false,
        } if dt_s > critical => Err(TimeStepError::AboveCritical {
            dt_s,
            critical_s: critical,
        }),
        TimeStepConfig::Fixed { dt_s, .. } => Ok(dt_s),
    }
}
