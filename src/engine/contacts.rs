//! Contact slots: one per candidate pair, holding its coefficients, its history and
//! this step's force. The force law itself is in `physics::contact_law`.
//!
//! The slots are parallel arrays, not an array of structs: every step reads each
//! candidate's bodies and touching flag, but the coefficients and history only of
//! the touching ones (in a crowd of bubbles, 40 % of the candidates within a skin
//! of 0.4 R are apart), and the sums read only the bodies, flags and forces. One
//! thread computes and sums in the same sweep, so the forces are never stored and
//! read back.

use crate::math::Vec3;
use crate::neighbour::NeighbourList;
use crate::particles::Particles;
use crate::physics::contact_law::{
    rolling_resistance_linear, ContactCoefficients, ContactHistory, ContactKinematics,
};
use crate::scene::{ContactKind, Scene, Wall};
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

/// What one touching contact does to its bodies this step.
#[derive(Clone, Copy, Debug, Default)]
struct SlotForce {
    force_on_i_n: Vec3,
    torque_on_i_n_m: Vec3,
    /// Unused for a wall.
    torque_on_j_n_m: Vec3,
}

/// Candidate contacts as parallel arrays, entry k of each belonging to slot k.
#[derive(Debug, Default)]
struct SlotTable<K> {
    /// (i, j): for pairs the two particle indices, i < j; for walls (particle, wall).
    body: Vec<(u32, u32)>,
    key: Vec<K>,
    touching: Vec<bool>,
    coefficients: Vec<ContactCoefficients>,
    history: Vec<ContactHistory>,
    /// This step's force where `touching`; sized by the parallel compute only.
    force: Vec<SlotForce>,
}

impl<K: Copy> SlotTable<K> {
    fn len(&self) -> usize {
        self.body.len()
    }

    /// Indices of the touching slots.
    fn touching_slots(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.len()).filter(|&k| self.touching[k])
    }

    fn clear(&mut self) {
        self.body.clear();
        self.key.clear();
        self.touching.clear();
        self.coefficients.clear();
        self.history.clear();
    }

    fn push(&mut self, body: (u32, u32), key: K, touching: bool, coefficients: ContactCoefficients, history: ContactHistory) {
        self.body.push(body);
        self.key.push(key);
        self.touching.push(touching);
        self.coefficients.push(coefficients);
        self.history.push(history);
    }

    /// Keeps the slots whose bodies pass `keep`, in order, and renumbers them.
    fn retain(&mut self, keep: impl Fn((u32, u32)) -> bool, renumber: impl Fn((u32, u32)) -> (u32, u32)) {
        let mut kept = 0;
        for k in 0..self.len() {
            if keep(self.body[k]) {
                self.body[kept] = renumber(self.body[k]);
                self.key[kept] = self.key[k];
                self.touching[kept] = self.touching[k];
                self.coefficients[kept] = self.coefficients[k];
                self.history[kept] = self.history[k];
                kept += 1;
            }
        }
        self.body.truncate(kept);
        self.key.truncate(kept);
        self.touching.truncate(kept);
        self.coefficients.truncate(kept);
        self.history.truncate(kept);
    }

    /// Evaluates `contact` on every slot in parallel, storing the forces.
    fn compute_parallel(&mut self, contact: impl Fn((u32, u32), &ContactCoefficients, &mut ContactHistory, &mut bool) -> Option<SlotForce> + Sync) {
        self.force.resize(self.len(), SlotForce::default());
        (
            self.body.par_chunks(MIN_CHUNK),
            self.coefficients.par_chunks(MIN_CHUNK),
            self.history.par_chunks_mut(MIN_CHUNK),
            self.touching.par_chunks_mut(MIN_CHUNK),
            self.force.par_chunks_mut(MIN_CHUNK),
        )
            .into_par_iter()
            .for_each(|(body, coefficients, history, touching, force)| {
                for k in 0..body.len() {
                    if let Some(f) = contact(body[k], &coefficients[k], &mut history[k], &mut touching[k]) {
                        force[k] = f;
                    }
                }
            });
    }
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
    /// Sizes the sums for `n` particles (`ContactSlots::step` overwrites them;
    /// the leading fixed particles' sums are never read).
    pub fn resize(&mut self, n: usize) {
        self.force_n.resize(n, Vec3::ZERO);
        self.torque_n_m.resize(n, Vec3::ZERO);
        self.magnitude_sum_n.resize(n, 0.0);
    }

    fn zero_from(&mut self, first_moving: usize) {
        self.force_n[first_moving..].fill(Vec3::ZERO);
        self.torque_n_m[first_moving..].fill(Vec3::ZERO);
        self.magnitude_sum_n[first_moving..].fill(0.0);
    }

    /// Adds a pair's force into both bodies (i < j: only i can be fixed, and a
    /// fixed body's sums are not kept).
    #[inline]
    fn add_pair(&mut self, (i, j): (u32, u32), f: &SlotForce, with_magnitudes: bool, first_moving: usize) {
        let (i, j) = (i as usize, j as usize);
        let i_moves = i >= first_moving;
        if i_moves {
            self.force_n[i] += f.force_on_i_n;
            self.torque_n_m[i] += f.torque_on_i_n_m;
        }
        self.force_n[j] -= f.force_on_i_n;
        self.torque_n_m[j] += f.torque_on_j_n_m;
        if with_magnitudes {
            let m = f.force_on_i_n.norm();
            if i_moves {
                self.magnitude_sum_n[i] += m;
            }
            self.magnitude_sum_n[j] += m;
        }
    }

    #[inline]
    fn add_wall(&mut self, i: u32, f: &SlotForce, with_magnitudes: bool) {
        let i = i as usize;
        self.force_n[i] += f.force_on_i_n;
        self.torque_n_m[i] += f.torque_on_i_n_m;
        if with_magnitudes {
            self.magnitude_sum_n[i] += f.force_on_i_n.norm();
        }
    }
}

