//! The contact models (MODEL.md §2), as data and pure functions.
//!
//! Owns [`ContactModel`], the enum a configuration (`contacts.model`) and a
//! checkpoint (attribute `contact_model`) name a model by, the [`ContactLaw`]
//! trait each model implements (coefficients, history layout, critical stiffness,
//! frictionless shortcut, force kernel), and today's one model, PFC's
//! rolling-resistance linear law ([`RollingResistanceLinear`]): the stiffness rule
//! (deformability method), the dashpot coefficients and the force/moment update of
//! one contact for one step. The engine supplies plain geometry and kinematics and
//! stores the history this returns; it runs the contact loop once per step for the
//! scene's model type ([`with_contact_law!`]), never asking per contact which one.
//!
//! Sign convention: the normal `n` points from body i to body j; every force and
//! moment returned is the one acting on body i (body j gets the opposite force).
//!
//! To add a contact model: a variant in [`ContactModel`] (its YAML and checkpoint
//! name is the variant in snake_case), a zero-sized type implementing
//! [`ContactLaw`] with its kernel beside [`rolling_resistance_linear`], and its arm
//! in [`with_contact_law!`]; the engine loop is untouched (docs/MODEL.md, "Adding a
//! contact model").

use crate::math::Vec3;
use serde::{Deserialize, Serialize};

/// Runs `$body` with `$law` the [`ContactLaw`] type of the [`ContactModel`]
/// `$model`: the one place a model value becomes a model type (one arm per model).
macro_rules! with_contact_law {
    ($model:expr, $law:ident => $body:expr) => {
        match $model {
            $crate::physics::contact_law::ContactModel::RollingResistanceLinear => {
                #[allow(unused_imports, reason = "a body that calls no trait method")]
                use $crate::physics::contact_law::ContactLaw as _;
                type $law = $crate::physics::contact_law::RollingResistanceLinear;
                $body
            }
        }
    };
}
pub(crate) use with_contact_law;

/// Which contact law a scene uses (`contacts.model`; recorded in every checkpoint
/// as the attribute `contact_model`). A new law is a new variant.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactModel {
    /// PFC's rolling-resistance linear model (MODEL.md §2).
    #[default]
    RollingResistanceLinear,
}

impl ContactModel {
    /// Every model, in declaration order.
    pub const ALL: [ContactModel; 1] = [ContactModel::RollingResistanceLinear];

    /// The name in configurations and checkpoints.
    pub fn name(self) -> &'static str {
        with_contact_law!(self, L => L::NAME)
    }

    /// Inverse of [`ContactModel::name`].
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }

    /// The history one contact carries from step to step (what a checkpoint holds).
    pub fn history(self) -> &'static [HistoryField] {
        with_contact_law!(self, L => L::HISTORY)
    }

    /// The largest normal stiffness a contact of `material` between bodies of these
    /// radii (`radius_j_m = None` for a wall) can reach, N/m: what the time step is
    /// chosen from.
    pub fn critical_stiffness_n_m(
        self,
        material: &ContactMaterial,
        radius_i_m: f64,
        radius_j_m: Option<f64>,
    ) -> f64 {
        with_contact_law!(self, L => L::critical_stiffness_n_m(material, radius_i_m, radius_j_m))
    }

    /// Whether a contact of `material` exerts no torque and keeps no history (the
    /// engine then computes its normal force alone, and does not spin its bodies).
    pub fn is_frictionless(self, material: &ContactMaterial) -> bool {
        with_contact_law!(self, L => L::material_is_frictionless(material))
    }
}

impl std::fmt::Display for ContactModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One vector a contact law keeps per contact between steps, as a checkpoint
/// stores it (`/contacts/pair_{name}` and `/contacts/wall_{name}`, docs/CHECKPOINT.md):
/// the checkpoint's writer and reader take the datasets from the law's
/// [`ContactLaw::HISTORY`], so a law declares its history there once.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HistoryField {
    /// Dataset name after the `pair_` / `wall_` prefix.
    pub name: &'static str,
    /// Its unit.
    pub unit: &'static str,
}

