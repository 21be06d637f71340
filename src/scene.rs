//! The typed, validated description of what a run simulates: walls, water (with
//! its drag model), gravity and the contact table (with its contact model). Built
//! once from a `Config`; immutable during a run.
//!
//! Owns `Scene`, `Wall`, `ContactKind` and the mapping from a pair of bodies to its
//! contact parameters. To add a contact kind: a variant in `ContactKind`, an entry
//! in the configuration table, and its arm in `ContactKind::between`.

use crate::config::{Config, ContactParams, NozzleConfig, NozzleMode};
use crate::math::{Aabb, Vec3};
use crate::particles::ParticleKind;
use crate::physics::contact_law::{ContactMaterial, ContactModel};
use crate::physics::fluid::DragModel;
use serde::{Deserialize, Serialize};

/// A wall: a fixed body the particles touch with a particle–wall contact.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Wall {
    /// Name used in messages and checkpoints (`floor`, `x_min`, `nozzle`, …).
    pub name: String,
    /// Its geometry.
    pub shape: WallShape,
}

/// The geometry of a wall.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum WallShape {
    /// A plane: bodies on the side its normal points to are inside.
    Plane {
        /// A point on the plane, m.
        point_m: Vec3,
        /// Unit normal pointing into the domain.
        normal: Vec3,
    },
    /// A solid axis-aligned box: bodies outside it are inside (the nozzle cavity
    /// kept free while settling, MODEL.md §5).
    Box(Aabb),
}

impl Wall {
    /// A plane wall through `point_m` with inward normal `normal` (normalised here).
    pub fn new(name: &str, point_m: Vec3, normal: Vec3) -> Self {
        Wall {
            name: name.to_string(),
            shape: WallShape::Plane {
                point_m,
                normal: normal / normal.norm(),
            },
        }
    }

    /// A solid box wall.
    pub fn solid_box(name: &str, b: Aabb) -> Self {
        Wall {
            name: name.to_string(),
            shape: WallShape::Box(b),
        }
    }

    /// Signed distance of a point from the wall, positive inside the domain, m.
    #[inline]
    pub fn signed_distance_m(&self, p: Vec3) -> f64 {
        self.distance_and_normal(p).0
    }

    /// The signed distance of `p` (as [`Wall::signed_distance_m`]) and the unit
    /// normal into the domain at the wall's point nearest to `p`. For a box: from
    /// that point towards `p`; for `p` inside the box, the smallest way out.
    #[inline]
    pub fn distance_and_normal(&self, p: Vec3) -> (f64, Vec3) {
        match self.shape {
            WallShape::Plane { point_m, normal } => ((p - point_m).dot(normal), normal),
            WallShape::Box(b) => {
                let out = p - b.closest_point(p);
                let d = out.norm();
                if d > 0.0 {
                    return (d, out / d);
                }
                let mut best = (f64::INFINITY, Vec3::ZERO);
                for k in 0..3 {
                    let unit = Vec3::from_array(std::array::from_fn(|a| if a == k { 1.0 } else { 0.0 }));
                    for (depth, normal) in [
                        (p.axis(k) - b.min_m.axis(k), unit * -1.0),
                        (b.max_m.axis(k) - p.axis(k), unit),
                    ] {
                        if depth < best.0 {
                            best = (depth, normal);
                        }
                    }
                }
                (-best.0, best.1)
            }
        }
    }
}

/// The kinds of contact, each with its own parameters (MODEL.md §2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ContactKind {
    /// Soil grain against soil grain.
    SoilSoil,
    /// Soil grain against a wall.
    SoilWall,
    /// Soil grain against bubble.
    SoilBubble,
    /// Bubble against bubble.
    BubbleBubble,
    /// Bubble against a wall.
    BubbleWall,
}

impl ContactKind {
    /// Every kind, in table order.
    pub const ALL: [ContactKind; 5] = [
        ContactKind::SoilSoil,
        ContactKind::SoilWall,
        ContactKind::SoilBubble,
        ContactKind::BubbleBubble,
        ContactKind::BubbleWall,
    ];
    /// The kind of contact between two particles, or a particle and a wall (`None`).
    pub fn between(a: ParticleKind, b: Option<ParticleKind>) -> ContactKind {
        use ParticleKind::*;
        match (a, b) {
            (Soil, Some(Soil)) => ContactKind::SoilSoil,
            (Bubble, Some(Bubble)) => ContactKind::BubbleBubble,
            (Soil, Some(Bubble)) | (Bubble, Some(Soil)) => ContactKind::SoilBubble,
            (Soil, None) => ContactKind::SoilWall,
            (Bubble, None) => ContactKind::BubbleWall,
        }
    }
    /// Index into [`ContactTable`].
    pub fn index(self) -> usize {
        self as usize
    }
    /// Configuration key of this kind.
    pub fn key(self) -> &'static str {
        match self {
            ContactKind::SoilSoil => "soil_soil",
            ContactKind::SoilWall => "soil_wall",
            ContactKind::SoilBubble => "soil_bubble",
            ContactKind::BubbleBubble => "bubble_bubble",
            ContactKind::BubbleWall => "bubble_wall",
        }
    }
}

