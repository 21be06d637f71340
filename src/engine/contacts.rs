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
    /// Sizes the sums for `n` particles (`ContactSlots::accumulate` overwrites
    /// them; the leading fixed particles' sums are never read).
    pub fn resize(&mut self, n: usize) {
        self.force_n.resize(n, Vec3::ZERO);
        self.torque_n_m.resize(n, Vec3::ZERO);
        self.magnitude_sum_n.resize(n, 0.0);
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
    incidence: Incidence,
}

/// For each particle, where its slots are, in the order a serial sweep over the
/// slots (pairs, then walls) adds them: pairs are sorted by (j, i) and walls by
/// particle, so a particle's pairs as body j and its walls are contiguous runs, and
/// only its pairs as body i (later in the order, by increasing j) need an index.
/// So each particle's sums can be gathered in parallel with the serial sweep's
/// bits. Rebuilt after any change of the slots.
#[derive(Debug, Default)]
struct Incidence {
    /// `pairs[as_j_start[k]..as_j_start[k + 1]]` have j = k.
    as_j_start: Vec<u32>,
    /// `as_i[as_i_start[k]..as_i_start[k + 1]]` index the pairs with i = k.
    as_i_start: Vec<u32>,
    as_i: Vec<u32>,
    /// `walls[wall_start[k]..wall_start[k + 1]]` belong to particle k.
    wall_start: Vec<u32>,
    fill: Vec<u32>,
    current: bool,
}

/// Fewest moving particles for which the parallel gather beats the serial sweep
/// at 2 threads (measured: slower with 2,500 and 7,500, 6 % faster with 11,000).
const GATHER_MIN_PARTICLES: usize = 8192;

/// `start[k]..start[k + 1]` = the items with `owner == k`, from the counts.
fn prefix_from_owners(start: &mut Vec<u32>, n: usize, owners: impl Iterator<Item = u32>) {
    start.clear();
    start.resize(n + 1, 0);
    for k in owners {
        start[k as usize + 1] += 1;
    }
    for k in 0..n {
        start[k + 1] += start[k];
    }
}

impl Incidence {
    fn build<K>(&mut self, n: usize, pairs: &[Slot<[u64; 2]>], walls: &[Slot<K>]) {
        prefix_from_owners(&mut self.as_j_start, n, pairs.iter().map(|s| s.j));
        prefix_from_owners(&mut self.wall_start, n, walls.iter().map(|s| s.i));
        prefix_from_owners(&mut self.as_i_start, n, pairs.iter().map(|s| s.i));
        self.as_i.resize(pairs.len(), 0);
        self.fill.clear();
        self.fill.extend_from_slice(&self.as_i_start[..n]);
        for (index, s) in pairs.iter().enumerate() {
            self.as_i[self.fill[s.i as usize] as usize] = index as u32;
            self.fill[s.i as usize] += 1;
        }
        self.current = true;
    }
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
        self.incidence.current = false;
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
        self.incidence.current = false;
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
        self.incidence.current = false;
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

    /// Sums this step's contact forces into the particles from `first_moving` on
    /// (the leading fixed particles' sums are not needed). Each particle adds its
    /// contacts in slot order, so the bits are those of one serial sweep over the
    /// slots, which is what one thread (or a small scene) does; more threads
    /// gather per particle.
    pub fn accumulate(&mut self, sums: &mut ContactSums, with_magnitudes: bool, first_moving: usize) {
        if rayon::current_num_threads() == 1 || sums.force_n.len() - first_moving < GATHER_MIN_PARTICLES {
            self.scatter(sums, with_magnitudes, first_moving);
        } else {
            self.gather(sums, with_magnitudes, first_moving);
        }
    }

