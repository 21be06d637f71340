//! Contact slots: one per candidate pair, holding its coefficients and its history.
//! History restored from a checkpoint (or kept across a change of the particles or
//! the scene) waits as pending data, by ids, until the next rebuild makes the
//! slots; it is then attached to them, so every slot is a real contact.
//! The force law itself is in `physics::contact_law`: every function here that
//! computes coefficients or forces is generic over its `ContactLaw`, chosen once per
//! call from the scene's model (`with_contact_law!`), so a contact loop is compiled
//! once per model and never branches on which one.
//!
//! The slots are parallel arrays, not an array of structs: every step reads each
//! candidate's bodies and touching flag, but the coefficients and history only of
//! the touching ones (in a crowd of bubbles, 40 % of the candidates within a skin
//! of 0.4 R are apart). Each share of the step (`engine::shares`) computes its
//! slots and adds every force into its own particles' sums as it goes; a force on
//! a particle of an earlier share is owed to it and added there afterwards. So
//! every particle adds its contacts in slot order (pairs, then walls), the bits of
//! one serial sweep whatever the threads, and no force is stored and read back.

use super::neighbour::NeighbourList;
use super::shares::{Disjoint, Shares};
use crate::math::Vec3;
use crate::particles::Particles;
use crate::physics::contact_law::{
    with_contact_law, ContactCoefficients, ContactHistory, ContactKinematics, ContactLaw,
};
use crate::scene::{ContactKind, Scene, Wall};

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

/// What the step reads of a frictionless contact: its normal spring and dashpot
/// (16 bytes, against the 56 of the whole coefficients; in a crowd of bubbles the
/// coefficients of the touching slots were the step's largest stream of memory).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct NormalTerms {
    /// k_n, N/m.
    stiffness_n_m: f64,
    /// c_n, N s/m.
    damping_n_s_m: f64,
}

impl NormalTerms {
    fn of(c: &ContactCoefficients) -> Self {
        NormalTerms {
            stiffness_n_m: c.normal_stiffness_n_m,
            damping_n_s_m: c.normal_damping_n_s_m,
        }
    }
}

/// The coefficients of a new slot as the slot table keeps them: all of them, their
/// normal terms, and whether the law's frictionless shortcut applies. Made by
/// [`SlotCoefficients::of`], the one place a law decides its shortcut.
#[derive(Clone, Copy, Debug)]
struct SlotCoefficients {
    all: ContactCoefficients,
    normal: NormalTerms,
    /// `ContactLaw::is_frictionless(&all)`.
    frictionless: bool,
}

impl SlotCoefficients {
    /// The coefficients `all` of a contact of the law `L`.
    #[inline]
    fn of<L: ContactLaw>(all: ContactCoefficients) -> Self {
        SlotCoefficients {
            all,
            normal: NormalTerms::of(&all),
            frictionless: L::is_frictionless(&all),
        }
    }
}

/// Candidate contacts as parallel arrays, entry k of each belonging to slot k.
#[derive(Debug, Default)]
struct SlotTable<K> {
    /// (i, j): for pairs the two particle indices, i < j; for walls (particle, wall).
    body: Vec<(u32, u32)>,
    key: Vec<K>,
    touching: Vec<bool>,
    /// `ContactLaw::is_frictionless(&coefficients[k])`.
    frictionless: Vec<bool>,
    /// The normal terms of `coefficients[k]`.
    normal: Vec<NormalTerms>,
    /// Not kept for a frictionless slot after a merge (see `merge_slots_by_body`):
    /// read only when `frictionless[k]` is false.
    coefficients: Vec<ContactCoefficients>,
    /// As `coefficients` (a frictionless contact has no history).
    history: Vec<ContactHistory>,
}

impl<K: Copy> SlotTable<K> {
    fn len(&self) -> usize {
        self.body.len()
    }

    /// Indices of the touching slots.
    fn touching_slots(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.len()).filter(|&k| self.touching[k])
    }

    #[inline]
    fn push(
        &mut self,
        body: (u32, u32),
        key: K,
        touching: bool,
        c: SlotCoefficients,
        history: ContactHistory,
    ) {
        self.body.push(body);
        self.key.push(key);
        self.touching.push(touching);
        self.frictionless.push(c.frictionless);
        self.normal.push(c.normal);
        self.coefficients.push(c.all);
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
                self.frictionless[kept] = self.frictionless[k];
                self.normal[kept] = self.normal[k];
                // A frictionless slot's coefficients and history are never read (as in
                // the merge): moving them would be most of the bytes moved.
                if !self.frictionless[k] {
                    self.coefficients[kept] = self.coefficients[k];
                    self.history[kept] = self.history[k];
                }
                kept += 1;
            }
        }
        self.body.truncate(kept);
        self.key.truncate(kept);
        self.touching.truncate(kept);
        self.frictionless.truncate(kept);
        self.normal.truncate(kept);
        self.coefficients.truncate(kept);
        self.history.truncate(kept);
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

    fn disjoint(&mut self) -> SumsView<'_> {
        SumsView {
            force_n: Disjoint::new(&mut self.force_n),
            torque_n_m: Disjoint::new(&mut self.torque_n_m),
            magnitude_sum_n: Disjoint::new(&mut self.magnitude_sum_n),
        }
    }
}

/// The sums, handed to the shares.
struct SumsView<'a> {
    force_n: Disjoint<'a, Vec3>,
    torque_n_m: Disjoint<'a, Vec3>,
    magnitude_sum_n: Disjoint<'a, f64>,
}

