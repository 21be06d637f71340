//! Body forces from gravity and still water (MODEL.md §3), as pure functions.
//!
//! Owns gravity, buoyancy of the immersed cap, the drag models ([`DragModel`],
//! `water.drag` in a configuration, attribute `drag_model` in a checkpoint) and the
//! exact one-step integration of linear drag. The water is at rest and
//! hydrostatic below `z_w`; above it a particle feels neither buoyancy nor drag.
//!
//! Partially immersed spheres: buoyancy uses the exact immersed cap volume, and the
//! drag coefficient is scaled by the immersed volume fraction, so that both go to
//! zero continuously as a sphere leaves the water.

use crate::math::Vec3;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Which drag law the water exerts (`water.drag`). A drag model gives each particle
/// a linear coefficient `c` (`F_drag = −c v`), which the integrator applies exactly
/// over the step ([`LinearDragStep`]) and the time step accounts for. To add one: a
/// variant here and its arms in [`DragModel::name`] and
/// [`DragModel::coefficient_n_s_m`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DragModel {
    /// Stokes drag on the immersed part of each sphere (MODEL.md §3).
    #[default]
    Stokes,
}

impl DragModel {
    /// Every model, in declaration order.
    pub const ALL: [DragModel; 1] = [DragModel::Stokes];

    /// The name in configurations and checkpoints.
    pub fn name(self) -> &'static str {
        match self {
            DragModel::Stokes => "stokes",
        }
    }

    /// Inverse of [`DragModel::name`].
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }

    /// The linear drag coefficient of a sphere of `radius_m` centred at `z_m`
    /// below a surface at `surface_z_m`, N s/m.
    #[inline]
    pub fn coefficient_n_s_m(self, viscosity_pa_s: f64, radius_m: f64, z_m: f64, surface_z_m: f64) -> f64 {
        match self {
            DragModel::Stokes => stokes_drag_coefficient_n_s_m(viscosity_pa_s, radius_m, z_m, surface_z_m),
        }
    }
}

impl std::fmt::Display for DragModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Volume of a sphere, m³.
///
/// ```
/// # use sparge_pipe::physics::fluid::sphere_volume_m3;
/// assert!((sphere_volume_m3(1.0) - 4.18879).abs() < 1e-5);
/// ```
pub fn sphere_volume_m3(radius_m: f64) -> f64 {
    4.0 / 3.0 * PI * radius_m.powi(3)
}

/// Mass moment of inertia of a solid sphere, `2/5 m R²`, kg m².
pub fn sphere_inertia_kg_m2(mass_kg: f64, radius_m: f64) -> f64 {
    0.4 * mass_kg * radius_m * radius_m
}

/// Immersed volume of a sphere whose centre is at height `z_m` below a water
/// surface at `surface_z_m` (MODEL.md §3; exact spherical cap `π h² (3R − h) / 3`).
///
/// ```
/// # use sparge_pipe::physics::fluid::*;
/// let r = 0.01;
/// assert_eq!(immersed_volume_m3(r, 0.5, 1.0), sphere_volume_m3(r));
/// assert_eq!(immersed_volume_m3(r, 1.5, 1.0), 0.0);
/// assert!((immersed_volume_m3(r, 1.0, 1.0) - sphere_volume_m3(r) / 2.0).abs() < 1e-18);
/// ```
pub fn immersed_volume_m3(radius_m: f64, z_m: f64, surface_z_m: f64) -> f64 {
    let depth_of_bottom = bottom_depth_m(radius_m, z_m, surface_z_m);
    if depth_of_bottom <= 0.0 {
        0.0
    } else if depth_of_bottom >= 2.0 * radius_m {
        sphere_volume_m3(radius_m)
    } else {
        let h = depth_of_bottom;
        PI * h * h * (3.0 * radius_m - h) / 3.0
    }
}

/// Whether a sphere is wholly below the water surface: its buoyancy and drag then
/// do not depend on its depth.
#[inline]
pub fn fully_immersed(radius_m: f64, z_m: f64, surface_z_m: f64) -> bool {
    bottom_depth_m(radius_m, z_m, surface_z_m) >= 2.0 * radius_m
}

/// Depth of a sphere's lowest point below the water surface, m (negative above it).
#[inline]
fn bottom_depth_m(radius_m: f64, z_m: f64, surface_z_m: f64) -> f64 {
    surface_z_m - (z_m - radius_m)
}

/// Gravity plus buoyancy on one sphere (MODEL.md §3: `m g` down, `ρ_w V g` up), N.
///
/// ```
/// # use sparge_pipe::physics::fluid::*;
/// // a fully immersed 10 mm grain of density 1650: submerged weight (1650-1000) V g
/// let (r, m) = (0.01, 1650.0 * sphere_volume_m3(0.01));
/// let f = gravity_and_buoyancy_n(m, r, 0.1, 1.0, 1000.0, 9.81);
/// assert!((f.z + 650.0 * sphere_volume_m3(r) * 9.81).abs() < 1e-15);
/// ```
pub fn gravity_and_buoyancy_n(
    mass_kg: f64,
    radius_m: f64,
    z_m: f64,
    surface_z_m: f64,
    water_density_kg_m3: f64,
    gravity_m_s2: f64,
) -> Vec3 {
    let immersed = immersed_volume_m3(radius_m, z_m, surface_z_m);
    Vec3::new(
        0.0,
        0.0,
        (water_density_kg_m3 * immersed - mass_kg) * gravity_m_s2,
    )
}