/// A contact model: its coefficients, history layout, critical stiffness,
/// frictionless shortcut and force kernel. Implemented by a zero-sized type per
/// [`ContactModel`] variant; the engine's contact loop is generic over it, so each
/// model's kernel is inlined into its own copy of the loop.
pub trait ContactLaw {
    /// Its name in configurations and checkpoints (the variant in snake_case).
    const NAME: &'static str;
    /// The history it keeps per contact: field k names
    /// `ContactHistory::vectors()[k]` (at most [`ContactHistory::VECTORS`]; the
    /// ones past its length stay zero). The checkpoint stores one dataset per
    /// field, named after it.
    const HISTORY: &'static [HistoryField];

    /// Coefficients of a contact between body i and body j (`None` for a wall;
    /// `mass_j_kg = None` also for a fixed body, which acts as infinitely heavy).
    fn coefficients(
        material: &ContactMaterial,
        radius_i_m: f64,
        radius_j_m: Option<f64>,
        mass_i_kg: f64,
        mass_j_kg: Option<f64>,
    ) -> ContactCoefficients;

    /// The largest normal stiffness such a contact reaches, N/m (for the time step).
    fn critical_stiffness_n_m(material: &ContactMaterial, radius_i_m: f64, radius_j_m: Option<f64>) -> f64;

    /// A material whose contacts exert only a normal force.
    fn material_is_frictionless(material: &ContactMaterial) -> bool;

    /// Contacts with these coefficients exert only a normal force and keep no
    /// history: the engine calls [`ContactLaw::normal_force_on_i_n`] alone.
    fn is_frictionless(coefficients: &ContactCoefficients) -> bool;

    /// The normal force on body i of a frictionless contact, from its normal
    /// stiffness and damping alone (the other coefficients read as zero).
    fn normal_force_on_i_n(
        normal_stiffness_n_m: f64,
        normal_damping_n_s_m: f64,
        normal: Vec3,
        overlap_m: f64,
        normal_speed_m_s: f64,
    ) -> Vec3;

    /// One step of the law for a touching contact, updating its history.
    fn force(
        coefficients: &ContactCoefficients,
        kinematics: &ContactKinematics,
        dt_s: f64,
        history: &mut ContactHistory,
    ) -> ContactOutcome;
}

/// PFC's rolling-resistance linear law (MODEL.md §2): [`rolling_resistance_linear`].
#[derive(Clone, Copy, Debug, Default)]
pub struct RollingResistanceLinear;

impl ContactLaw for RollingResistanceLinear {
    const NAME: &'static str = "rolling_resistance_linear";
    const HISTORY: &'static [HistoryField] = &[
        HistoryField {
            name: "shear_force_n",
            unit: "N",
        },
        HistoryField {
            name: "rolling_moment_n_m",
            unit: "N m",
        },
    ];

    fn coefficients(
        material: &ContactMaterial,
        radius_i_m: f64,
        radius_j_m: Option<f64>,
        mass_i_kg: f64,
        mass_j_kg: Option<f64>,
    ) -> ContactCoefficients {
        ContactCoefficients::new(material, radius_i_m, radius_j_m, mass_i_kg, mass_j_kg)
    }

    fn critical_stiffness_n_m(material: &ContactMaterial, radius_i_m: f64, radius_j_m: Option<f64>) -> f64 {
        normal_stiffness_n_m(material.effective_modulus_pa, radius_i_m, radius_j_m)
    }

    fn material_is_frictionless(material: &ContactMaterial) -> bool {
        material.is_frictionless()
    }

    #[inline(always)]
    fn is_frictionless(coefficients: &ContactCoefficients) -> bool {
        coefficients.is_frictionless()
    }

    #[inline(always)]
    fn normal_force_on_i_n(
        normal_stiffness_n_m: f64,
        normal_damping_n_s_m: f64,
        normal: Vec3,
        overlap_m: f64,
        normal_speed_m_s: f64,
    ) -> Vec3 {
        let c = ContactCoefficients {
            normal_stiffness_n_m,
            normal_damping_n_s_m,
            ..ContactCoefficients::default()
        };
        normal_force_on_i_n(&c, normal, overlap_m, normal_speed_m_s).0
    }

    #[inline(always)]
    fn force(
        coefficients: &ContactCoefficients,
        kinematics: &ContactKinematics,
        dt_s: f64,
        history: &mut ContactHistory,
    ) -> ContactOutcome {
        rolling_resistance_linear(coefficients, kinematics, dt_s, history)
    }
}