impl SumsView<'_> {
    /// The sums of the particles `range`.
    ///
    /// # Safety
    /// As [`Disjoint::range`]: ranges taken at the same time must not overlap.
    unsafe fn share(&self, range: std::ops::Range<usize>) -> ShareSums<'_> {
        ShareSums {
            first: range.start,
            // SAFETY: passed on to the caller.
            force_n: unsafe { self.force_n.range(range.clone()) },
            torque_n_m: unsafe { self.torque_n_m.range(range.clone()) },
            magnitude_sum_n: unsafe { self.magnitude_sum_n.range(range) },
        }
    }
}

/// The sums of one share's particles (indexed by particle).
struct ShareSums<'s> {
    first: usize,
    force_n: &'s mut [Vec3],
    torque_n_m: &'s mut [Vec3],
    magnitude_sum_n: &'s mut [f64],
}

impl ShareSums<'_> {
    fn zero(&mut self) {
        self.force_n.fill(Vec3::ZERO);
        self.torque_n_m.fill(Vec3::ZERO);
        self.magnitude_sum_n.fill(0.0);
    }

    #[inline]
    fn add(&mut self, particle: usize, force_n: Vec3, torque_n_m: Vec3, magnitude_n: Option<f64>) {
        let k = particle - self.first;
        self.force_n[k] += force_n;
        // Frictionless contacts exert none: spare the write (adding zero changes nothing).
        if torque_n_m != Vec3::ZERO {
            self.torque_n_m[k] += torque_n_m;
        }
        if let Some(m) = magnitude_n {
            self.magnitude_sum_n[k] += m;
        }
    }
}

/// A pair force on a particle of an earlier share, added there after that share's
/// own pairs (in slot order, as one serial sweep adds them).
#[derive(Clone, Copy, Debug)]
struct Owed {
    particle: u32,
    force_n: Vec3,
    torque_n_m: Vec3,
    magnitude_n: Option<f64>,
}

/// All contact slots of the current neighbour lists.
#[derive(Debug, Default)]
pub struct ContactSlots {
    /// Keyed [id_j, id_i] (larger id first), the order of the neighbour list.
    pairs: SlotTable<[u64; 2]>,
    walls: SlotTable<(u64, u16)>,
    spare_pairs: SlotTable<[u64; 2]>,
    spare_walls: SlotTable<(u64, u16)>,
    /// Contact history waiting for its slots (there are none meanwhile): attached
    /// by the next rebuild.
    pending: Option<PendingHistory>,
    /// Per share, the forces it owes to earlier shares this step.
    owed: Vec<Vec<Owed>>,
    /// The wall candidates as slot bodies (workspace of `rebuild`).
    wall_bodies_scratch: Vec<(u32, u32)>,
}

/// Contact history restored from a checkpoint, or kept across a change of the
/// particle set or of the scene, while there are no slots to hold it: by ids, in
/// the slots' key order, until the next rebuild makes the slots of the refreshed
/// lists (with fresh coefficients) and attaches each history to its contact's slot.
#[derive(Debug, Default)]
struct PendingHistory {
    /// Keyed [id_j, id_i], as the pair slots are.
    pairs: Vec<([u64; 2], ContactHistory)>,
    walls: Vec<((u64, u16), ContactHistory)>,
}

impl PendingHistory {
    fn new(history: ContactState) -> Self {
        let mut pairs: Vec<_> = history
            .pairs
            .into_iter()
            .map(|([lo, hi], h)| ([hi, lo], h))
            .collect();
        pairs.sort_unstable_by_key(|&(key, _)| key);
        let mut walls = history.walls;
        walls.sort_unstable_by_key(|&(key, _)| key);
        PendingHistory { pairs, walls }
    }

    /// Back to a [`ContactState`] (what it was made from, sorted).
    fn export(&self) -> ContactState {
        ContactState {
            pairs: self.pairs.iter().map(|&([hi, lo], h)| ([lo, hi], h)).collect(),
            walls: self.walls.clone(),
        }
    }
}

/// Gives each slot of `table` whose key has a `pending` history (both sorted by
/// key) that history: it touches, as it did when the history was taken. One
/// merge walk.
fn attach<K: Ord + Copy>(table: &mut SlotTable<K>, pending: &[(K, ContactHistory)]) {
    let mut p = 0;
    for k in 0..table.len() {
        let key = table.key[k];
        while p < pending.len() && pending[p].0 < key {
            p += 1;
        }
        if p < pending.len() && pending[p].0 == key {
            table.touching[k] = true;
            table.history[k] = pending[p].1;
            p += 1;
        }
    }
}

/// A slot table's arrays over a range of slots, written by index by a merge.
struct SlotsOut<'a, K> {
    body: &'a mut [(u32, u32)],
    key: &'a mut [K],
    touching: &'a mut [bool],
    frictionless: &'a mut [bool],
    normal: &'a mut [NormalTerms],
    coefficients: &'a mut [ContactCoefficients],
    history: &'a mut [ContactHistory],
}

