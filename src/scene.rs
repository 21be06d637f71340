//! The typed, validated description of what a run simulates: walls, water,
//! gravity and the contact table. Built once from a `Config`; immutable during a run.
//!
//! Owns `Scene`, `Wall`, `ContactKind` and the mapping from a pair of bodies to its
//! contact parameters. To add a contact kind: a variant in `ContactKind`, an entry
//! in the configuration table, and its arm in `ContactKind::between`.

use crate::config::{Config, ContactParams};
use crate::math::Vec3;
use crate::particles::ParticleKind;
use crate::physics::contact_law::ContactMaterial;
use serde::{Deserialize, Serialize};

/// A plane wall: bodies on the side its normal points to are inside.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Wall {
    /// Name used in messages and checkpoints (`floor`, `x_min`, …).
    pub name: String,
    /// A point on the plane, m.
    pub point_m: Vec3,
    /// Unit normal pointing into the domain.
    pub normal: Vec3,
}

impl Wall {
    /// A wall through `point_m` with inward normal `normal` (normalised here).
    pub fn new(name: &str, point_m: Vec3, normal: Vec3) -> Self {
        Wall { name: name.to_string(), point_m, normal: normal / normal.norm() }
    }
    /// Signed distance of a point from the plane, positive inside, m.
    #[inline]
    pub fn signed_distance_m(&self, p: Vec3) -> f64 {
        (p - self.point_m).dot(self.normal)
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

/// Contact parameters indexed by [`ContactKind`].
#[derive(Clone, Debug, PartialEq)]
pub struct ContactTable(pub [ContactMaterial; 5]);

impl ContactTable {
    /// Parameters of a kind.
    #[inline]
    pub fn get(&self, kind: ContactKind) -> &ContactMaterial {
        &self.0[kind.index()]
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
            contacts: ContactTable([
                material(&c.soil_soil),
                material(&c.soil_wall),
                material(&c.soil_bubble),
                material(&c.bubble_bubble),
                material(&c.bubble_wall),
            ]),
            gravity_m_s2: config.gravity_m_s2,
            water: Water {
                surface_z_m: config.water.surface_z_m.unwrap_or(config.r#box.z_m),
                density_kg_m3: config.water.density_kg_m3,
                viscosity_pa_s: config.water.viscosity_pa_s,
            },
            local_damping,
            skin_m: config.numerics.skin_fraction * smallest_radius_m,
            max_step_displacement_fraction: config.numerics.max_step_displacement_fraction,
        }
    }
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