    /// One sweep over the slots, adding each into both bodies.
    fn scatter(&self, sums: &mut ContactSums, with_magnitudes: bool, first_moving: usize) {
        sums.force_n[first_moving..].fill(Vec3::ZERO);
        sums.torque_n_m[first_moving..].fill(Vec3::ZERO);
        sums.magnitude_sum_n[first_moving..].fill(0.0);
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

    /// Per particle, in parallel: its pairs as body j, as body i, then its walls.
    fn gather(&mut self, sums: &mut ContactSums, with_magnitudes: bool, first_moving: usize) {
        let n = sums.force_n.len();
        if !self.incidence.current || self.incidence.as_j_start.len() != n + 1 {
            self.incidence.build(n, &self.pairs, &self.walls);
        }
        let (pairs, walls, at) = (&self.pairs, &self.walls, &self.incidence);
        let run = |start: &[u32], k: usize| start[k] as usize..start[k + 1] as usize;
        (
            sums.force_n[first_moving..].par_iter_mut(),
            sums.torque_n_m[first_moving..].par_iter_mut(),
            sums.magnitude_sum_n[first_moving..].par_iter_mut(),
        )
            .into_par_iter()
            .with_min_len(MIN_CHUNK)
            .enumerate()
            .for_each(|(offset, (force, torque, magnitude))| {
                let k = first_moving + offset;
                let (mut f, mut t, mut m) = (Vec3::ZERO, Vec3::ZERO, 0.0);
                for s in pairs[run(&at.as_j_start, k)].iter().filter(|s| s.touching) {
                    f -= s.force_on_i_n;
                    t += s.torque_on_j_n_m;
                    if with_magnitudes {
                        m += s.force_on_i_n.norm();
                    }
                }
                for s in at.as_i[run(&at.as_i_start, k)].iter().map(|&index| &pairs[index as usize]).filter(|s| s.touching) {
                    f += s.force_on_i_n;
                    t += s.torque_on_i_n_m;
                    if with_magnitudes {
                        m += s.force_on_i_n.norm();
                    }
                }
                for s in walls[run(&at.wall_start, k)].iter().filter(|s| s.touching) {
                    f += s.force_on_i_n;
                    t += s.torque_on_i_n_m;
                    if with_magnitudes {
                        m += s.force_on_i_n.norm();
                    }
                }
                (*force, *torque, *magnitude) = (f, t, m);
            });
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
/// (a new contact starts from zero shear force and moment). A slot that was not
/// touching already holds no history: left unwritten.
#[inline]
fn separate<K>(s: &mut Slot<K>) {
    if s.touching {
        s.touching = false;
        s.history = ContactHistory::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::math::Vec3;
    use crate::particles::ParticleKind;
    use rand::{Rng, SeedableRng};

    #[test]
    fn gathering_per_particle_gives_the_bits_of_one_serial_sweep() {
        // Fixed grains first, then a crowd of moving bubbles touching them, each
        // other and the walls: every role of a particle in a slot occurs.
        let config = Config::default();
        let scene = Scene::from_config(&config, 0.0, 0.001);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut p = Particles::default();
        for id in 0..1500u64 {
            let (kind, r, fixed) = if id < 200 { (ParticleKind::Soil, 0.004, true) } else { (ParticleKind::Bubble, 0.001, false) };
            let u = Vec3::new(rng.random(), rng.random(), rng.random());
            let pos = Vec3::new(-0.02 + 0.04 * u.x, -0.02 + 0.04 * u.y, 0.04 * u.z);
            let v = Vec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5);
            p.push(id, kind, r, 1e-6, pos, v, fixed);
            p.angular_velocity_rad_s[id as usize] = v * 10.0;
        }
        let mut list = NeighbourList::default();
        list.rebuild(&p, &scene.walls, scene.skin_m);
        let mut slots = ContactSlots::default();
        slots.rebuild(&list, &p, &scene);
        slots.compute(&p, &scene, 1e-6);
        assert!(slots.walls.iter().any(|s| s.touching) && slots.pairs.iter().filter(|s| s.touching).count() > 1000);
        let first_moving = p.fixed_prefix_len();
        let (mut serial, mut gathered) = (ContactSums::default(), ContactSums::default());
        serial.resize(p.len());
        gathered.resize(p.len());
        slots.scatter(&mut serial, true, first_moving);
        slots.gather(&mut gathered, true, first_moving);
        let bits = |v: &[Vec3]| v[first_moving..].iter().flat_map(|x| [x.x.to_bits(), x.y.to_bits(), x.z.to_bits()]).collect::<Vec<_>>();
        assert_eq!(bits(&serial.force_n), bits(&gathered.force_n));
        assert_eq!(bits(&serial.torque_n_m), bits(&gathered.torque_n_m));
        let m = |v: &[f64]| v[first_moving..].iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(m(&serial.magnitude_sum_n), m(&gathered.magnitude_sum_n));
    }
}