impl<'a, K> SlotsOut<'a, K> {
    /// Slots `..k` and `k..`.
    fn split_at(self, k: usize) -> (Self, Self) {
        let (body, body_b) = self.body.split_at_mut(k);
        let (key, key_b) = self.key.split_at_mut(k);
        let (touching, touching_b) = self.touching.split_at_mut(k);
        let (frictionless, frictionless_b) = self.frictionless.split_at_mut(k);
        let (normal, normal_b) = self.normal.split_at_mut(k);
        let (coefficients, coefficients_b) = self.coefficients.split_at_mut(k);
        let (history, history_b) = self.history.split_at_mut(k);
        (
            SlotsOut {
                body,
                key,
                touching,
                frictionless,
                normal,
                coefficients,
                history,
            },
            SlotsOut {
                body: body_b,
                key: key_b,
                touching: touching_b,
                frictionless: frictionless_b,
                normal: normal_b,
                coefficients: coefficients_b,
                history: history_b,
            },
        )
    }
}

impl<K: Copy + Default> SlotTable<K> {
    /// All slots, `n` of them, for a merge to write by index (entries past the old
    /// length start as defaults).
    fn resized(&mut self, n: usize) -> SlotsOut<'_, K> {
        self.body.resize(n, (0, 0));
        self.key.resize(n, K::default());
        self.touching.resize(n, false);
        self.frictionless.resize(n, false);
        self.normal.resize(n, NormalTerms::default());
        self.coefficients.resize(n, ContactCoefficients::default());
        self.history.resize(n, ContactHistory::default());
        SlotsOut {
            body: &mut self.body,
            key: &mut self.key,
            touching: &mut self.touching,
            frictionless: &mut self.frictionless,
            normal: &mut self.normal,
            coefficients: &mut self.coefficients,
            history: &mut self.history,
        }
    }
}

/// [`merge_slots`] for slots whose bodies are current indices (every slot made by
/// a rebuild, an append or a removal since): a candidate is matched by its bodies,
/// whose `order` is that of the keys (ids grow with the index), so no id is looked
/// up. The same slots as [`merge_slots`] with `reuse_coefficients`, except that a
/// frictionless slot's whole coefficients and history are not copied (never read:
/// the step reads its normal terms, its history is zero and exported as such), so
/// that a merge moves 42 bytes of such a slot, not 146. Two halves on two threads
/// when there are (each writes its own slots: the same slots).
fn merge_slots_by_body<K: Copy + Default + Send + Sync>(
    old: &SlotTable<K>,
    out: &mut SlotTable<K>,
    bodies: &[(u32, u32)],
    order: impl Fn((u32, u32)) -> u64 + Sync,
    key: impl Fn((u32, u32)) -> K + Sync,
    fresh: impl Fn((u32, u32)) -> SlotCoefficients + Sync,
) {
    let out = out.resized(bodies.len());
    if rayon::current_num_threads() < 2 || bodies.len() < 4 * super::shares::MIN_CHUNK {
        merge_range::<K>(old, 0, bodies, out, &order, &key, &fresh);
        return;
    }
    let mid = bodies.len() / 2;
    let old_mid = old.body.partition_point(|&b| order(b) < order(bodies[mid]));
    let (first, second) = out.split_at(mid);
    rayon::join(
        || merge_range::<K>(old, 0, &bodies[..mid], first, &order, &key, &fresh),
        || merge_range::<K>(old, old_mid, &bodies[mid..], second, &order, &key, &fresh),
    );
}

/// One stretch of [`merge_slots_by_body`]: `bodies` into `out` (as long), the old
/// slots searched from `o`, the first whose order is not below `bodies[0]`'s.
fn merge_range<K: Copy>(
    old: &SlotTable<K>,
    mut o: usize,
    bodies: &[(u32, u32)],
    out: SlotsOut<'_, K>,
    order: &impl Fn((u32, u32)) -> u64,
    key: &impl Fn((u32, u32)) -> K,
    fresh: &impl Fn((u32, u32)) -> SlotCoefficients,
) {
    for (k, &b) in bodies.iter().enumerate() {
        let rank = order(b);
        while o < old.len() && order(old.body[o]) < rank {
            o += 1;
        }
        out.body[k] = b;
        if o < old.len() && old.body[o] == b {
            out.key[k] = old.key[o];
            out.touching[k] = old.touching[o];
            out.normal[k] = old.normal[o];
            let frictionless = old.frictionless[o];
            out.frictionless[k] = frictionless;
            if !frictionless {
                out.coefficients[k] = old.coefficients[o];
                out.history[k] = old.history[o];
            }
            o += 1;
        } else {
            let c = fresh(b);
            out.key[k] = key(b);
            out.touching[k] = false;
            out.normal[k] = c.normal;
            out.frictionless[k] = c.frictionless;
            out.coefficients[k] = c.all;
            out.history[k] = ContactHistory::default();
        }
    }
}

impl ContactSlots {
    /// No slots yet, and `history` pending until the first rebuild.
    pub fn from_history(history: ContactState) -> Self {
        ContactSlots {
            pending: Some(PendingHistory::new(history)),
            ..ContactSlots::default()
        }
    }

    /// Slots for the refreshed neighbour lists: a pair already listed keeps its slot
    /// (coefficients and history); a new one gets fresh coefficients, and the
    /// pending history of its contact if there is one.
    pub fn rebuild(&mut self, list: &NeighbourList, particles: &Particles, scene: &Scene) {
        with_contact_law!(scene.contacts.model, L => self.rebuild_with::<L>(list, particles, scene))
    }