/// Stokes drag coefficient `6 π η R` (MODEL.md §3, `F_drag = −6 π η R v`) times the
/// immersed volume fraction, N s/m.
pub fn stokes_drag_coefficient_n_s_m(viscosity_pa_s: f64, radius_m: f64, z_m: f64, surface_z_m: f64) -> f64 {
    if viscosity_pa_s == 0.0 {
        return 0.0;
    }
    let fraction = immersed_volume_m3(radius_m, z_m, surface_z_m) / sphere_volume_m3(radius_m);
    6.0 * PI * viscosity_pa_s * radius_m * fraction
}

/// Stokes terminal velocity of a fully immersed sphere, m/s (positive = upward):
/// `v_t = (ρ_w − ρ_p) V g / (6 π η R)`.
pub fn stokes_terminal_velocity_m_s(
    radius_m: f64,
    particle_density_kg_m3: f64,
    water_density_kg_m3: f64,
    viscosity_pa_s: f64,
    gravity_m_s2: f64,
) -> f64 {
    (water_density_kg_m3 - particle_density_kg_m3) * sphere_volume_m3(radius_m) * gravity_m_s2
        / (6.0 * PI * viscosity_pa_s * radius_m)
}

/// Velocity after one step of `m dv/dt = F − c v` with `F` held constant, solved
/// exactly: `v' = v e^{−x} + (F/m) dt φ(x)` with `x = c dt / m`,
/// `φ(x) = (1 − e^{−x}) / x` (φ(0) = 1, so `c = 0` is the plain explicit step).
/// Stable for any `c dt / m`, which keeps η = 1.3 Pa s runnable for bubbles
/// (MODEL.md §3).
///
/// ```
/// # use sparge_pipe::math::Vec3;
/// # use sparge_pipe::physics::fluid::velocity_after_linear_drag_m_s;
/// let v = velocity_after_linear_drag_m_s(Vec3::ZERO, Vec3::new(0.0, 0.0, 1.0), 1.0, 0.0, 0.5);
/// assert_eq!(v.z, 0.5); // no drag: v + a dt
/// let v = velocity_after_linear_drag_m_s(Vec3::ZERO, Vec3::new(0.0, 0.0, 1.0), 1.0, 1e9, 1.0);
/// assert!((v.z - 1e-9).abs() < 1e-20); // drag-dominated: terminal F / c
/// ```
pub fn velocity_after_linear_drag_m_s(
    velocity_m_s: Vec3,
    force_n: Vec3,
    mass_kg: f64,
    drag_coefficient_n_s_m: f64,
    dt_s: f64,
) -> Vec3 {
    LinearDragStep::new(mass_kg, drag_coefficient_n_s_m, dt_s).velocity_after(velocity_m_s, force_n)
}

/// [`velocity_after_linear_drag_m_s`] as its two factors, `v' = v decay + F gain`
/// with `decay = e^{−x}`, `gain = (dt / m) φ(x)`. They depend on the particle only
/// through its mass and drag coefficient, so equal particles can share them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearDragStep {
    decay: f64,
    gain_s_kg: f64,
}

impl LinearDragStep {
    /// The factors for mass `m`, drag coefficient `c` and step `dt`.
    pub fn new(mass_kg: f64, drag_coefficient_n_s_m: f64, dt_s: f64) -> Self {
        let x = drag_coefficient_n_s_m * dt_s / mass_kg;
        if x == 0.0 {
            return LinearDragStep {
                decay: 1.0,
                gain_s_kg: dt_s / mass_kg,
            };
        }
        // Below 1e-4 the series is exact to double precision and far cheaper than exp
        // (soil grains in water have x ~ 1e-7).
        let (decay, phi) = if x < 1e-4 {
            (
                1.0 - x * (1.0 - x * (0.5 - x / 6.0)),
                1.0 - x * (0.5 - x * (1.0 / 6.0 - x / 24.0)),
            )
        } else {
            let decay_minus_one = (-x).exp_m1(); // one transcendental call for both
            (1.0 + decay_minus_one, -decay_minus_one / x)
        };
        LinearDragStep {
            decay,
            gain_s_kg: dt_s / mass_kg * phi,
        }
    }

    /// The velocity after the step from `velocity_m_s` under the constant `force_n`.
    #[inline]
    pub fn velocity_after(&self, velocity_m_s: Vec3, force_n: Vec3) -> Vec3 {
        velocity_m_s * self.decay + force_n * self.gain_s_kg
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_drag_step_matches_exponential_relaxation() {
        // m dv/dt = F - c v from v0: v(t) = F/c + (v0 - F/c) e^{-c t / m}
        let (m, c, f, v0, dt) = (2.0, 3.0, 4.0, 1.0, 0.01);
        let mut v = Vec3::new(0.0, 0.0, v0);
        for _ in 0..100 {
            v = velocity_after_linear_drag_m_s(v, Vec3::new(0.0, 0.0, f), m, c, dt);
        }
        let exact = f / c + (v0 - f / c) * (-c * 1.0 / m).exp();
        assert!((v.z - exact).abs() < 1e-12, "{} vs {}", v.z, exact);
    }

    #[test]
    fn a_one_millimetre_bubble_rises_at_about_1_7_m_s() {
        // MODEL.md §3: with η = 1.3e-3 a 1 mm bubble's Stokes velocity is about 1.7 m/s
        let v = stokes_terminal_velocity_m_s(1e-3, 1.5, 1000.0, 1.3e-3, 9.81);
        assert!((v - 1.675).abs() < 0.01, "{v}");
    }
}