/// Coefficients of one contact, fixed while the two bodies keep their radii.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactCoefficients {
    /// Normal stiffness k_n, N/m.
    pub normal_stiffness_n_m: f64,
    /// Shear stiffness k_s, N/m.
    pub shear_stiffness_n_m: f64,
    /// Rolling stiffness k_r = k_s R̄², N m/rad.
    pub rolling_stiffness_n_m_rad: f64,
    /// Normal dashpot coefficient 2 β_n sqrt(m_c k_n), N s/m.
    pub normal_damping_n_s_m: f64,
    /// Shear dashpot coefficient 2 β_s sqrt(m_c k_s), N s/m.
    pub shear_damping_n_s_m: f64,
    /// Coulomb friction coefficient μ.
    pub friction: f64,
    /// Rolling limit per unit normal force, μ_r R̄, m.
    pub rolling_limit_arm_m: f64,
}

/// Material and kind parameters from which [`ContactCoefficients`] are derived.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactMaterial {
    /// Effective modulus E*, Pa.
    pub effective_modulus_pa: f64,
    /// κ = k_n / k_s.
    pub stiffness_ratio: f64,
    /// μ.
    pub friction: f64,
    /// μ_r.
    pub rolling_friction: f64,
    /// β_n.
    pub normal_damping_ratio: f64,
    /// β_s.
    pub shear_damping_ratio: f64,
}

impl ContactMaterial {
    /// μ = 0 and μ_r = 0: a contact of this material exerts no torque (see
    /// [`ContactCoefficients::is_frictionless`]).
    pub fn is_frictionless(&self) -> bool {
        self.friction == 0.0 && self.rolling_friction == 0.0
    }
}

/// Normal stiffness from the effective modulus (MODEL.md §2, deformability method):
/// `k_n = π r² E* / L` with `r = min(R1, R2)`, `L = R1 + R2`. Pass `radius_j_m = None`
/// for a wall (`r = R`, `L = R`).
///
/// ```
/// # use sparge_pipe::physics::contact_law::normal_stiffness_n_m;
/// // two 10 mm grains, E* = 50 MPa: π·1e-4·5e7/0.02 = 785398 N/m
/// let k = normal_stiffness_n_m(5e7, 0.01, Some(0.01));
/// assert!((k - 785_398.16).abs() < 0.01);
/// ```
pub fn normal_stiffness_n_m(effective_modulus_pa: f64, radius_i_m: f64, radius_j_m: Option<f64>) -> f64 {
    let (r, l) = match radius_j_m {
        Some(rj) => (radius_i_m.min(rj), radius_i_m + rj),
        None => (radius_i_m, radius_i_m),
    };
    std::f64::consts::PI * r * r * effective_modulus_pa / l
}

/// Effective radius R̄ of a contact (MODEL.md §2): `1/R̄ = 1/R1 + 1/R2`, `R̄ = R` on a wall.
pub fn effective_radius_m(radius_i_m: f64, radius_j_m: Option<f64>) -> f64 {
    match radius_j_m {
        Some(rj) => radius_i_m * rj / (radius_i_m + rj),
        None => radius_i_m,
    }
}

/// Contact mass `m_c = m1 m2 / (m1 + m2)`, `m_c = m` on a wall or a fixed body
/// (MODEL.md §2, dashpot).
pub fn contact_mass_kg(mass_i_kg: f64, mass_j_kg: Option<f64>) -> f64 {
    match mass_j_kg {
        Some(mj) => mass_i_kg * mj / (mass_i_kg + mj),
        None => mass_i_kg,
    }
}