    fn rebuild_with<L: ContactLaw>(&mut self, list: &NeighbourList, particles: &Particles, scene: &Scene) {
        let p = particles;
        let pair_key = |(i, j): (u32, u32)| [p.id[j as usize], p.id[i as usize]];
        let wall_key = |(i, w): (u32, u32)| (p.id[i as usize], w as u16);
        let pair_fresh =
            |(i, j): (u32, u32)| SlotCoefficients::of::<L>(pair_coefficients::<L>(i, j, p, scene));
        let wall_fresh = |(i, _): (u32, u32)| SlotCoefficients::of::<L>(wall_coefficients::<L>(i, p, scene));
        self.wall_bodies_scratch.clear();
        self.wall_bodies_scratch
            .extend(list.wall_pairs.iter().map(|&(i, w)| (i, w as u32)));
        std::mem::swap(&mut self.pairs, &mut self.spare_pairs);
        std::mem::swap(&mut self.walls, &mut self.spare_walls);
        let pair_order = |(i, j): (u32, u32)| ((j as u64) << 32) | i as u64;
        let wall_order = |(i, w): (u32, u32)| ((i as u64) << 32) | w as u64;
        merge_slots_by_body(
            &self.spare_pairs,
            &mut self.pairs,
            &list.pairs,
            pair_order,
            pair_key,
            pair_fresh,
        );
        merge_slots_by_body(
            &self.spare_walls,
            &mut self.walls,
            &self.wall_bodies_scratch,
            wall_order,
            wall_key,
            wall_fresh,
        );
        // Pending history waited for exactly these slots (there were none before).
        if let Some(pending) = self.pending.take() {
            attach(&mut self.pairs, &pending.pairs);
            attach(&mut self.walls, &pending.walls);
        }
    }

    /// Slots for the candidates appended to `list` after `pairs_from` / `walls_from`
    /// (a new particle: no history yet).
    pub fn append(
        &mut self,
        list: &NeighbourList,
        pairs_from: usize,
        walls_from: usize,
        particles: &Particles,
        scene: &Scene,
    ) {
        with_contact_law!(scene.contacts.model, L => {
            self.append_with::<L>(list, pairs_from, walls_from, particles, scene)
        })
    }

    fn append_with<L: ContactLaw>(
        &mut self,
        list: &NeighbourList,
        pairs_from: usize,
        walls_from: usize,
        particles: &Particles,
        scene: &Scene,
    ) {
        debug_assert!(
            self.pending.is_none(),
            "lists appended to before the slots were made"
        );
        let p = particles;
        for &(i, j) in &list.pairs[pairs_from..] {
            let key = [p.id[j as usize], p.id[i as usize]];
            let c = SlotCoefficients::of::<L>(pair_coefficients::<L>(i, j, p, scene));
            self.pairs.push((i, j), key, false, c, ContactHistory::default());
        }
        for &(i, w) in &list.wall_pairs[walls_from..] {
            let key = (p.id[i as usize], w);
            let c = SlotCoefficients::of::<L>(wall_coefficients::<L>(i, p, scene));
            self.walls
                .push((i, w as u32), key, false, c, ContactHistory::default());
        }
    }

    /// Drops the slots of removed particles and renumbers the rest (see
    /// `NeighbourList::remove`); history stays with its slot.
    pub fn remove(&mut self, keep: &[bool], new_index: &[u32]) {
        debug_assert!(
            self.pending.is_none(),
            "lists removed from before the slots were made"
        );
        let (kept, renumbered) = (|i: u32| keep[i as usize], |i: u32| new_index[i as usize]);
        self.pairs.retain(
            |(i, j)| kept(i) && kept(j),
            |(i, j)| (renumbered(i), renumbered(j)),
        );
        self.walls.retain(|(i, _)| kept(i), |(i, w)| (renumbered(i), w));
    }

    /// The pair slots' bodies (i, j), sorted by j, from which the step's shares
    /// are planned.
    pub fn pair_bodies(&self) -> &[(u32, u32)] {
        &self.pairs.body
    }

    /// The wall slots' bodies (particle, wall), sorted by particle.
    pub fn wall_bodies(&self) -> &[(u32, u32)] {
        &self.walls.body
    }

    /// Evaluates the contact law on every slot and sums the forces into the moving
    /// particles (the leading fixed particles' sums are not kept), each share on
    /// its own thread: first its pairs, then the forces later shares owe it and its
    /// walls. Each particle adds its contacts in slot order, pairs then walls: the
    /// bits of one serial sweep whatever the threads.
    pub fn step(
        &mut self,
        particles: &Particles,
        scene: &Scene,
        dt_s: f64,
        sums: &mut ContactSums,
        with_magnitudes: bool,
        shares: &Shares,
    ) {
        with_contact_law!(scene.contacts.model, L => {
            self.step_with::<L>(particles, scene, dt_s, sums, with_magnitudes, shares)
        })
    }

