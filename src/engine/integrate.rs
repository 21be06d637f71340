//! Body forces and the integration of one step.
//!
//! Centred-difference (leapfrog) update as in PFC: velocities live at half steps.
//! Translation uses the exact solution of linear Stokes drag over the step
//! (`physics::fluid::velocity_after_linear_drag_m_s`), so stiff drag stays stable.
//! Cundall local damping, when enabled, acts on the unbalanced force and moment.

use super::contacts::ContactSums;
use super::{ForceBalance, Instability, State};
use crate::math::Vec3;
use crate::physics::fluid::{
    fully_immersed, gravity_and_buoyancy_n, sphere_inertia_kg_m2, stokes_drag_coefficient_n_s_m,
    LinearDragStep,
};
use crate::scene::Scene;
use rayon::prelude::*;
use super::MIN_CHUNK;

/// Per-step buffers, reused.
#[derive(Debug, Default)]
pub struct Workspace {
    /// Contact force sums.
    pub contact: ContactSums,
    unbalanced_n: Vec<f64>,
    applied_n: Vec<f64>,
}

impl Workspace {
    /// Sizes every buffer for `n` particles and zeroes the entries of the moving
    /// ones (from `first_moving` on).
    pub fn reset(&mut self, n: usize, first_moving: usize) {
        self.contact.resize(n);
        for v in [&mut self.unbalanced_n, &mut self.applied_n] {
            v.resize(n, 0.0);
            v[first_moving..].fill(0.0);
        }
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
        let drag = stokes_drag_coefficient_n_s_m(water.viscosity_pa_s, radius_m, z_m, water.surface_z_m);
        BodyTerms {
            mass_kg,
            radius_m,
            body_force_n: gravity_and_buoyancy_n(mass_kg, radius_m, z_m, water.surface_z_m, water.density_kg_m3, scene.gravity_m_s2),
            drag_coefficient_n_s_m: drag,
            drag_step: LinearDragStep::new(mass_kg, drag, dt_s),
            spin_gain: dt_s / sphere_inertia_kg_m2(mass_kg, radius_m),
        }
    }

    /// The terms of a particle, from `last` when that was an equal particle and
    /// both are wholly under water.
    #[inline]
    fn of(last: &mut Option<BodyTerms>, mass_kg: f64, radius_m: f64, z_m: f64, scene: &Scene, dt_s: f64) -> BodyTerms {
        let immersed = fully_immersed(radius_m, z_m, scene.water.surface_z_m);
        match *last {
            Some(t) if immersed && t.mass_kg == mass_kg && t.radius_m == radius_m => t,
            _ => {
                let t = BodyTerms::new(mass_kg, radius_m, z_m, scene, dt_s);
                *last = immersed.then_some(t);
                t
            }
        }
    }
}

/// Integrates every moving particle over one step (those from `start` on: the
/// particles before it are fixed). Returns the force balance when asked for.
pub fn advance(state: &mut State, scene: &Scene, work: &mut Workspace, measure: bool, start: usize) -> Option<ForceBalance> {
    let dt = state.dt_s;
    let alpha = scene.local_damping;
    let p = &mut state.particles;
    let c = &work.contact;
    (
        p.position_m[start..].par_iter_mut(),
        p.velocity_m_s[start..].par_iter_mut(),
        p.angular_velocity_rad_s[start..].par_iter_mut(),
        work.unbalanced_n[start..].par_iter_mut(),
        work.applied_n[start..].par_iter_mut(),
    )
        .into_par_iter()
        .with_min_len(MIN_CHUNK)
        .enumerate()
        .for_each_init(|| None, |last, (k, (x, v, w, unbalanced, applied))| {
            let i = start + k;
            if p.fixed[i] {
                return;
            }
            let terms = BodyTerms::of(last, p.mass_kg[i], p.radius_m[i], x.z, scene, dt);
            let force = c.force_n[i] + terms.body_force_n;
            if measure {
                let drag = terms.drag_coefficient_n_s_m;
                *unbalanced = (force - *v * drag).norm();
                *applied = c.magnitude_sum_n[i] + terms.body_force_n.norm() + drag * v.norm();
            }
            let (force, torque) = if alpha > 0.0 {
                (local_damping(force, *v, alpha), local_damping(c.torque_n_m[i], *w, alpha))
            } else {
                (force, c.torque_n_m[i])
            };
            *v = terms.drag_step.velocity_after(*v, force);
            *w += torque * terms.spin_gain;
            *x += *v * dt;
        });
    if !measure {
        return None;
    }
    let moving = p.moving_count().max(1) as f64;
    // Serial sums: the same bits whatever the thread count.
    let unbalanced: f64 = work.unbalanced_n[start..].iter().sum();
    let applied: f64 = work.applied_n[start..].iter().sum();
    Some(ForceBalance { mean_unbalanced_n: unbalanced / moving, mean_applied_n: applied / moving })
}

/// Finds the first moving particle whose state is not finite or that moved more
/// than the allowed fraction of its radius in the last step (from `start` on: the
/// particles before it are fixed).
pub fn check_stability(state: &State, scene: &Scene, start: usize) -> Result<(), Instability> {
    let p = &state.particles;
    let dt = state.dt_s;
    let limit = scene.max_step_displacement_fraction;
    // Squared norms and no early exit inside a chunk: a plain loop the compiler
    // streams through (a per-item parallel search costs more than the test).
    let bad = |i: usize| {
        let (x, v, w) = (p.position_m[i], p.velocity_m_s[i], p.angular_velocity_rad_s[i]);
        let reach = limit * p.radius_m[i];
        let good = x.is_finite() && w.is_finite() && v.norm_sq() * (dt * dt) <= reach * reach;
        !(p.fixed[i] || good)
    };
    let chunks = (p.len() - start).div_ceil(MIN_CHUNK);
    let first_bad = (0..chunks).into_par_iter().find_map_first(|c| {
        let lo = start + c * MIN_CHUNK;
        (lo..(lo + MIN_CHUNK).min(p.len())).find(|&i| bad(i))
    });
    let Some(i) = first_bad else {
        return Ok(());
    };
    let what = if !p.position_m[i].is_finite() || !p.velocity_m_s[i].is_finite() || !p.angular_velocity_rad_s[i].is_finite() {
        "has a non-finite position or velocity".to_string()
    } else {
        let moved = p.velocity_m_s[i].norm() * dt;
        format!(
            "moved {:.3e} m in one step, more than {} of its radius {:.3e} m (speed {:.3e} m/s)",
            moved,
            limit,
            p.radius_m[i],
            p.velocity_m_s[i].norm()
        )
    };
    Err(Instability {
        step: state.step,
        time_s: state.time_s,
        dt_s: dt,
        particle_id: p.id[i],
        kind: p.kind[i].name(),
        what,
    })
}