/// Dashpot coefficient `c = 2 β sqrt(m_c k)` (MODEL.md §2).
pub fn dashpot_coefficient_n_s_m(damping_ratio: f64, contact_mass_kg: f64, stiffness_n_m: f64) -> f64 {
    2.0 * damping_ratio * (contact_mass_kg * stiffness_n_m).sqrt()
}

/// Coefficient of restitution of a linear spring–dashpot collision:
/// `e = exp(-π β / sqrt(1 - β²))` (MODEL.md §2).
///
/// ```
/// # use sparge_pipe::physics::contact_law::restitution_coefficient;
/// assert!((restitution_coefficient(0.1) - 0.72925).abs() < 1e-5);
/// assert_eq!(restitution_coefficient(0.0), 1.0);
/// ```
pub fn restitution_coefficient(damping_ratio: f64) -> f64 {
    (-std::f64::consts::PI * damping_ratio / (1.0 - damping_ratio * damping_ratio).sqrt()).exp()
}

/// Duration of a linear spring–dashpot collision, `π / ω_d` with
/// `ω_d = sqrt(k_n / m_c) sqrt(1 - β²)`.
pub fn collision_duration_s(normal_stiffness_n_m: f64, contact_mass_kg: f64, damping_ratio: f64) -> f64 {
    std::f64::consts::PI
        / ((normal_stiffness_n_m / contact_mass_kg).sqrt() * (1.0 - damping_ratio * damping_ratio).sqrt())
}

impl ContactCoefficients {
    /// Coefficients of a contact between body i and body j (`None` for a wall;
    /// `mass_j_kg = None` also for a fixed body, which acts as infinitely heavy).
    pub fn new(
        material: &ContactMaterial,
        radius_i_m: f64,
        radius_j_m: Option<f64>,
        mass_i_kg: f64,
        mass_j_kg: Option<f64>,
    ) -> Self {
        let k_n = normal_stiffness_n_m(material.effective_modulus_pa, radius_i_m, radius_j_m);
        let k_s = k_n / material.stiffness_ratio;
        let r_bar = effective_radius_m(radius_i_m, radius_j_m);
        let m_c = contact_mass_kg(mass_i_kg, mass_j_kg);
        ContactCoefficients {
            normal_stiffness_n_m: k_n,
            shear_stiffness_n_m: k_s,
            rolling_stiffness_n_m_rad: k_s * r_bar * r_bar,
            normal_damping_n_s_m: dashpot_coefficient_n_s_m(material.normal_damping_ratio, m_c, k_n),
            shear_damping_n_s_m: dashpot_coefficient_n_s_m(material.shear_damping_ratio, m_c, k_s),
            friction: material.friction,
            rolling_limit_arm_m: material.rolling_friction * r_bar,
        }
    }
}

impl ContactCoefficients {
    /// μ = 0 and μ_r = 0: the shear and rolling limits are zero, so only the normal
    /// force acts and a contact exerts no torque (MODEL.md §5, frictionless bubbles).
    /// The engine then computes [`normal_force_on_i_n`] alone.
    pub fn is_frictionless(&self) -> bool {
        self.friction == 0.0 && self.rolling_limit_arm_m == 0.0
    }
}

/// Normal force on body i (MODEL.md §2): the linear spring `k_n δ` on the overlap
/// (compressive) plus the dashpot on the normal relative speed (`v_n > 0` opening),
/// `n (−k_n δ + c_n v_n)`. Returns it with the linear part
/// `k_n δ`, N, on which the Coulomb and rolling limits are set.
///
/// ```
/// # use sparge_pipe::math::Vec3;
/// # use sparge_pipe::physics::contact_law::*;
/// let c = ContactCoefficients { normal_stiffness_n_m: 1000.0, normal_damping_n_s_m: 2.0, ..Default::default() };
/// let (force, linear) = normal_force_on_i_n(&c, Vec3::new(0.0, 0.0, 1.0), 1e-3, -0.25);
/// assert_eq!(linear, 1.0);
/// // 1 N of spring plus 0.5 N of dashpot (closing at 0.25 m/s), pushing i away from j
/// assert_eq!(force, Vec3::new(0.0, 0.0, -1.5));
/// ```
#[inline(always)]
pub fn normal_force_on_i_n(
    coefficients: &ContactCoefficients,
    normal: Vec3,
    overlap_m: f64,
    normal_speed_m_s: f64,
) -> (Vec3, f64) {
    let c = coefficients;
    let linear_normal_n = c.normal_stiffness_n_m * overlap_m;
    (
        normal * (-linear_normal_n + c.normal_damping_n_s_m * normal_speed_m_s),
        linear_normal_n,
    )
}