/// All contact slots of the current neighbour lists.
#[derive(Debug, Default)]
pub struct ContactSlots {
    /// Keyed [id_j, id_i] (larger id first), the order of the neighbour list.
    pairs: SlotTable<[u64; 2]>,
    walls: SlotTable<(u64, u16)>,
    spare_pairs: SlotTable<[u64; 2]>,
    spare_walls: SlotTable<(u64, u16)>,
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
    fn build(&mut self, n: usize, pairs: &[(u32, u32)], walls: &[(u32, u32)]) {
        prefix_from_owners(&mut self.as_j_start, n, pairs.iter().map(|b| b.1));
        prefix_from_owners(&mut self.wall_start, n, walls.iter().map(|b| b.0));
        prefix_from_owners(&mut self.as_i_start, n, pairs.iter().map(|b| b.0));
        self.as_i.resize(pairs.len(), 0);
        self.fill.clear();
        self.fill.extend_from_slice(&self.as_i_start[..n]);
        for (index, &(i, _)) in pairs.iter().enumerate() {
            self.as_i[self.fill[i as usize] as usize] = index as u32;
            self.fill[i as usize] += 1;
        }
        self.current = true;
    }
}

/// Fills `out` with one slot per candidate `bodies` (sorted by key, as `old` is):
/// a candidate already in `old` keeps its history and touching flag, and its
/// coefficients when `reuse_coefficients`; a new one gets `fresh` coefficients and
/// no history. One merge walk.
fn merge_slots<K: Ord + Copy>(
    old: &SlotTable<K>,
    out: &mut SlotTable<K>,
    bodies: impl Iterator<Item = (u32, u32)>,
    reuse_coefficients: bool,
    key: impl Fn((u32, u32)) -> K,
    fresh: impl Fn((u32, u32)) -> ContactCoefficients,
) {
    out.clear();
    let mut o = 0;
    for b in bodies {
        let k = key(b);
        while o < old.len() && old.key[o] < k {
            o += 1;
        }
        if o < old.len() && old.key[o] == k {
            let coefficients = if reuse_coefficients { old.coefficients[o] } else { fresh(b) };
            out.push(b, k, old.touching[o], coefficients, old.history[o]);
        } else {
            out.push(b, k, false, fresh(b), ContactHistory::default());
        }
    }
}