/// The contact model and its parameters indexed by [`ContactKind`].
#[derive(Clone, Debug, PartialEq)]
pub struct ContactTable {
    /// The law every contact follows.
    pub model: ContactModel,
    /// Its parameters, by [`ContactKind::index`].
    pub materials: [ContactMaterial; 5],
}

impl ContactTable {
    /// Parameters of a kind.
    #[inline]
    pub fn get(&self, kind: ContactKind) -> &ContactMaterial {
        &self.materials[kind.index()]
    }

    /// Whether a particle of `kind` can be made to spin: some contact it can form
    /// has friction or rolling resistance. Frictionless bubbles never spin, so their
    /// rotation is not integrated (MODEL.md §5).
    pub fn can_spin(&self, kind: ParticleKind) -> bool {
        [Some(ParticleKind::Soil), Some(ParticleKind::Bubble), None]
            .into_iter()
            .any(|other| {
                !self
                    .model
                    .is_frictionless(self.get(ContactKind::between(kind, other)))
            })
    }
}

fn material(p: &ContactParams) -> ContactMaterial {
    ContactMaterial {
        effective_modulus_pa: p.effective_modulus_pa,
        stiffness_ratio: p.stiffness_ratio,
        friction: p.friction,
        rolling_friction: p.rolling_friction,
        normal_damping_ratio: p.normal_damping_ratio,
        shear_damping_ratio: p.shear_damping_ratio,
    }
}

/// Still water (MODEL.md §3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Water {
    /// Height of the surface above the floor, m.
    pub surface_z_m: f64,
    /// Density, kg/m³.
    pub density_kg_m3: f64,
    /// Dynamic viscosity, Pa s.
    pub viscosity_pa_s: f64,
    /// The drag law.
    pub drag: DragModel,
}

/// Everything about a run that does not change while it runs.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Contact walls (floor and the four sides for the default box).
    pub walls: Vec<Wall>,
    /// Contact parameters by kind.
    pub contacts: ContactTable,
    /// Gravitational acceleration magnitude along −z, m/s².
    pub gravity_m_s2: f64,
    /// The water.
    pub water: Water,
    /// Cundall local damping coefficient (0 = none).
    pub local_damping: f64,
    /// Verlet skin, m.
    pub skin_m: f64,
    /// Largest displacement in one step, as a fraction of the radius, before a run
    /// is stopped as unstable.
    pub max_step_displacement_fraction: f64,
}