/// What the engine knows of a contact this step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactKinematics {
    /// Unit normal from body i to body j.
    pub normal: Vec3,
    /// Overlap −g_s > 0, m.
    pub overlap_m: f64,
    /// Velocity of body j's contact point relative to body i's, m/s.
    pub relative_velocity_m_s: Vec3,
    /// Angular velocity of body i minus that of body j, rad/s.
    pub relative_angular_velocity_rad_s: Vec3,
}

/// The state a contact carries from step to step (the part that is checkpointed).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ContactHistory {
    /// Linear shear force on body i, N (in the contact plane).
    pub shear_force_n: Vec3,
    /// Rolling resistance moment on body i, N m (in the contact plane).
    pub rolling_moment_n_m: Vec3,
}

impl ContactHistory {
    /// How many vectors it holds: a law keeps at most this many
    /// ([`ContactLaw::HISTORY`] names the ones it keeps, the first of these).
    pub const VECTORS: usize = 2;

    /// Its vectors in field order, the order of a law's [`ContactLaw::HISTORY`]
    /// (what a checkpoint stores, one dataset per declared field).
    pub fn vectors(&self) -> [Vec3; Self::VECTORS] {
        [self.shear_force_n, self.rolling_moment_n_m]
    }

    /// Inverse of [`ContactHistory::vectors`].
    pub fn from_vectors([shear_force_n, rolling_moment_n_m]: [Vec3; Self::VECTORS]) -> Self {
        ContactHistory {
            shear_force_n,
            rolling_moment_n_m,
        }
    }
}

/// Force and moment on body i from one contact this step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactOutcome {
    /// Total force on body i (linear + dashpot, normal + shear), N.
    pub force_on_i_n: Vec3,
    /// Tangential part of that force, N (makes the torque about each centre).
    pub tangential_force_on_i_n: Vec3,
    /// Rolling resistance moment on body i, N m.
    pub rolling_moment_on_i_n_m: Vec3,
    /// Whether the shear force sits on the Coulomb limit.
    pub sliding: bool,
}