impl ContactSlots {
    /// Slots holding only the given history, to be matched at the first rebuild.
    pub fn from_history(history: ContactState) -> Self {
        let mut slots = ContactSlots::default();
        let mut pairs: Vec<_> = history.pairs.into_iter().map(|([lo, hi], h)| ([hi, lo], h)).collect();
        pairs.sort_unstable_by_key(|&(key, _)| key);
        for (key, h) in pairs {
            slots.pairs.push((0, 0), key, true, ContactCoefficients::default(), h);
        }
        for (key, h) in history.walls {
            slots.walls.push((0, 0), key, true, ContactCoefficients::default(), h);
        }
        slots
    }

    /// Slots for the refreshed neighbour lists: a pair already listed keeps its slot
    /// (history, and coefficients unless only restored history was held).
    pub fn rebuild(&mut self, list: &NeighbourList, particles: &Particles, scene: &Scene) {
        let p = particles;
        let reuse = self.coefficients_current;
        std::mem::swap(&mut self.pairs, &mut self.spare_pairs);
        merge_slots(
            &self.spare_pairs,
            &mut self.pairs,
            list.pairs.iter().copied(),
            reuse,
            |(i, j)| [p.id[j as usize], p.id[i as usize]],
            |(i, j)| pair_coefficients(i, j, p, scene),
        );
        std::mem::swap(&mut self.walls, &mut self.spare_walls);
        merge_slots(
            &self.spare_walls,
            &mut self.walls,
            list.wall_pairs.iter().map(|&(i, w)| (i, w as u32)),
            reuse,
            |(i, w)| (p.id[i as usize], w as u16),
            |(i, _)| wall_coefficients(i, p, scene),
        );
        self.coefficients_current = true;
        self.incidence.current = false;
    }

    /// Slots for the candidates appended to `list` after `pairs_from` / `walls_from`
    /// (a new particle: no history yet).
    pub fn append(&mut self, list: &NeighbourList, pairs_from: usize, walls_from: usize, particles: &Particles, scene: &Scene) {
        let p = particles;
        for &(i, j) in &list.pairs[pairs_from..] {
            let key = [p.id[j as usize], p.id[i as usize]];
            self.pairs.push((i, j), key, false, pair_coefficients(i, j, p, scene), ContactHistory::default());
        }
        for &(i, w) in &list.wall_pairs[walls_from..] {
            let key = (p.id[i as usize], w);
            self.walls.push((i, w as u32), key, false, wall_coefficients(i, p, scene), ContactHistory::default());
        }
        self.incidence.current = false;
    }

    /// Drops the slots of removed particles and renumbers the rest (see
    /// `NeighbourList::remove`); history stays with its slot.
    pub fn remove(&mut self, keep: &[bool], new_index: &[u32]) {
        let (kept, renumbered) = (|i: u32| keep[i as usize], |i: u32| new_index[i as usize]);
        self.pairs.retain(|(i, j)| kept(i) && kept(j), |(i, j)| (renumbered(i), renumbered(j)));
        self.walls.retain(|(i, _)| kept(i), |(i, w)| (renumbered(i), w));
        self.incidence.current = false;
    }

    /// Evaluates the contact law on every slot and sums the forces into the
    /// particles from `first_moving` on (the leading fixed particles' sums are
    /// not needed). Each particle adds its contacts in slot order (pairs, then
    /// walls), so the bits are those of one serial sweep whatever the threads:
    /// one thread sweeps once, computing and adding; more compute in parallel,
    /// then sweep the stored forces, or gather them per particle in parallel when
    /// there are many particles.
    pub fn step(&mut self, particles: &Particles, scene: &Scene, dt_s: f64, sums: &mut ContactSums, with_magnitudes: bool, first_moving: usize) {
        let p = particles;
        let pair = |b, c: &_, h: &mut _, t: &mut _| pair_force(p, b, c, h, t, dt_s);
        let wall = |b, c: &_, h: &mut _, t: &mut _| wall_force(p, &scene.walls, b, c, h, t, dt_s);
        if rayon::current_num_threads() == 1 {
            sums.zero_from(first_moving);
            let t = &mut self.pairs;
            for k in 0..t.len() {
                if let Some(f) = pair(t.body[k], &t.coefficients[k], &mut t.history[k], &mut t.touching[k]) {
                    sums.add_pair(t.body[k], &f, with_magnitudes, first_moving);
                }
            }
            let t = &mut self.walls;
            for k in 0..t.len() {
                if let Some(f) = wall(t.body[k], &t.coefficients[k], &mut t.history[k], &mut t.touching[k]) {
                    sums.add_wall(t.body[k].0, &f, with_magnitudes);
                }
            }
            return;
        }
        self.pairs.compute_parallel(pair);
        self.walls.compute_parallel(wall);
        if sums.force_n.len() - first_moving < GATHER_MIN_PARTICLES {
            self.scatter(sums, with_magnitudes, first_moving);
        } else {
            self.gather(sums, with_magnitudes, first_moving);
        }
    }