impl Scene {
    /// The scene of a configuration, with the given local damping (stage-specific).
    /// `smallest_radius_m` sets the Verlet skin.
    pub fn from_config(config: &Config, local_damping: f64, smallest_radius_m: f64) -> Scene {
        let c = &config.contacts;
        Scene {
            walls: box_walls(config),
            contacts: ContactTable {
                model: c.model,
                materials: [
                    material(&c.soil_soil),
                    material(&c.soil_wall),
                    material(&c.soil_bubble),
                    material(&c.bubble_bubble),
                    material(&c.bubble_wall),
                ],
            },
            gravity_m_s2: config.gravity_m_s2,
            water: Water {
                surface_z_m: config.water.surface_z_m.unwrap_or(config.r#box.z_m),
                density_kg_m3: config.water.density_kg_m3,
                viscosity_pa_s: config.water.viscosity_pa_s,
                drag: config.water.drag,
            },
            local_damping,
            skin_m: config.numerics.skin_fraction * smallest_radius_m,
            max_step_displacement_fraction: config.numerics.max_step_displacement_fraction,
        }
    }
}

/// The nozzle box (MODEL.md §5): bottom on the floor, centred at (x, y).
pub fn nozzle_box(nozzle: &NozzleConfig) -> Aabb {
    let [sx, sy, sz] = nozzle.size_m;
    let [cx, cy] = nozzle.center_xy_m;
    Aabb {
        min_m: Vec3::new(cx - sx / 2.0, cy - sy / 2.0, 0.0),
        max_m: Vec3::new(cx + sx / 2.0, cy + sy / 2.0, sz),
    }
}

/// The nozzle as a solid box wall when `nozzle.mode` is `kept_free`: `pack` keeps
/// grains out of it and `settle` holds the bed off it (MODEL.md §5).
pub fn kept_free_nozzle(nozzle: &NozzleConfig) -> Option<Wall> {
    (nozzle.mode == NozzleMode::KeptFree).then(|| Wall::solid_box("nozzle", nozzle_box(nozzle)))
}

/// The floor and four side walls of the box (MODEL.md §4). The top is open for the
/// soil; for bubbles it is the water surface where they vent.
pub fn box_walls(config: &Config) -> Vec<Wall> {
    let (hx, hy) = (config.r#box.x_m / 2.0, config.r#box.y_m / 2.0);
    vec![
        Wall::new("floor", Vec3::ZERO, Vec3::new(0.0, 0.0, 1.0)),
        Wall::new("x_min", Vec3::new(-hx, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0)),
        Wall::new("x_max", Vec3::new(hx, 0.0, 0.0), Vec3::new(-1.0, 0.0, 0.0)),
        Wall::new("y_min", Vec3::new(0.0, -hy, 0.0), Vec3::new(0.0, 1.0, 0.0)),
        Wall::new("y_max", Vec3::new(0.0, hy, 0.0), Vec3::new(0.0, -1.0, 0.0)),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_kinds_with_a_frictional_or_rolling_contact_can_spin() {
        let mut c = Config::default();
        let table = |c: &Config| Scene::from_config(c, 0.0, 1e-3).contacts;
        assert!(table(&c).can_spin(ParticleKind::Bubble) && table(&c).can_spin(ParticleKind::Soil));
        for p in [
            &mut c.contacts.soil_bubble,
            &mut c.contacts.bubble_bubble,
            &mut c.contacts.bubble_wall,
        ] {
            (p.friction, p.rolling_friction) = (0.0, 0.0);
        }
        assert!(!table(&c).can_spin(ParticleKind::Bubble), "frictionless bubbles");
        assert!(
            table(&c).can_spin(ParticleKind::Soil),
            "soil against soil still has friction"
        );
        c.contacts.bubble_wall.rolling_friction = 0.1;
        assert!(
            table(&c).can_spin(ParticleKind::Bubble),
            "rolling resistance alone turns a bubble"
        );
    }

    #[test]
    fn box_wall_distance_and_normal_on_faces_edges_corners_and_inside() {
        let w = Wall::solid_box(
            "b",
            Aabb {
                min_m: Vec3::new(-1.0, -1.0, 0.0),
                max_m: Vec3::new(1.0, 1.0, 2.0),
            },
        );
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let cases = [
            (Vec3::new(0.2, 0.3, 2.5), 0.5, Vec3::new(0.0, 0.0, 1.0)),
            (Vec3::new(-1.25, 0.0, 1.0), 0.25, Vec3::new(-1.0, 0.0, 0.0)),
            (
                Vec3::new(1.3, 0.5, 2.3),
                0.3 * std::f64::consts::SQRT_2,
                Vec3::new(s, 0.0, s),
            ),
            (
                Vec3::new(2.0, 2.0, 3.0),
                3f64.sqrt(),
                Vec3::new(1.0, 1.0, 1.0) / 3f64.sqrt(),
            ),
            // Inside: the nearest face is the top (0.1 away), the way out is +z.
            (Vec3::new(0.0, 0.5, 1.9), -0.1, Vec3::new(0.0, 0.0, 1.0)),
        ];
        for (p, distance, normal) in cases {
            let (d, n) = w.distance_and_normal(p);
            assert!(
                (d - distance).abs() < 1e-12 && (n - normal).norm() < 1e-12,
                "at {p:?}: {d} {n:?}"
            );
            assert_eq!(w.signed_distance_m(p), d);
        }
    }

    #[test]
    fn plane_wall_keeps_its_normal_and_distance() {
        let w = Wall::new("floor", Vec3::ZERO, Vec3::new(0.0, 0.0, 2.0));
        assert_eq!(
            w.distance_and_normal(Vec3::new(3.0, -1.0, 0.25)),
            (0.25, Vec3::new(0.0, 0.0, 1.0))
        );
    }
}
