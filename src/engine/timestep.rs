//! The critical time step of a scene.

use crate::particles::{ParticleKind, Particles};
use crate::physics::contact_law::{contact_mass_kg, normal_stiffness_n_m};
use crate::scene::{ContactKind, Scene};

/// `min sqrt(m_c / k_n)` over the contacts a scene can form: each moving particle
/// against a wall and against the lightest partner of each kind present, at the
/// partner radius that maximises k_n. A fixed time step must stay below this;
/// the automatic one is a safety factor times this. Returns `None` when no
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
    let mut best: Option<f64> = None;
    let mut consider = |t: f64| best = Some(best.map_or(t, |b: f64| b.min(t)));
    for i in 0..particles.len() {
        if particles.fixed[i] {
            continue;
        }
        let (kind, m, r) = (particles.kind[i], particles.mass_kg[i], particles.radius_m[i]);
        let wall = scene.contacts.get(ContactKind::between(kind, None));
        consider((m / normal_stiffness_n_m(wall.effective_modulus_pa, r, None)).sqrt());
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
            consider((m_c / normal_stiffness_n_m(material.effective_modulus_pa, r, Some(r_other))).sqrt());
        }
    }
    best
}
