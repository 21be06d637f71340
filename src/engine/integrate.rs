//! Body forces and the integration of one step.
//!
//! Centred-difference (leapfrog) update as in PFC: velocities live at half steps.
//! Translation uses the exact solution of linear Stokes drag over the step
//! (`physics::fluid::velocity_after_linear_drag_m_s`), so stiff drag stays stable.
//! Cundall local damping, when enabled, acts on the unbalanced force and moment.

use super::contacts::ContactSums;
use super::neighbour::two_largest;
use super::shares::{Disjoint, Shares};
use super::{ForceBalance, Instability, State};
use crate::math::Vec3;
use crate::particles::ParticleKind;
use crate::physics::fluid::{fully_immersed, gravity_and_buoyancy_n, sphere_inertia_kg_m2, LinearDragStep};
use crate::scene::Scene;

/// Per-step buffers, reused.
#[derive(Debug, Default)]
pub struct Workspace {
    /// Contact force sums.
    pub contact: ContactSums,
    unbalanced_n: Vec<f64>,
    applied_n: Vec<f64>,
    /// Per share, its first particle that went unstable this step.
    first_unstable: Vec<Option<usize>>,
    /// Per share, the two largest squared displacements of its particles from the
    /// neighbour lists' reference positions, m².
    top_displacement_sq: Vec<[f64; 2]>,
}

impl Workspace {
    /// Sizes every buffer for `n` particles (each step writes the entries of the
    /// moving ones before reading them).
    pub fn resize(&mut self, n: usize) {
        self.contact.resize(n);
        self.unbalanced_n.resize(n, 0.0);
        self.applied_n.resize(n, 0.0);
    }
}

/// Cundall local damping: each component of `f` reduced by `α |f_k|` against the
/// velocity's sign.
#[inline]
fn local_damping(f: Vec3, v: Vec3, alpha: f64) -> Vec3 {
    let d = |fk: f64, vk: f64| fk - alpha * fk.abs() * sign(vk);
    Vec3::new(d(f.x, v.x), d(f.y, v.y), d(f.z, v.z))
}

#[inline]
fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// The terms of one particle's update that depend on its mass, radius and depth.
/// Wholly under water they do not depend on the depth, so a run of equal particles
/// (monosize bubbles or grains) computes them once: the same bits as for each alone.
#[derive(Clone, Copy)]
struct BodyTerms {
    mass_kg: f64,
    radius_m: f64,
    /// Gravity plus buoyancy, N.
    body_force_n: Vec3,
    drag_coefficient_n_s_m: f64,
    drag_step: LinearDragStep,
    /// dt / I, the angular velocity gained per unit torque, rad/(s N m).
    spin_gain: f64,
}

impl BodyTerms {
    fn new(mass_kg: f64, radius_m: f64, z_m: f64, scene: &Scene, dt_s: f64) -> Self {
        let water = &scene.water;
        let drag = water
            .drag
            .coefficient_n_s_m(water.viscosity_pa_s, radius_m, z_m, water.surface_z_m);
        BodyTerms {
            mass_kg,
            radius_m,
            body_force_n: gravity_and_buoyancy_n(
                mass_kg,
                radius_m,
                z_m,
                water.surface_z_m,
                water.density_kg_m3,
                scene.gravity_m_s2,
            ),
            drag_coefficient_n_s_m: drag,
            drag_step: LinearDragStep::new(mass_kg, drag, dt_s),
            spin_gain: dt_s / sphere_inertia_kg_m2(mass_kg, radius_m),
        }
    }

    /// The terms of a particle, from `last` when that was an equal particle and
    /// both are wholly under water (by reference: a run of bubbles copies nothing).
    /// A particle partly or wholly out of the water leaves `last` as it was (its
    /// terms go to `fresh`): in a freshly packed sample such particles alternate
    /// with immersed ones along the arrays.
    #[inline]
    fn of<'a>(
        last: &'a mut Option<BodyTerms>,
        fresh: &'a mut Option<BodyTerms>,
        mass_kg: f64,
        radius_m: f64,
        z_m: f64,
        scene: &Scene,
        dt_s: f64,
    ) -> &'a BodyTerms {
        let immersed = fully_immersed(radius_m, z_m, scene.water.surface_z_m);
        let reuse = matches!(last, Some(t) if t.mass_kg == mass_kg && t.radius_m == radius_m);
        if immersed && reuse {
            return last.as_ref().expect("matched above");
        }
        let t = BodyTerms::new(mass_kg, radius_m, z_m, scene, dt_s);
        let slot = if immersed { last } else { fresh };
        slot.insert(t)
    }
}