/// One step of the rolling-resistance linear law (MODEL.md §2) for a touching contact.
///
/// Updates `history` in place: rotates the stored shear force and rolling moment into
/// the current contact plane (magnitude kept), adds the increments
/// `ΔF_s = k_s Δδ_s` and `ΔM_r = -k_r Δθ_b`, and applies the Coulomb limit
/// `|F_s| ≤ μ |F_n|` and the rolling limit `|M_r| ≤ μ_r R̄ |F_n|`.
/// The linear normal force is compressive only; the dashpots act on the relative
/// velocity in full (no tension cut), which gives the analytic restitution.
///
/// ```
/// # use sparge_pipe::math::Vec3;
/// # use sparge_pipe::physics::contact_law::*;
/// let c = ContactCoefficients { normal_stiffness_n_m: 1000.0, friction: 0.5, ..Default::default() };
/// let kin = ContactKinematics {
///     normal: Vec3::new(0.0, 0.0, 1.0),
///     overlap_m: 1e-3,
///     relative_velocity_m_s: Vec3::ZERO,
///     relative_angular_velocity_rad_s: Vec3::ZERO,
/// };
/// let mut h = ContactHistory::default();
/// let out = rolling_resistance_linear(&c, &kin, 1e-5, &mut h);
/// // 1 N pushing body i away from body j, along -n
/// assert_eq!(out.force_on_i_n, Vec3::new(0.0, 0.0, -1.0));
/// ```
// Inlined into the engine's contact loop: the outcome then stays in registers
// (6 % of the contact phase with 20,000 bubbles, BENCHMARKS.md).
#[inline(always)]
pub fn rolling_resistance_linear(
    coefficients: &ContactCoefficients,
    kinematics: &ContactKinematics,
    dt_s: f64,
    history: &mut ContactHistory,
) -> ContactOutcome {
    let n = kinematics.normal;
    let c = coefficients;

    let normal_speed_m_s = kinematics.relative_velocity_m_s.dot(n);
    let (normal_force_on_i, linear_normal_n) =
        normal_force_on_i_n(c, n, kinematics.overlap_m, normal_speed_m_s);

    // Shear: rotate the stored force into the current plane, then add the increment.
    let tangential_velocity = kinematics.relative_velocity_m_s.reject_from_unit(n);
    let mut shear = rotate_into_plane(history.shear_force_n, n);
    shear += tangential_velocity * (c.shear_stiffness_n_m * dt_s);
    let shear_limit_n = c.friction * linear_normal_n;
    let shear_magnitude = shear.norm();
    let sliding = shear_magnitude > shear_limit_n;
    if sliding {
        shear = if shear_magnitude > 0.0 {
            shear * (shear_limit_n / shear_magnitude)
        } else {
            Vec3::ZERO
        };
    }
    history.shear_force_n = shear;
    // The shear dashpot acts only while sticking (PFC: no dashpot force when sliding).
    let shear_dashpot = if sliding {
        Vec3::ZERO
    } else {
        tangential_velocity * c.shear_damping_n_s_m
    };
    let tangential_force_on_i = shear + shear_dashpot;

    // Rolling: relative bend rotation increment, projected onto the contact plane.
    let bend_rate = kinematics.relative_angular_velocity_rad_s.reject_from_unit(n);
    let mut rolling = rotate_into_plane(history.rolling_moment_n_m, n);
    rolling -= bend_rate * (c.rolling_stiffness_n_m_rad * dt_s);
    let rolling_limit_n_m = c.rolling_limit_arm_m * linear_normal_n;
    let rolling_magnitude = rolling.norm();
    if rolling_magnitude > rolling_limit_n_m {
        rolling = if rolling_magnitude > 0.0 {
            rolling * (rolling_limit_n_m / rolling_magnitude)
        } else {
            Vec3::ZERO
        };
    }
    history.rolling_moment_n_m = rolling;

    ContactOutcome {
        force_on_i_n: normal_force_on_i + tangential_force_on_i,
        tangential_force_on_i_n: tangential_force_on_i,
        rolling_moment_on_i_n_m: rolling,
        sliding,
    }
}

