//! Particle state as structure of arrays: the persistent per-particle data.
//!
//! Owns `Particles` (what a checkpoint stores per particle) and `ParticleKind`.
//! Particles are kept sorted by id (new ones get larger ids, removal keeps order),
//! so that index order and id order agree and every loop is deterministic.
//! Derived quantities (inertia, inverse mass) are computed where used.

use crate::math::Vec3;
use serde::{Deserialize, Serialize};

/// What a particle is made of.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[repr(u8)]
pub enum ParticleKind {
    /// A soil grain.
    Soil = 0,
    /// An air bubble.
    Bubble = 1,
}

impl ParticleKind {
    /// The code stored in checkpoints (`kind` dataset).
    pub fn code(self) -> u8 {
        self as u8
    }
    /// Inverse of [`ParticleKind::code`].
    pub fn from_code(code: u8) -> Option<Self> {
        match code {
            0 => Some(ParticleKind::Soil),
            1 => Some(ParticleKind::Bubble),
            _ => None,
        }
    }
    /// Lower-case name used in messages and files.
    pub fn name(self) -> &'static str {
        match self {
            ParticleKind::Soil => "soil",
            ParticleKind::Bubble => "bubble",
        }
    }
}

/// All particles of a scene, one array per field.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Particles {
    /// Unique id, strictly increasing along the arrays.
    pub id: Vec<u64>,
    /// Soil or bubble.
    pub kind: Vec<ParticleKind>,
    /// Radius, m.
    pub radius_m: Vec<f64>,
    /// Mass, kg.
    pub mass_kg: Vec<f64>,
    /// Centre position, m.
    pub position_m: Vec<Vec3>,
    /// Translational velocity, m/s.
    pub velocity_m_s: Vec<Vec3>,
    /// Angular velocity, rad/s.
    pub angular_velocity_rad_s: Vec<Vec3>,
    /// Fixed particles are not integrated and act as immovable bodies.
    pub fixed: Vec<bool>,
}

impl Particles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.id.len()
    }
    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }
    /// Appends a particle at rest in rotation. Its id must exceed every existing id.
    #[allow(clippy::too_many_arguments, reason = "one argument per stored field")]
    pub fn push(
        &mut self,
        id: u64,
        kind: ParticleKind,
        radius_m: f64,
        mass_kg: f64,
        position_m: Vec3,
        velocity_m_s: Vec3,
        fixed: bool,
    ) {
        debug_assert!(self.id.last().is_none_or(|&last| last < id), "ids must increase");
        self.id.push(id);
        self.kind.push(kind);
        self.radius_m.push(radius_m);
        self.mass_kg.push(mass_kg);
        self.position_m.push(position_m);
        self.velocity_m_s.push(velocity_m_s);
        self.angular_velocity_rad_s.push(Vec3::ZERO);
        self.fixed.push(fixed);
    }
    /// Keeps the particles for which `keep[i]` is true, preserving order.
    pub fn retain_mask(&mut self, keep: &[bool]) {
        assert_eq!(keep.len(), self.len());
        let mut gone = Vec::new();
        positions_gone(keep, 0, |&k| !k, &mut gone);
        self.drop_at(&gone);
    }
    /// Drops the particles at the ascending indices `gone`, preserving the order of
    /// the others.
    pub fn drop_at(&mut self, gone: &[usize]) {
        drop_at(&mut self.id, gone);
        drop_at(&mut self.kind, gone);
        drop_at(&mut self.radius_m, gone);
        drop_at(&mut self.mass_kg, gone);
        drop_at(&mut self.position_m, gone);
        drop_at(&mut self.velocity_m_s, gone);
        drop_at(&mut self.angular_velocity_rad_s, gone);
        drop_at(&mut self.fixed, gone);
    }
    /// The next unused id.
    pub fn next_id(&self) -> u64 {
        self.id.last().map_or(0, |&last| last + 1)
    }
    /// Number of leading fixed particles. Loops over the moving particles start
    /// here: the fixed soil of a sparge run comes first and costs nothing.
    pub fn fixed_prefix_len(&self) -> usize {
        self.fixed.iter().position(|&f| !f).unwrap_or(self.len())
    }
    /// Number of particles that are not fixed.
    pub fn moving_count(&self) -> usize {
        self.fixed.iter().filter(|&&f| !f).count()
    }
    /// Number of particles of a kind.
    pub fn count_of(&self, kind: ParticleKind) -> usize {
        self.kind.iter().filter(|&&k| k == kind).count()
    }
}

/// Drops the entries at the ascending positions `gone` from `v`, keeping the order of
/// the others. Each run between two dropped entries moves down in one copy: venting
/// takes a bubble or two at a time out of arrays of 10^5 particles and 10^6 contacts,
/// where a pass element by element walks everything behind the first.
pub fn drop_at<T: Copy>(v: &mut Vec<T>, gone: &[usize]) {
    let Some(&first) = gone.first() else {
        return;
    };
    debug_assert!(gone.windows(2).all(|w| w[0] < w[1]), "ascending positions");
    let mut write = first;
    for (g, &at) in gone.iter().enumerate() {
        let end = gone.get(g + 1).map_or(v.len(), |&next| next);
        v.copy_within(at + 1..end, write);
        write += end - at - 1;
    }
    v.truncate(write);
}

/// Appends to `gone` the positions `from + k` of the entries `v[k]` that `is_gone`
/// names, ascending.
pub fn positions_gone<T>(v: &[T], from: usize, is_gone: impl Fn(&T) -> bool, gone: &mut Vec<usize>) {
    gone.extend(
        v.iter()
            .enumerate()
            .filter(|(_, e)| is_gone(e))
            .map(|(k, _)| from + k),
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn retain_mask_keeps_order_and_all_fields_aligned() {
        let mut p = Particles::default();
        for i in 0..4 {
            p.push(
                i,
                ParticleKind::Bubble,
                1.0 + i as f64,
                1.0,
                Vec3::new(i as f64, 0.0, 0.0),
                Vec3::ZERO,
                false,
            );
        }
        p.retain_mask(&[true, false, true, false]);
        assert_eq!(p.id, vec![0, 2]);
        assert_eq!(p.radius_m, vec![1.0, 3.0]);
        assert_eq!(p.position_m[1].x, 2.0);
        assert_eq!(p.next_id(), 3);
    }

    /// Dropping by positions leaves what a filter leaves, for gaps at the ends,
    /// side by side and alone.
    #[test]
    fn dropping_at_positions_keeps_what_a_filter_keeps() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for n in [0usize, 1, 2, 5, 40] {
            for _ in 0..50 {
                let share = rng.random_range(0.0..1.0);
                let gone: Vec<usize> = (0..n).filter(|_| rng.random_bool(share)).collect();
                let mut v: Vec<usize> = (0..n).map(|i| 10 * i).collect();
                let filtered: Vec<usize> = (0..n).filter(|i| !gone.contains(i)).map(|i| 10 * i).collect();
                drop_at(&mut v, &gone);
                assert_eq!(v, filtered, "n {n}, gone {gone:?}");
                let mut found = Vec::new();
                positions_gone(&filtered, 3, |&x| x.is_multiple_of(20), &mut found);
                let expected: Vec<usize> = (0..filtered.len())
                    .filter(|&k| filtered[k].is_multiple_of(20))
                    .map(|k| k + 3)
                    .collect();
                assert_eq!(found, expected);
            }
        }
    }
}