    /// [`ContactSlots::step`] for the law `L`.
    fn step_with<L: ContactLaw>(
        &mut self,
        particles: &Particles,
        scene: &Scene,
        dt_s: f64,
        sums: &mut ContactSums,
        with_magnitudes: bool,
        shares: &Shares,
    ) {
        let p = particles;
        let first_moving = shares.first_moving();
        let magnitude = |f: &SlotForce| with_magnitudes.then(|| f.force_on_i_n.norm());
        self.owed.resize_with(shares.list().len(), Vec::new);
        let sums = sums.disjoint();
        let t = &mut self.pairs;
        let (body, terms) = (
            &t.body,
            SlotTerms {
                frictionless: &t.frictionless,
                normal: &t.normal,
                coefficients: &t.coefficients,
            },
        );
        let (history, touching, owed) = (
            Disjoint::new(&mut t.history),
            Disjoint::new(&mut t.touching),
            Disjoint::new(&mut self.owed),
        );
        shares.run(|s, share| {
            let slots = share.pair_slots.clone();
            // SAFETY: the shares' particles, slots and indices do not overlap.
            let (mut own, history, touching, owed) = unsafe {
                (
                    sums.share(share.particles.clone()),
                    history.range(slots.clone()),
                    touching.range(slots.clone()),
                    &mut owed.range(s..s + 1)[0],
                )
            };
            own.zero();
            owed.clear();
            for (k, slot) in slots.enumerate() {
                let Some(f) = pair_force::<L>(
                    p,
                    body[slot],
                    terms.at(slot),
                    &mut history[k],
                    &mut touching[k],
                    dt_s,
                ) else {
                    continue;
                };
                let (i, j) = (body[slot].0 as usize, body[slot].1 as usize);
                let m = magnitude(&f);
                if i >= share.particles.start {
                    own.add(i, f.force_on_i_n, f.torque_on_i_n_m, m);
                } else if i >= first_moving {
                    owed.push(Owed {
                        particle: i as u32,
                        force_n: f.force_on_i_n,
                        torque_n_m: f.torque_on_i_n_m,
                        magnitude_n: m,
                    });
                }
                own.add(j, -f.force_on_i_n, f.torque_on_j_n_m, m);
            }
        });
        let t = &mut self.walls;
        let (body, terms) = (
            &t.body,
            SlotTerms {
                frictionless: &t.frictionless,
                normal: &t.normal,
                coefficients: &t.coefficients,
            },
        );
        let (history, touching, owed) = (
            Disjoint::new(&mut t.history),
            Disjoint::new(&mut t.touching),
            &self.owed,
        );
        shares.run(|s, share| {
            let slots = share.wall_slots.clone();
            // SAFETY: as above.
            let (mut own, history, touching) = unsafe {
                (
                    sums.share(share.particles.clone()),
                    history.range(slots.clone()),
                    touching.range(slots.clone()),
                )
            };
            for o in owed[s + 1..]
                .iter()
                .flatten()
                .filter(|o| share.particles.contains(&(o.particle as usize)))
            {
                own.add(o.particle as usize, o.force_n, o.torque_n_m, o.magnitude_n);
            }
            for (k, slot) in slots.enumerate() {
                let Some(f) = wall_force::<L>(
                    p,
                    &scene.walls,
                    body[slot],
                    terms.at(slot),
                    &mut history[k],
                    &mut touching[k],
                    dt_s,
                ) else {
                    continue;
                };
                own.add(
                    body[slot].0 as usize,
                    f.force_on_i_n,
                    f.torque_on_i_n_m,
                    magnitude(&f),
                );
            }
        });
    }

    /// History of the touching contacts, by id (zero for a frictionless one).
    pub fn export(&self) -> ContactState {
        if let Some(pending) = &self.pending {
            return pending.export();
        }
        let (pairs, walls) = (&self.pairs, &self.walls);
        let history = |frictionless: bool, h: &ContactHistory| {
            if frictionless {
                ContactHistory::default()
            } else {
                *h
            }
        };
        ContactState {
            pairs: pairs
                .touching_slots()
                .map(|k| {
                    let h = history(pairs.frictionless[k], &pairs.history[k]);
                    ([pairs.key[k][1], pairs.key[k][0]], h)
                })
                .collect(),
            walls: walls
                .touching_slots()
                .map(|k| (walls.key[k], history(walls.frictionless[k], &walls.history[k])))
                .collect(),
        }
    }

    /// Touching particle–particle contacts per particle index.
    pub fn touching_counts(&self, particles: &Particles) -> Vec<u32> {
        let mut counts = vec![0; particles.len()];
        if let Some(pending) = &self.pending {
            // Ids grow with the index: found by bisection.
            let index = |id: u64| particles.id.binary_search(&id).ok();
            for &([hi, lo], _) in &pending.pairs {
                if let (Some(i), Some(j)) = (index(lo), index(hi)) {
                    counts[i] += 1;
                    counts[j] += 1;
                }
            }
            return counts;
        }
        let t = &self.pairs;
        for k in t.touching_slots() {
            counts[t.body[k].0 as usize] += 1;
            counts[t.body[k].1 as usize] += 1;
        }
        counts
    }

    /// Candidate and touching particle–particle slots.
    pub fn pair_counts(&self) -> (usize, usize) {
        (
            self.pairs.len(),
            self.pairs.touching.iter().filter(|&&t| t).count(),
        )
    }
}

/// The coefficient arrays of a slot table, read by the step.
#[derive(Clone, Copy)]
struct SlotTerms<'a> {
    frictionless: &'a [bool],
    normal: &'a [NormalTerms],
    coefficients: &'a [ContactCoefficients],
}

impl<'a> SlotTerms<'a> {
    /// Slot k's terms (its whole coefficients are read only if it has friction).
    #[inline]
    fn at(&self, k: usize) -> Terms<'a> {
        Terms {
            frictionless: self.frictionless[k],
            normal: &self.normal[k],
            coefficients: &self.coefficients[k],
        }
    }
}

/// One slot's coefficients as the force law reads them.
#[derive(Clone, Copy)]
struct Terms<'a> {
    frictionless: bool,
    normal: &'a NormalTerms,
    coefficients: &'a ContactCoefficients,
}