/// What one step's integration found besides the new state.
pub struct Advanced {
    /// The force balance, when asked for.
    pub balance: Option<ForceBalance>,
    /// The first particle that is not finite or moved more than the allowed
    /// fraction of its radius (see [`instability`]).
    pub unstable: Option<usize>,
    /// The two largest squared displacements of the moving particles from the
    /// `reference` positions given, m² (the next step's neighbour check).
    pub top_displacement_sq: Option<[f64; 2]>,
}

/// Integrates every moving particle over one step, each share its own particles,
/// then checks them, and measures how far they are from `reference` (the neighbour
/// lists' reference positions, one per particle) in the same pass, so that the
/// next step's neighbour check needs no pass of its own.
pub fn advance(
    state: &mut State,
    scene: &Scene,
    work: &mut Workspace,
    measure: bool,
    shares: &Shares,
    reference: &[Vec3],
) -> Advanced {
    let dt = state.dt_s;
    let alpha = scene.local_damping;
    let limit = scene.max_step_displacement_fraction;
    let p = &mut state.particles;
    let (mass, radius, fixed, kind) = (&p.mass_kg, &p.radius_m, &p.fixed, &p.kind);
    // Per particle kind: a kind no contact can turn keeps its spin (zero) untouched.
    let spins = [ParticleKind::Soil, ParticleKind::Bubble].map(|k| scene.contacts.can_spin(k));
    let c = &work.contact;
    work.first_unstable.resize(shares.list().len(), None);
    work.top_displacement_sq.resize(shares.list().len(), [0.0, 0.0]);
    let reference = (reference.len() == p.len()).then_some(reference);
    let (position, velocity, spin) = (
        Disjoint::new(&mut p.position_m),
        Disjoint::new(&mut p.velocity_m_s),
        Disjoint::new(&mut p.angular_velocity_rad_s),
    );
    let (unbalanced, applied) = (
        Disjoint::new(&mut work.unbalanced_n),
        Disjoint::new(&mut work.applied_n),
    );
    let first_unstable = Disjoint::new(&mut work.first_unstable);
    let top_displacement_sq = Disjoint::new(&mut work.top_displacement_sq);
    shares.run(|s, share| {
        let range = share.particles.clone();
        // SAFETY: the shares' particles and indices do not overlap.
        let (x, v, w, unbalanced, applied, first_unstable, top_sq) = unsafe {
            let r = range.clone();
            (
                position.range(r.clone()),
                velocity.range(r.clone()),
                spin.range(r.clone()),
                unbalanced.range(r.clone()),
                applied.range(r),
                &mut first_unstable.range(s..s + 1)[0],
                &mut top_displacement_sq.range(s..s + 1)[0],
            )
        };
        let (mut last, mut fresh) = (None, None);
        for (k, i) in range.clone().enumerate() {
            if fixed[i] {
                (unbalanced[k], applied[k]) = (0.0, 0.0);
                continue;
            }
            let terms = BodyTerms::of(&mut last, &mut fresh, mass[i], radius[i], x[k].z, scene, dt);
            let force = c.force_n[i] + terms.body_force_n;
            if measure {
                let drag = terms.drag_coefficient_n_s_m;
                unbalanced[k] = (force - v[k] * drag).norm();
                applied[k] = c.magnitude_sum_n[i] + terms.body_force_n.norm() + drag * v[k].norm();
            }
            let force = if alpha > 0.0 {
                local_damping(force, v[k], alpha)
            } else {
                force
            };
            v[k] = terms.drag_step.velocity_after(v[k], force);
            if spins[kind[i] as usize] {
                let torque = if alpha > 0.0 {
                    local_damping(c.torque_n_m[i], w[k], alpha)
                } else {
                    c.torque_n_m[i]
                };
                w[k] += torque * terms.spin_gain;
            }
            x[k] += v[k] * dt;
        }
        // Squared norms and no early exit: a plain loop the compiler streams through.
        let good = |k: usize| {
            let i = range.start + k;
            let reach = limit * radius[i];
            x[k].is_finite()
                && (!spins[kind[i] as usize] || w[k].is_finite())
                && v[k].norm_sq() * (dt * dt) <= reach * reach
        };
        *first_unstable = (0..range.len())
            .find(|&k| !(fixed[range.start + k] || good(k)))
            .map(|k| range.start + k);
        if let Some(reference) = reference {
            *top_sq = (0..range.len())
                .filter(|&k| !fixed[range.start + k])
                .fold([0.0, 0.0], |top, k| {
                    two_largest(top, (x[k] - reference[range.start + k]).norm_sq())
                });
        }
    });
    let unstable = work.first_unstable.iter().find_map(|&i| i);
    let top_displacement_sq = reference.map(|_| {
        work.top_displacement_sq
            .iter()
            .fold([0.0, 0.0], |a, b| two_largest(two_largest(a, b[0]), b[1]))
    });
    if !measure {
        return Advanced {
            balance: None,
            unstable,
            top_displacement_sq,
        };
    }
    let start = shares.first_moving();
    let moving = p.moving_count().max(1) as f64;
    // Serial sums: the same bits whatever the thread count.
    let unbalanced: f64 = work.unbalanced_n[start..].iter().sum();
    let applied: f64 = work.applied_n[start..].iter().sum();
    Advanced {
        balance: Some(ForceBalance {
            mean_unbalanced_n: unbalanced / moving,
            mean_applied_n: applied / moving,
        }),
        unstable,
        top_displacement_sq,
    }
}

