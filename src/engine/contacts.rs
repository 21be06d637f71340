//! Contact slots: one per candidate pair, holding its coefficients, its history and
//! this step's force. The force law itself is in `physics::contact_law`.

use crate::math::Vec3;
use crate::neighbour::NeighbourList;
use crate::particles::Particles;
use crate::physics::contact_law::{
    rolling_resistance_linear, ContactCoefficients, ContactHistory, ContactKinematics,
};
use crate::scene::{ContactKind, Scene};
use rayon::prelude::*;
use super::MIN_CHUNK;

/// Contact history of the touching contacts, keyed by particle ids: the
/// checkpointed part of the contacts. Pairs are sorted by (id_j, id_i), wall
/// contacts by (id, wall).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ContactState {
    /// Particle–particle contacts: ([id_i, id_j] with id_i < id_j, history on i).
    pub pairs: Vec<([u64; 2], ContactHistory)>,
    /// Particle–wall contacts: ((particle id, wall index), history on the particle).
    pub walls: Vec<((u64, u16), ContactHistory)>,
}

/// A candidate contact and its result this step.
#[derive(Clone, Copy, Debug, Default)]
struct Slot<K> {
    /// Index of body i (for pairs the smaller index).
    i: u32,
    /// Index of body j (particle index, or wall index).
    j: u32,
    key: K,
    coefficients: ContactCoefficients,
    history: ContactHistory,
    touching: bool,
    force_on_i_n: Vec3,
    torque_on_i_n_m: Vec3,
    torque_on_j_n_m: Vec3,
}

/// Per-particle sums of contact forces, reused every step.
#[derive(Debug, Default)]
pub struct ContactSums {
    /// Net contact force, N.
    pub force_n: Vec<Vec3>,
    /// Net contact torque, N m.
    pub torque_n_m: Vec<Vec3>,
    /// Sum of contact force magnitudes, N (for the force balance only).
    pub magnitude_sum_n: Vec<f64>,
}

impl ContactSums {
    /// Sizes the sums for `n` particles and zeroes those from `first_moving` on
    /// (the leading fixed particles' sums are never read, nor summed into).
    pub fn reset(&mut self, n: usize, first_moving: usize) {
        for v in [&mut self.force_n, &mut self.torque_n_m] {
            v.resize(n, Vec3::ZERO);
            v[first_moving..].fill(Vec3::ZERO);
        }
        self.magnitude_sum_n.resize(n, 0.0);
        self.magnitude_sum_n[first_moving..].fill(0.0);
    }
}

/// All contact slots of the current neighbour lists.
#[derive(Debug, Default)]
pub struct ContactSlots {
    /// Keyed [id_j, id_i] (larger id first), the order of the neighbour list.
    pairs: Vec<Slot<[u64; 2]>>,
    walls: Vec<Slot<(u64, u16)>>,
    spare_pairs: Vec<Slot<[u64; 2]>>,
    spare_walls: Vec<Slot<(u64, u16)>>,
    /// False while the slots hold only restored history (no coefficients yet).
    coefficients_current: bool,
}

/// Fills `out` with one slot per candidate of `candidates` (sorted by key, as `old`
/// is): a candidate already in `old` keeps its slot (its history, and its
/// coefficients when `reuse_coefficients`), a new one gets `fresh`. One merge walk.
fn merge_slots<K: Ord + Copy, C: Copy>(
    old: &[Slot<K>],
    out: &mut Vec<Slot<K>>,
    candidates: &[C],
    reuse_coefficients: bool,
    key: impl Fn(C) -> K,
    fresh: impl Fn(C) -> Slot<K>,
) {
    out.clear();
    let mut o = 0;
    for &c in candidates {
        let k = key(c);
        while o < old.len() && old[o].key < k {
            o += 1;
        }
        let slot = match old.get(o) {
            Some(prev) if prev.key == k && reuse_coefficients => Slot { i: 0, j: 0, ..*prev },
            Some(prev) if prev.key == k => Slot { history: prev.history, touching: prev.touching, ..fresh(c) },
            _ => fresh(c),
        };
        out.push(slot);
    }
}

impl ContactSlots {
    /// Slots holding only the given history, to be matched at the first rebuild.
    pub fn from_history(history: ContactState) -> Self {
        fn slot<K: Default>((key, history): (K, ContactHistory)) -> Slot<K> {
            Slot { key, history, touching: true, ..Default::default() }
        }
        let mut pairs: Vec<_> = history.pairs.into_iter().map(|([lo, hi], h)| slot(([hi, lo], h))).collect();
        pairs.sort_unstable_by_key(|s| s.key);
        ContactSlots {
            pairs,
            walls: history.walls.into_iter().map(slot).collect(),
            ..Default::default()
        }
    }