/// The law `L` on pair (i, j) this step: `None` when apart (see [`separate`]),
/// else the force on both bodies.
#[inline]
fn pair_force<L: ContactLaw>(
    p: &Particles,
    (i, j): (u32, u32),
    terms: Terms<'_>,
    history: &mut ContactHistory,
    touching: &mut bool,
    dt_s: f64,
) -> Option<SlotForce> {
    let (i, j) = (i as usize, j as usize);
    let d = p.position_m[j] - p.position_m[i];
    let reach = p.radius_m[i] + p.radius_m[j];
    // Most candidates are apart: skip the square root for those clearly so (the
    // margin leaves every borderline case to the exact test below).
    if d.norm_sq() > reach * reach * (1.0 + 1e-9) {
        separate(history, touching);
        return None;
    }
    let dist = d.norm();
    let overlap = reach - dist;
    if overlap <= 0.0 || dist == 0.0 {
        separate(history, touching);
        return None;
    }
    let n = d / dist;
    *touching = true;
    if terms.frictionless {
        // No shear, rolling or torque: the history stays zero and the spin is not read.
        let normal_speed = (p.velocity_m_s[j] - p.velocity_m_s[i]).dot(n);
        let (k_n, c_n) = (terms.normal.stiffness_n_m, terms.normal.damping_n_s_m);
        return Some(SlotForce {
            force_on_i_n: L::normal_force_on_i_n(k_n, c_n, n, overlap, normal_speed),
            ..SlotForce::default()
        });
    }
    let coefficients = terms.coefficients;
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
    let out = L::force(coefficients, &kin, dt_s, history);
    Some(SlotForce {
        force_on_i_n: out.force_on_i_n,
        torque_on_i_n_m: arm_i.cross(out.tangential_force_on_i_n) + out.rolling_moment_on_i_n_m,
        torque_on_j_n_m: arm_j.cross(-out.tangential_force_on_i_n) - out.rolling_moment_on_i_n_m,
    })
}

/// The law on particle i against wall w this step, as [`pair_force`].
#[inline]
fn wall_force<L: ContactLaw>(
    p: &Particles,
    walls: &[Wall],
    (i, w): (u32, u32),
    terms: Terms<'_>,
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
    *touching = true;
    if terms.frictionless {
        let normal_speed = (-p.velocity_m_s[i]).dot(n);
        let (k_n, c_n) = (terms.normal.stiffness_n_m, terms.normal.damping_n_s_m);
        return Some(SlotForce {
            force_on_i_n: L::normal_force_on_i_n(k_n, c_n, n, overlap, normal_speed),
            ..SlotForce::default()
        });
    }
    let coefficients = terms.coefficients;
    let arm_i = n * (p.radius_m[i] - 0.5 * overlap);
    let v_i = p.velocity_m_s[i] + p.angular_velocity_rad_s[i].cross(arm_i);
    let kin = ContactKinematics {
        normal: n,
        overlap_m: overlap,
        relative_velocity_m_s: -v_i,
        relative_angular_velocity_rad_s: p.angular_velocity_rad_s[i],
    };
    let out = L::force(coefficients, &kin, dt_s, history);
    Some(SlotForce {
        force_on_i_n: out.force_on_i_n,
        torque_on_i_n_m: arm_i.cross(out.tangential_force_on_i_n) + out.rolling_moment_on_i_n_m,
        torque_on_j_n_m: Vec3::ZERO,
    })
}

/// The coefficients of a new pair (i, j), i < j.
fn pair_coefficients<L: ContactLaw>(i: u32, j: u32, p: &Particles, scene: &Scene) -> ContactCoefficients {
    let (iu, ju) = (i as usize, j as usize);
    let kind = ContactKind::between(p.kind[iu], Some(p.kind[ju]));
    let mass_if_moving = |k: usize| if p.fixed[k] { None } else { Some(p.mass_kg[k]) };
    // A fixed body acts as infinitely heavy: the contact mass is the moving one's.
    let (mi, mj) = match (mass_if_moving(iu), mass_if_moving(ju)) {
        (Some(mi), mj) => (mi, mj),
        (None, Some(mj)) => (mj, None),
        (None, None) => unreachable!("fixed–fixed pairs are never listed"),
    };
    L::coefficients(
        scene.contacts.get(kind),
        p.radius_m[iu],
        Some(p.radius_m[ju]),
        mi,
        mj,
    )
}