/// What went wrong with particle `i` (found by [`advance`]) after the step.
pub fn instability(state: &State, scene: &Scene, i: usize) -> Instability {
    let p = &state.particles;
    let dt = state.dt_s;
    let what = if !p.position_m[i].is_finite()
        || !p.velocity_m_s[i].is_finite()
        || !p.angular_velocity_rad_s[i].is_finite()
    {
        "has a non-finite position or velocity".to_string()
    } else {
        let moved = p.velocity_m_s[i].norm() * dt;
        format!(
            "moved {:.3e} m in one step, more than {} of its radius {:.3e} m (speed {:.3e} m/s)",
            moved,
            scene.max_step_displacement_fraction,
            p.radius_m[i],
            p.velocity_m_s[i].norm()
        )
    };
    Instability {
        step: state.step,
        time_s: state.time_s,
        dt_s: dt,
        particle_id: p.id[i],
        kind: p.kind[i].name(),
        what,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    fn bits(t: &BodyTerms) -> Vec<u64> {
        let v = |x: Vec3| [x.x.to_bits(), x.y.to_bits(), x.z.to_bits()];
        let mut out = vec![t.mass_kg.to_bits(), t.radius_m.to_bits(), t.spin_gain.to_bits()];
        out.extend(v(t.body_force_n));
        out.push(t.drag_coefficient_n_s_m.to_bits());
        out.extend(v(t
            .drag_step
            .velocity_after(Vec3::new(1.0, 2.0, 3.0), Vec3::new(0.5, 0.0, -1.0))));
        out
    }

    /// Equal bubbles below, astride and above the surface, in turns: each gets the
    /// terms it would get alone (one astride must not leave its buoyancy to the next
    /// immersed one).
    #[test]
    fn equal_particles_in_and_out_of_the_water_get_their_own_terms() {
        let config = Config::default();
        let scene = Scene::from_config(&config, 0.0, 0.001);
        let (r, m, dt) = (0.001, 1e-8, 1e-6);
        let surface = scene.water.surface_z_m;
        let heights = [
            surface - 0.1,
            surface,
            surface - 0.2,
            surface + 0.1,
            surface - 0.3,
            surface - 0.05,
        ];
        let (mut last, mut fresh) = (None, None);
        let mut buoyant = 0;
        for z in heights {
            let memo = bits(BodyTerms::of(&mut last, &mut fresh, m, r, z, &scene, dt));
            let alone = BodyTerms::new(m, r, z, &scene, dt);
            buoyant += (alone.body_force_n.z > 0.0) as usize;
            assert_eq!(memo, bits(&alone), "at z = {z}");
        }
        assert!((1..heights.len()).contains(&buoyant), "some rise, some fall");
    }
}