    /// Slots for the refreshed neighbour lists: a pair already listed keeps its slot
    /// (history, and coefficients unless only restored history was held).
    pub fn rebuild(&mut self, list: &NeighbourList, particles: &Particles, scene: &Scene) {
        let p = particles;
        let reuse = self.coefficients_current;
        std::mem::swap(&mut self.pairs, &mut self.spare_pairs);
        merge_slots(&self.spare_pairs, &mut self.pairs, &list.pairs, reuse, |(i, j)| [p.id[j as usize], p.id[i as usize]], |(i, j)| {
            pair_slot(i, j, p, scene)
        });
        for (s, &(i, j)) in self.pairs.iter_mut().zip(&list.pairs) {
            (s.i, s.j) = (i, j);
        }
        std::mem::swap(&mut self.walls, &mut self.spare_walls);
        merge_slots(&self.spare_walls, &mut self.walls, &list.wall_pairs, reuse, |(i, w)| (p.id[i as usize], w), |(i, w)| {
            wall_slot(i, w, p, scene)
        });
        for (s, &(i, w)) in self.walls.iter_mut().zip(&list.wall_pairs) {
            (s.i, s.j) = (i, w as u32);
        }
        self.coefficients_current = true;
    }

    /// Slots for the candidates appended to `list` after `pairs_from` / `walls_from`
    /// (a new particle: no history yet).
    pub fn append(&mut self, list: &NeighbourList, pairs_from: usize, walls_from: usize, particles: &Particles, scene: &Scene) {
        let p = particles;
        for &(i, j) in &list.pairs[pairs_from..] {
            self.pairs.push(pair_slot(i, j, p, scene));
        }
        for &(i, w) in &list.wall_pairs[walls_from..] {
            self.walls.push(wall_slot(i, w, p, scene));
        }
    }

    /// Drops the slots of removed particles and renumbers the rest (see
    /// `NeighbourList::remove`); history stays with its slot.
    pub fn remove(&mut self, keep: &[bool], new_index: &[u32]) {
        let kept = |i: u32| keep[i as usize];
        self.pairs.retain(|s| kept(s.i) && kept(s.j));
        for s in &mut self.pairs {
            (s.i, s.j) = (new_index[s.i as usize], new_index[s.j as usize]);
        }
        self.walls.retain(|s| kept(s.i));
        for s in &mut self.walls {
            s.i = new_index[s.i as usize];
        }
    }

    /// Evaluates the contact law on every slot, in parallel.
    pub fn compute(&mut self, particles: &Particles, scene: &Scene, dt_s: f64) {
        let p = particles;
        self.pairs.par_iter_mut().with_min_len(MIN_CHUNK).for_each(|s| {
            let (i, j) = (s.i as usize, s.j as usize);
            let d = p.position_m[j] - p.position_m[i];
            let dist = d.norm();
            let overlap = p.radius_m[i] + p.radius_m[j] - dist;
            if overlap <= 0.0 || dist == 0.0 {
                separate(s);
                return;
            }
            let n = d / dist;
            let arm_i = n * (p.radius_m[i] - 0.5 * overlap);
            let arm_j = n * -(p.radius_m[j] - 0.5 * overlap);
            let v_i = p.velocity_m_s[i] + p.angular_velocity_rad_s[i].cross(arm_i);
            let v_j = p.velocity_m_s[j] + p.angular_velocity_rad_s[j].cross(arm_j);
            let kin = ContactKinematics {
                normal: n,
                overlap_m: overlap,
                relative_velocity_m_s: v_j - v_i,
                relative_angular_velocity_rad_s: p.angular_velocity_rad_s[i] - p.angular_velocity_rad_s[j],
            };
            let out = rolling_resistance_linear(&s.coefficients, &kin, dt_s, &mut s.history);
            s.touching = true;
            s.force_on_i_n = out.force_on_i_n;
            s.torque_on_i_n_m = arm_i.cross(out.tangential_force_on_i_n) + out.rolling_moment_on_i_n_m;
            s.torque_on_j_n_m = arm_j.cross(-out.tangential_force_on_i_n) - out.rolling_moment_on_i_n_m;
        });
        let walls = &scene.walls;
        self.walls.par_iter_mut().with_min_len(MIN_CHUNK).for_each(|s| {
            let i = s.i as usize;
            let wall = &walls[s.j as usize];
            let gap = wall.signed_distance_m(p.position_m[i]);
            let overlap = p.radius_m[i] - gap;
            if overlap <= 0.0 {
                separate(s);
                return;
            }
            let n = -wall.normal;
            let arm_i = n * (p.radius_m[i] - 0.5 * overlap);
            let v_i = p.velocity_m_s[i] + p.angular_velocity_rad_s[i].cross(arm_i);
            let kin = ContactKinematics {
                normal: n,
                overlap_m: overlap,
                relative_velocity_m_s: -v_i,
                relative_angular_velocity_rad_s: p.angular_velocity_rad_s[i],
            };
            let out = rolling_resistance_linear(&s.coefficients, &kin, dt_s, &mut s.history);
            s.touching = true;
            s.force_on_i_n = out.force_on_i_n;
            s.torque_on_i_n_m = arm_i.cross(out.tangential_force_on_i_n) + out.rolling_moment_on_i_n_m;
        });
    }