/// The coefficients of a new contact of particle i with a wall.
fn wall_coefficients<L: ContactLaw>(i: u32, p: &Particles, scene: &Scene) -> ContactCoefficients {
    let iu = i as usize;
    let kind = ContactKind::between(p.kind[iu], None);
    L::coefficients(
        scene.contacts.get(kind),
        p.radius_m[iu],
        None,
        p.mass_kg[iu],
        None,
    )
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
    use crate::physics::contact_law::RollingResistanceLinear;
    use rand::{Rng, SeedableRng};

    /// Fixed grains (the first 200, R 4 mm) under a crowd of moving 1 mm bubbles,
    /// `n` in all, at random in a 4 cm cube, each with the velocity `velocity` draws
    /// after its position; the generator is returned to go on drawing.
    fn crowd(
        n: u64,
        seed: u64,
        velocity: impl Fn(&mut rand_chacha::ChaCha8Rng) -> Vec3,
    ) -> (Particles, rand_chacha::ChaCha8Rng) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut p = Particles::default();
        for id in 0..n {
            let (kind, r, fixed) = if id < 200 {
                (ParticleKind::Soil, 0.004, true)
            } else {
                (ParticleKind::Bubble, 0.001, false)
            };
            let u = Vec3::new(rng.random(), rng.random(), rng.random());
            let pos = Vec3::new(-0.02 + 0.04 * u.x, -0.02 + 0.04 * u.y, 0.04 * u.z);
            let v = velocity(&mut rng);
            p.push(id, kind, r, 1e-6, pos, v, fixed);
        }
        (p, rng)
    }

    #[test]
    fn every_split_into_shares_gives_the_bits_of_one_serial_sweep() {
        // Fixed grains first, then a crowd of moving bubbles touching them, each
        // other and the walls: every role of a particle in a slot occurs.
        let config = Config::default();
        let scene = Scene::from_config(&config, 0.0, 0.001);
        let (mut p, _) = crowd(1500, 11, |rng| {
            Vec3::new(
                rng.random::<f64>() - 0.5,
                rng.random::<f64>() - 0.5,
                rng.random::<f64>() - 0.5,
            )
        });
        for (w, v) in p.angular_velocity_rad_s.iter_mut().zip(&p.velocity_m_s) {
            *w = *v * 10.0;
        }
        let mut list = NeighbourList::default();
        list.rebuild(&p, &scene.walls, scene.skin_m);
        let first_moving = p.fixed_prefix_len();
        let dt = 1e-6;
        let bits = |f: &[Vec3], t: &[Vec3], m: &[f64]| {
            let v = |v: &[Vec3]| {
                v[first_moving..]
                    .iter()
                    .flat_map(|x| [x.x.to_bits(), x.y.to_bits(), x.z.to_bits()])
                    .collect::<Vec<_>>()
            };
            (
                v(f),
                v(t),
                m[first_moving..].iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            )
        };

        // The definition: one sweep over the slots in order, pairs then walls.
        let mut slots = ContactSlots::default();
        slots.rebuild(&list, &p, &scene);
        let n = p.len();
        let (mut f, mut t, mut m) = (vec![Vec3::ZERO; n], vec![Vec3::ZERO; n], vec![0.0; n]);
        let pairs = &mut slots.pairs;
        for k in 0..pairs.len() {
            let (i, j) = pairs.body[k];
            if let Some(s) = pair_force::<RollingResistanceLinear>(
                &p,
                (i, j),
                SlotTerms {
                    frictionless: &pairs.frictionless,
                    normal: &pairs.normal,
                    coefficients: &pairs.coefficients,
                }
                .at(k),
                &mut pairs.history[k],
                &mut pairs.touching[k],
                dt,
            ) {
                let (i, j) = (i as usize, j as usize);
                if i >= first_moving {
                    (f[i], t[i], m[i]) = (
                        f[i] + s.force_on_i_n,
                        t[i] + s.torque_on_i_n_m,
                        m[i] + s.force_on_i_n.norm(),
                    );
                }
                (f[j], t[j], m[j]) = (
                    f[j] - s.force_on_i_n,
                    t[j] + s.torque_on_j_n_m,
                    m[j] + s.force_on_i_n.norm(),
                );
            }
        }
        let walls = &mut slots.walls;
        for k in 0..walls.len() {
            let (i, w) = walls.body[k];
            if let Some(s) = wall_force::<RollingResistanceLinear>(
                &p,
                &scene.walls,
                (i, w),
                SlotTerms {
                    frictionless: &walls.frictionless,
                    normal: &walls.normal,
                    coefficients: &walls.coefficients,
                }
                .at(k),
                &mut walls.history[k],
                &mut walls.touching[k],
                dt,
            ) {
                let i = i as usize;
                (f[i], t[i], m[i]) = (
                    f[i] + s.force_on_i_n,
                    t[i] + s.torque_on_i_n_m,
                    m[i] + s.force_on_i_n.norm(),
                );
            }
        }
        assert!(slots.walls.touching.iter().any(|&t| t) && slots.pair_counts().1 > 1000);
        let serial = bits(&f, &t, &m);

        for threads in [1, 2, 3, 4] {
            let mut slots = ContactSlots::default();
            slots.rebuild(&list, &p, &scene);
            let mut shares = Shares::default();
            shares.plan_with(
                first_moving,
                n,
                slots.pair_bodies(),
                slots.wall_bodies(),
                threads,
                1,
            );
            assert_eq!(shares.list().len(), threads);
            let mut sums = ContactSums::default();
            sums.resize(n);
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| slots.step(&p, &scene, dt, &mut sums, true, &shares));
            if threads > 1 {
                assert!(
                    slots.owed[1..].iter().any(|o| !o.is_empty()),
                    "some forces cross shares"
                );
            }
            assert_eq!(
                serial,
                bits(&sums.force_n, &sums.torque_n_m, &sums.magnitude_sum_n),
                "{threads} shares"
            );
        }
    }

    /// The merge by bodies (after a rebuild, with two threads splitting it) keeps
    /// the slots, history and touching flags that fresh slots given the exported
    /// history by ids (as after a restore) get, for frictional slots (soil–bubble)
    /// and frictionless ones (bubble–bubble).
    #[test]
    fn merging_by_bodies_keeps_what_attaching_pending_history_gives() {
        let mut config = Config::default();
        config.contacts.bubble_bubble.friction = 0.0;
        config.contacts.bubble_bubble.rolling_friction = 0.0;
        let scene = Scene::from_config(&config, 0.0, 0.001);
        let (mut p, mut rng) = crowd(6200, 5, |rng| {
            Vec3::new(rng.random::<f64>() - 0.5, 0.0, rng.random::<f64>() - 0.5)
        });
        let mut list = NeighbourList::default();
        list.rebuild(&p, &scene.walls, scene.skin_m);
        let n = p.len();
        let (mut a, mut b) = (ContactSlots::default(), ContactSlots::default());
        for slots in [&mut a, &mut b] {
            slots.rebuild(&list, &p, &scene);
            let mut shares = Shares::default();
            shares.plan_with(
                p.fixed_prefix_len(),
                n,
                slots.pair_bodies(),
                slots.wall_bodies(),
                1,
                1,
            );
            let mut sums = ContactSums::default();
            sums.resize(n);
            for _ in 0..3 {
                slots.step(&p, &scene, 1e-6, &mut sums, false, &shares);
            }
        }
        for x in &mut p.position_m[200..] {
            *x += Vec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, 0.0) * 0.0008;
        }
        list.rebuild(&p, &scene.walls, scene.skin_m);
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        assert!(
            list.pairs.len() > 4 * crate::engine::shares::MIN_CHUNK,
            "the merge is split"
        );
        pool.install(|| a.rebuild(&list, &p, &scene));
        let mut b = ContactSlots::from_history(b.export());
        b.rebuild(&list, &p, &scene);
        let (x, y) = (&a.pairs, &b.pairs);
        assert_eq!((&x.body, &x.key, &x.touching), (&y.body, &y.key, &y.touching));
        assert_eq!((&x.frictionless, &x.normal), (&y.frictionless, &y.normal));
        assert!(x.frictionless.iter().any(|&f| f) && x.frictionless.iter().any(|&f| !f));
        for k in (0..x.len()).filter(|&k| !x.frictionless[k]) {
            assert_eq!(
                (x.coefficients[k], x.history[k]),
                (y.coefficients[k], y.history[k])
            );
        }
        assert_eq!(a.walls.body, b.walls.body);
        assert_eq!(a.walls.touching, b.walls.touching);
        let (ea, eb) = (a.export(), b.export());
        assert!(ea.pairs.iter().any(|(_, h)| *h != ContactHistory::default()));
        assert_eq!(ea.walls, eb.walls);
        let zero_if_frictionless = |e: &ContactState| -> Vec<_> {
            e.pairs
                .iter()
                .map(|&(ids, h)| {
                    let frictionless = ids.iter().all(|&id| id >= 200);
                    (
                        ids,
                        if frictionless {
                            ContactHistory::default()
                        } else {
                            h
                        },
                    )
                })
                .collect()
        };
        assert_eq!(ea.pairs, zero_if_frictionless(&eb));
    }

    /// Removing particles (vented bubbles) keeps every other slot's history and
    /// coefficients: the next step has the bits of slots built afresh from the
    /// exported history, for frictional (soil–bubble) and frictionless slots alike.
    #[test]
    fn removal_keeps_the_history_and_coefficients_of_the_other_slots() {
        let mut config = Config::default();
        config.contacts.bubble_bubble.friction = 0.0;
        config.contacts.bubble_bubble.rolling_friction = 0.0;
        let scene = Scene::from_config(&config, 0.0, 0.001);
        let (mut p, _) = crowd(3000, 9, |rng| {
            Vec3::new(rng.random::<f64>() - 0.5, 0.0, rng.random::<f64>() - 0.5)
        });
        let mut list = NeighbourList::default();
        list.rebuild(&p, &scene.walls, scene.skin_m);
        let mut slots = ContactSlots::default();
        slots.rebuild(&list, &p, &scene);
        let step = |slots: &mut ContactSlots, p: &Particles| {
            let mut shares = Shares::default();
            shares.plan_with(
                p.fixed_prefix_len(),
                p.len(),
                slots.pair_bodies(),
                slots.wall_bodies(),
                1,
                1,
            );
            let mut sums = ContactSums::default();
            sums.resize(p.len());
            slots.step(p, &scene, 1e-6, &mut sums, false, &shares);
            sums.force_n[p.fixed_prefix_len()..]
                .iter()
                .chain(&sums.torque_n_m[p.fixed_prefix_len()..])
                .flat_map(|x| [x.x.to_bits(), x.y.to_bits(), x.z.to_bits()])
                .collect::<Vec<_>>()
        };
        for _ in 0..3 {
            step(&mut slots, &p);
        }
        let keep: Vec<bool> = (0..p.len()).map(|i| i < 200 || i % 7 != 3).collect();
        let mut next = 0u32;
        let new_index: Vec<u32> = keep
            .iter()
            .map(|&k| {
                next += k as u32;
                next - k as u32
            })
            .collect();
        let gone: Vec<u64> = (0..p.len()).filter(|&i| !keep[i]).map(|i| p.id[i]).collect();
        let before = slots.export();
        p.retain_mask(&keep);
        assert!(list.remove(&keep, &new_index));
        slots.remove(&keep, &new_index);
        let after = slots.export();
        let expected: Vec<_> = before
            .pairs
            .iter()
            .filter(|(ids, _)| ids.iter().all(|id| !gone.contains(id)))
            .copied()
            .collect();
        assert_eq!(after.pairs, expected, "the other pairs' history, in order");
        assert!(after.pairs.iter().any(|(_, h)| *h != ContactHistory::default()));
        let mut fresh = ContactSlots::from_history(after);
        fresh.rebuild(&list, &p, &scene);
        assert_eq!(step(&mut slots, &p), step(&mut fresh, &p), "the next step's bits");
    }
}