/// Projects a stored in-plane vector onto the plane normal to `n`, keeping its
/// magnitude, so that it follows the contact plane as the bodies turn.
#[inline]
fn rotate_into_plane(v: Vec3, n: Vec3) -> Vec3 {
    let magnitude_sq = v.norm_sq();
    if magnitude_sq == 0.0 {
        return Vec3::ZERO;
    }
    let projected = v.reject_from_unit(n);
    let projected_sq = projected.norm_sq();
    if projected_sq == 0.0 {
        return Vec3::ZERO;
    }
    projected * (magnitude_sq / projected_sq).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kin(normal: Vec3, overlap_m: f64, v: Vec3, w: Vec3) -> ContactKinematics {
        ContactKinematics {
            normal,
            overlap_m,
            relative_velocity_m_s: v,
            relative_angular_velocity_rad_s: w,
        }
    }

    /// Every model's history fits [`ContactHistory`], under distinct names (one
    /// checkpoint dataset each), and the vectors read back as written.
    #[test]
    fn every_declared_history_fits_the_contact_history() {
        for model in ContactModel::ALL {
            let fields = model.history();
            assert!(
                !fields.is_empty() && fields.len() <= ContactHistory::VECTORS,
                "{model}"
            );
            let mut names: Vec<_> = fields.iter().map(|f| f.name).collect();
            names.sort_unstable();
            names.dedup();
            assert_eq!(names.len(), fields.len(), "{model}: names repeat");
        }
        let h = ContactHistory {
            shear_force_n: Vec3::new(1.0, 2.0, 3.0),
            rolling_moment_n_m: Vec3::new(4.0, 5.0, 6.0),
        };
        assert_eq!(ContactHistory::from_vectors(h.vectors()), h);
    }

    #[test]
    fn shear_force_is_capped_by_coulomb_limit() {
        let c = ContactCoefficients {
            normal_stiffness_n_m: 1000.0,
            shear_stiffness_n_m: 1000.0,
            friction: 0.4,
            ..Default::default()
        };
        let mut h = ContactHistory::default();
        let k = kin(
            Vec3::new(0.0, 0.0, 1.0),
            1e-3,
            Vec3::new(10.0, 0.0, 0.0),
            Vec3::ZERO,
        );
        let out = rolling_resistance_linear(&c, &k, 1e-3, &mut h);
        assert!(out.sliding);
        assert!((h.shear_force_n.norm() - 0.4).abs() < 1e-12);
    }

    #[test]
    fn stored_shear_force_follows_rotated_plane_without_normal_part() {
        let mut h = ContactHistory {
            shear_force_n: Vec3::new(1.0, 0.0, 0.0),
            ..Default::default()
        };
        let c = ContactCoefficients {
            normal_stiffness_n_m: 1e6,
            friction: 10.0,
            ..Default::default()
        };
        let tilted = Vec3::new(0.1, 0.0, 1.0) / (1.01f64).sqrt();
        rolling_resistance_linear(&c, &kin(tilted, 1e-3, Vec3::ZERO, Vec3::ZERO), 1e-5, &mut h);
        assert!(h.shear_force_n.dot(tilted).abs() < 1e-14);
        assert!((h.shear_force_n.norm() - 1.0).abs() < 1e-14);
    }

    #[test]
    fn rolling_moment_is_capped_by_rolling_limit() {
        let c = ContactCoefficients {
            normal_stiffness_n_m: 1000.0,
            rolling_stiffness_n_m_rad: 1.0,
            rolling_limit_arm_m: 0.3 * 0.01,
            friction: 1.0,
            ..Default::default()
        };
        let mut h = ContactHistory::default();
        let k = kin(
            Vec3::new(0.0, 0.0, 1.0),
            1e-3,
            Vec3::ZERO,
            Vec3::new(100.0, 0.0, 0.0),
        );
        rolling_resistance_linear(&c, &k, 1.0, &mut h);
        assert!((h.rolling_moment_n_m.norm() - 0.3 * 0.01 * 1.0).abs() < 1e-15);
        assert!(
            h.rolling_moment_n_m.x < 0.0,
            "the moment opposes the relative rotation"
        );
    }

    /// The engine's frictionless path computes the normal force alone; the full law
    /// with μ = μ_r = 0 gives the same force and neither torque nor history.
    #[test]
    fn frictionless_contacts_exert_only_the_normal_force() {
        let c = ContactCoefficients {
            normal_stiffness_n_m: 52.4,
            shear_stiffness_n_m: 52.4,
            rolling_stiffness_n_m_rad: 1e-5,
            normal_damping_n_s_m: 1e-4,
            shear_damping_n_s_m: 1e-4,
            ..Default::default()
        };
        assert!(c.is_frictionless());
        let n = Vec3::new(0.3, -0.4, 0.866) / Vec3::new(0.3, -0.4, 0.866).norm();
        let v = Vec3::new(0.7, 0.2, -1.1);
        let mut h = ContactHistory::default();
        let out = rolling_resistance_linear(&c, &kin(n, 2e-4, v, Vec3::new(5.0, 1.0, -3.0)), 1e-6, &mut h);
        assert_eq!(out.force_on_i_n, normal_force_on_i_n(&c, n, 2e-4, v.dot(n)).0);
        assert_eq!(out.tangential_force_on_i_n.norm(), 0.0);
        assert_eq!(out.rolling_moment_on_i_n_m.norm(), 0.0);
        assert_eq!(h.shear_force_n.norm() + h.rolling_moment_n_m.norm(), 0.0);
        let rough = ContactCoefficients { friction: 0.4, ..c };
        assert!(!rough.is_frictionless());
    }
}