    /// Sums this step's contact forces into particles, in slot order, skipping the
    /// leading fixed particles (below `first_moving`), which nothing reads.
    pub fn accumulate(&self, sums: &mut ContactSums, with_magnitudes: bool, first_moving: usize) {
        for s in self.pairs.iter().filter(|s| s.touching) {
            let (i, j) = (s.i as usize, s.j as usize);
            // i < j: only i can be in the fixed prefix.
            let i_moves = i >= first_moving;
            if i_moves {
                sums.force_n[i] += s.force_on_i_n;
                sums.torque_n_m[i] += s.torque_on_i_n_m;
            }
            sums.force_n[j] -= s.force_on_i_n;
            sums.torque_n_m[j] += s.torque_on_j_n_m;
            if with_magnitudes {
                let m = s.force_on_i_n.norm();
                if i_moves {
                    sums.magnitude_sum_n[i] += m;
                }
                sums.magnitude_sum_n[j] += m;
            }
        }
        for s in self.walls.iter().filter(|s| s.touching) {
            let i = s.i as usize;
            sums.force_n[i] += s.force_on_i_n;
            sums.torque_n_m[i] += s.torque_on_i_n_m;
            if with_magnitudes {
                sums.magnitude_sum_n[i] += s.force_on_i_n.norm();
            }
        }
    }

    /// History of the touching contacts, by id.
    pub fn export(&self) -> ContactState {
        ContactState {
            pairs: self.pairs.iter().filter(|s| s.touching).map(|s| ([s.key[1], s.key[0]], s.history)).collect(),
            walls: self.walls.iter().filter(|s| s.touching).map(|s| (s.key, s.history)).collect(),
        }
    }

    /// Touching particle–particle contacts per particle index.
    pub fn touching_counts(&self, n: usize) -> Vec<u32> {
        let mut counts = vec![0; n];
        for s in self.pairs.iter().filter(|s| s.touching) {
            counts[s.i as usize] += 1;
            counts[s.j as usize] += 1;
        }
        counts
    }
}

/// A fresh slot for the pair (i, j), i < j.
fn pair_slot(i: u32, j: u32, p: &Particles, scene: &Scene) -> Slot<[u64; 2]> {
    let (iu, ju) = (i as usize, j as usize);
    let kind = ContactKind::between(p.kind[iu], Some(p.kind[ju]));
    let mass_if_moving = |k: usize| if p.fixed[k] { None } else { Some(p.mass_kg[k]) };
    // A fixed body acts as infinitely heavy: the contact mass is the moving one's.
    let (mi, mj) = match (mass_if_moving(iu), mass_if_moving(ju)) {
        (Some(mi), mj) => (mi, mj),
        (None, Some(mj)) => (mj, None),
        (None, None) => unreachable!("fixed–fixed pairs are never listed"),
    };
    Slot {
        i,
        j,
        key: [p.id[ju], p.id[iu]],
        coefficients: ContactCoefficients::new(scene.contacts.get(kind), p.radius_m[iu], Some(p.radius_m[ju]), mi, mj),
        ..Default::default()
    }
}

/// A fresh slot for particle i against wall w.
fn wall_slot(i: u32, w: u16, p: &Particles, scene: &Scene) -> Slot<(u64, u16)> {
    let iu = i as usize;
    let kind = ContactKind::between(p.kind[iu], None);
    Slot {
        i,
        j: w as u32,
        key: (p.id[iu], w),
        coefficients: ContactCoefficients::new(scene.contacts.get(kind), p.radius_m[iu], None, p.mass_kg[iu], None),
        ..Default::default()
    }
}

/// A contact that is not touching this step: no force, and its history is dropped
/// (a new contact starts from zero shear force and moment).
#[inline]
fn separate<K>(s: &mut Slot<K>) {
    s.touching = false;
    s.history = ContactHistory::default();
}