    /// One sweep over the stored forces, adding each into both bodies.
    fn scatter(&self, sums: &mut ContactSums, with_magnitudes: bool, first_moving: usize) {
        sums.zero_from(first_moving);
        let t = &self.pairs;
        for k in t.touching_slots() {
            sums.add_pair(t.body[k], &t.force[k], with_magnitudes, first_moving);
        }
        let t = &self.walls;
        for k in t.touching_slots() {
            sums.add_wall(t.body[k].0, &t.force[k], with_magnitudes);
        }
    }

    /// Per particle, in parallel: its stored pair forces as body j, as body i,
    /// then its walls.
    fn gather(&mut self, sums: &mut ContactSums, with_magnitudes: bool, first_moving: usize) {
        let n = sums.force_n.len();
        if !self.incidence.current || self.incidence.as_j_start.len() != n + 1 {
            self.incidence.build(n, &self.pairs.body, &self.walls.body);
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
                for s in run(&at.as_j_start, k).filter(|&s| pairs.touching[s]).map(|s| &pairs.force[s]) {
                    f -= s.force_on_i_n;
                    t += s.torque_on_j_n_m;
                    if with_magnitudes {
                        m += s.force_on_i_n.norm();
                    }
                }
                let as_i = at.as_i[run(&at.as_i_start, k)].iter().map(|&s| s as usize);
                for s in as_i.filter(|&s| pairs.touching[s]).map(|s| &pairs.force[s]) {
                    f += s.force_on_i_n;
                    t += s.torque_on_i_n_m;
                    if with_magnitudes {
                        m += s.force_on_i_n.norm();
                    }
                }
                for s in run(&at.wall_start, k).filter(|&s| walls.touching[s]).map(|s| &walls.force[s]) {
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
        let (pairs, walls) = (&self.pairs, &self.walls);
        ContactState {
            pairs: pairs.touching_slots().map(|k| ([pairs.key[k][1], pairs.key[k][0]], pairs.history[k])).collect(),
            walls: walls.touching_slots().map(|k| (walls.key[k], walls.history[k])).collect(),
        }
    }

    /// Touching particle–particle contacts per particle index.
    pub fn touching_counts(&self, n: usize) -> Vec<u32> {
        let mut counts = vec![0; n];
        let t = &self.pairs;
        for k in t.touching_slots() {
            counts[t.body[k].0 as usize] += 1;
            counts[t.body[k].1 as usize] += 1;
        }
        counts
    }

    /// Candidate and touching particle–particle slots.
    pub fn pair_counts(&self) -> (usize, usize) {
        (self.pairs.len(), self.pairs.touching.iter().filter(|&&t| t).count())
    }
}

/// The rolling-resistance linear law on pair (i, j) this step: `None` when apart
/// (see [`separate`]), else the force on both bodies.
#[inline]
fn pair_force(
    p: &Particles,
    (i, j): (u32, u32),
    coefficients: &ContactCoefficients,
    history: &mut ContactHistory,
    touching: &mut bool,
    dt_s: f64,
) -> Option<SlotForce> {
    let (i, j) = (i as usize, j as usize);
    let d = p.position_m[j] - p.position_m[i];
    let dist = d.norm();
    let overlap = p.radius_m[i] + p.radius_m[j] - dist;
    if overlap <= 0.0 || dist == 0.0 {
        separate(history, touching);
        return None;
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
    let out = rolling_resistance_linear(coefficients, &kin, dt_s, history);
    *touching = true;
    Some(SlotForce {
        force_on_i_n: out.force_on_i_n,
        torque_on_i_n_m: arm_i.cross(out.tangential_force_on_i_n) + out.rolling_moment_on_i_n_m,
        torque_on_j_n_m: arm_j.cross(-out.tangential_force_on_i_n) - out.rolling_moment_on_i_n_m,
    })
}

/// The law on particle i against wall w this step, as [`pair_force`].
#[inline]
fn wall_force(
    p: &Particles,
    walls: &[Wall],
    (i, w): (u32, u32),
    coefficients: &ContactCoefficients,
    history: &mut ContactHistory,
    touching: &mut bool,
    dt_s: f64,
) -> Option<SlotForce> {
    let i = i as usize;
    let wall = &walls[w as usize];
    let (gap, inward) = wall.distance_and_normal(p.position_m[i]);
    let overlap = p.radius_m[i] - gap;
    if overlap <= 0.0 {
        separate(history, touching);
        return None;
    }
    let n = -inward;
    let arm_i = n * (p.radius_m[i] - 0.5 * overlap);
    let v_i = p.velocity_m_s[i] + p.angular_velocity_rad_s[i].cross(arm_i);
    let kin = ContactKinematics {
        normal: n,
        overlap_m: overlap,
        relative_velocity_m_s: -v_i,
        relative_angular_velocity_rad_s: p.angular_velocity_rad_s[i],
    };
    let out = rolling_resistance_linear(coefficients, &kin, dt_s, history);
    *touching = true;
    Some(SlotForce {
        force_on_i_n: out.force_on_i_n,
        torque_on_i_n_m: arm_i.cross(out.tangential_force_on_i_n) + out.rolling_moment_on_i_n_m,
        torque_on_j_n_m: Vec3::ZERO,
    })
}

/// The coefficients of a new pair (i, j), i < j.
fn pair_coefficients(i: u32, j: u32, p: &Particles, scene: &Scene) -> ContactCoefficients {
    let (iu, ju) = (i as usize, j as usize);
    let kind = ContactKind::between(p.kind[iu], Some(p.kind[ju]));
    let mass_if_moving = |k: usize| if p.fixed[k] { None } else { Some(p.mass_kg[k]) };
    // A fixed body acts as infinitely heavy: the contact mass is the moving one's.
    let (mi, mj) = match (mass_if_moving(iu), mass_if_moving(ju)) {
        (Some(mi), mj) => (mi, mj),
        (None, Some(mj)) => (mj, None),
        (None, None) => unreachable!("fixed–fixed pairs are never listed"),
    };
    ContactCoefficients::new(scene.contacts.get(kind), p.radius_m[iu], Some(p.radius_m[ju]), mi, mj)
}

/// The coefficients of a new contact of particle i with a wall.
fn wall_coefficients(i: u32, p: &Particles, scene: &Scene) -> ContactCoefficients {
    let iu = i as usize;
    let kind = ContactKind::between(p.kind[iu], None);
    ContactCoefficients::new(scene.contacts.get(kind), p.radius_m[iu], None, p.mass_kg[iu], None)
}

/// A contact that is not touching this step: no force, and its history is dropped
/// (a new contact starts from zero shear force and moment). A slot that was not
/// touching already holds no history: left unwritten.
#[inline]
fn separate(history: &mut ContactHistory, touching: &mut bool) {
    if *touching {
        *touching = false;
        *history = ContactHistory::default();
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
    fn every_way_of_summing_gives_the_bits_of_one_serial_sweep() {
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
        let first_moving = p.fixed_prefix_len();
        let sums_by = |threads: usize, gather: bool| {
            let mut slots = ContactSlots::default();
            slots.rebuild(&list, &p, &scene);
            let mut sums = ContactSums::default();
            sums.resize(p.len());
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| slots.step(&p, &scene, 1e-6, &mut sums, true, first_moving));
            if gather {
                slots.gather(&mut sums, true, first_moving);
            }
            assert!(slots.walls.touching.iter().any(|&t| t) && slots.pair_counts().1 > 1000);
            let bits = |v: &[Vec3]| v[first_moving..].iter().flat_map(|x| [x.x.to_bits(), x.y.to_bits(), x.z.to_bits()]).collect::<Vec<_>>();
            let m = sums.magnitude_sum_n[first_moving..].iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            (bits(&sums.force_n), bits(&sums.torque_n_m), m)
        };
        let fused = sums_by(1, false);
        assert_eq!(fused, sums_by(2, false), "parallel compute, serial sweep");
        assert_eq!(fused, sums_by(2, true), "parallel compute, gather per particle");
    }
}
