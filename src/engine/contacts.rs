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
//!
//! Coefficients are kept per class pair (kind and fixedness of both bodies) while
//! every particle of a class is alike, as in every scene of the source, and per slot
//! otherwise: the same values either way, so the same bits. The step matches which
//! way once per pass (`with_slot_terms!`), and zeroes only the sums something reads.

use super::neighbour::NeighbourList;
use super::shares::{Disjoint, Shares};
use super::Removal;
use crate::math::Vec3;
use crate::particles::{drop_at, ParticleKind, Particles};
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
#[derive(Clone, Copy, Debug, Default)]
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

/// `$body` with `$terms` the one way of a [`SlotTerms`], matched once for a whole
/// pass rather than at each slot (the pass compiles once for each way).
macro_rules! with_slot_terms {
    ($slot_terms:expr, $terms:ident => $body:expr) => {
        match $slot_terms {
            SlotTerms::PerClass($terms) => $body,
            SlotTerms::PerSlot($terms) => $body,
        }
    };
}

/// A particle as the coefficients of its contacts see it. Two particles alike in
/// kind, fixedness, radius and mass have contacts of equal coefficients.
#[derive(Clone, Copy, Debug)]
struct Body {
    kind: ParticleKind,
    fixed: bool,
    radius_m: f64,
    mass_kg: f64,
}

/// Particles are grouped by kind and fixedness into this many coefficient classes.
const CLASSES: usize = 4;

impl Body {
    fn of(p: &Particles, i: usize) -> Self {
        Body {
            kind: p.kind[i],
            fixed: p.fixed[i],
            radius_m: p.radius_m[i],
            mass_kg: p.mass_kg[i],
        }
    }

    /// Its coefficient class, `0..CLASSES`.
    fn class(&self) -> usize {
        class_of(self.kind, self.fixed)
    }

    /// The same radius and mass, to the bit (the class gives kind and fixedness).
    fn alike(&self, other: &Body) -> bool {
        self.radius_m.to_bits() == other.radius_m.to_bits()
            && self.mass_kg.to_bits() == other.mass_kg.to_bits()
    }
}

#[inline]
fn class_of(kind: ParticleKind, fixed: bool) -> usize {
    kind as usize * 2 + fixed as usize
}

/// A pair slot's index into its class terms: `CLASSES * class(i) + class(j)`.
#[inline]
fn pair_class(p: &Particles, (i, j): (u32, u32)) -> u8 {
    let class = |k: u32| class_of(p.kind[k as usize], p.fixed[k as usize]);
    (CLASSES * class(i) + class(j)) as u8
}

/// A wall slot's index into its class terms: the particle's class.
#[inline]
fn wall_class(p: &Particles, (i, _): (u32, u32)) -> u8 {
    class_of(p.kind[i as usize], p.fixed[i as usize]) as u8
}

/// Coefficients per class pair, for particle sets in which every particle of a
/// class is alike (monosize soil, monosize bubbles: every scene of the source):
/// a slot then keeps one byte, its class pair, instead of 73 bytes of
/// coefficients (issue 16, memory). The values are those a slot of its own would
/// compute (the same function of the same radii and masses), so either keeping
/// gives the same bits.
#[derive(Clone, Debug)]
struct ClassTable {
    /// The particle every member of class c is like (`None`: no member yet).
    like: [Option<Body>; CLASSES],
    /// By [`pair_class`]; a fixed–fixed entry is never read (such pairs are not listed).
    pair: [SlotCoefficients; CLASSES * CLASSES],
    /// By [`wall_class`].
    wall: [SlotCoefficients; CLASSES],
}

impl Default for ClassTable {
    /// No class yet. The entries no slot can name (a class without members, two
    /// fixed classes) are never read; they say frictionless, so that whether a table
    /// has friction is whether some slot's class pair has (`merge_range`).
    fn default() -> Self {
        let unused = SlotCoefficients {
            frictionless: true,
            ..SlotCoefficients::default()
        };
        ClassTable {
            like: [None; CLASSES],
            pair: [unused; CLASSES * CLASSES],
            wall: [unused; CLASSES],
        }
    }
}

impl ClassTable {
    /// The table of `p`, or `None` when two members of a class differ.
    fn of<L: ContactLaw>(p: &Particles, scene: &Scene) -> Option<Self> {
        let mut table = ClassTable::default();
        for i in 0..p.len() {
            if table.admit::<L>(Body::of(p, i), scene) == Admitted::Unlike {
                return None;
            }
        }
        Some(table)
    }

    /// Takes `body` into its class, computing the class's entries if it is the
    /// first member.
    fn admit<L: ContactLaw>(&mut self, body: Body, scene: &Scene) -> Admitted {
        let c = body.class();
        if let Some(like) = &self.like[c] {
            return if like.alike(&body) {
                Admitted::Member
            } else {
                Admitted::Unlike
            };
        }
        self.like[c] = Some(body);
        self.wall[c] = SlotCoefficients::of::<L>(wall_coefficients::<L>(body, scene));
        for other in self.like.into_iter().flatten() {
            for (a, b) in [(body, other), (other, body)] {
                if !(a.fixed && b.fixed) {
                    self.pair[CLASSES * a.class() + b.class()] =
                        SlotCoefficients::of::<L>(pair_coefficients::<L>(a, b, scene));
                }
            }
        }
        Admitted::FirstMember
    }
}

/// What [`ClassTable::admit`] made of a particle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Admitted {
    /// Like its class's members: the entries stand.
    Member,
    /// The first of its class: the class's entries are new.
    FirstMember,
    /// Not like its class's members: the table does not apply.
    Unlike,
}

/// Candidate contacts as parallel arrays, entry k of each belonging to slot k.
/// Their coefficients are kept per class pair (`class_terms` and `class_pair`,
/// see [`ClassTable`]) or per slot (`frictionless`, `normal`, `coefficients`);
/// the arrays of the other way are empty.
#[derive(Debug, Default)]
struct SlotTable<K> {
    /// (i, j): for pairs the two particle indices, i < j; for walls (particle, wall).
    body: Vec<(u32, u32)>,
    key: Vec<K>,
    touching: Vec<bool>,
    /// Per class: the terms of each class pair (a copy of the [`ClassTable`]'s).
    class_terms: Vec<SlotCoefficients>,
    /// Per class: slot k's index into `class_terms`.
    class_pair: Vec<u8>,
    /// Per slot: `ContactLaw::is_frictionless(&coefficients[k])`.
    frictionless: Vec<bool>,
    /// Per slot: the normal terms of `coefficients[k]`.
    normal: Vec<NormalTerms>,
    /// Per slot. Not kept for a frictionless slot after a merge (see
    /// `merge_slots_by_body`): read only when `frictionless[k]` is false.
    coefficients: Vec<ContactCoefficients>,
    /// As `coefficients` (a frictionless contact has no history).
    history: Vec<ContactHistory>,
}

/// A new slot's coefficients: its class pair (the table keeps them per class) or
/// its own.
#[derive(Clone, Copy, Debug)]
enum NewTerms {
    Class(u8),
    Own(SlotCoefficients),
}

impl<K: Copy> SlotTable<K> {
    fn len(&self) -> usize {
        self.body.len()
    }

    fn per_class(&self) -> bool {
        !self.class_terms.is_empty()
    }

    /// Whether slot k's contact is frictionless.
    #[inline]
    fn is_frictionless(&self, k: usize) -> bool {
        if self.per_class() {
            self.class_terms[self.class_pair[k] as usize].frictionless
        } else {
            self.frictionless[k]
        }
    }

    /// What the step reads (bodies, coefficients) and writes (history, touching).
    #[allow(clippy::type_complexity, reason = "four arrays of one table, lent apart")]
    fn lend(&mut self) -> (&[(u32, u32)], SlotTerms<'_>, &mut [ContactHistory], &mut [bool]) {
        let terms = SlotTerms::new(
            &self.class_terms,
            &self.class_pair,
            &self.frictionless,
            &self.normal,
            &self.coefficients,
        );
        (&self.body, terms, &mut self.history, &mut self.touching)
    }

    /// Takes the class terms `terms` (the table's class entries grew).
    fn keep_class_terms(&mut self, terms: &[SlotCoefficients]) {
        self.class_terms.clear();
        self.class_terms.extend_from_slice(terms);
    }

    /// Keeps the coefficients per class from now on (`terms`, by [`pair_class`] or
    /// [`wall_class`]), or per slot (`None`), freeing the arrays of the other way:
    /// for a table a merge is about to fill.
    fn keep_terms(&mut self, terms: Option<&[SlotCoefficients]>) {
        self.class_terms.clear();
        match terms {
            Some(t) => {
                self.class_terms.extend_from_slice(t);
                (self.frictionless, self.normal, self.coefficients) = Default::default();
            }
            None => self.class_pair = Vec::new(),
        }
    }

    /// Gives every slot its own coefficients (the class table stops applying: a
    /// particle unlike its class joined); the same values.
    fn keep_own_terms(&mut self) {
        if !self.per_class() {
            return;
        }
        let n = self.len();
        let terms = |k: usize| self.class_terms[self.class_pair[k] as usize];
        let (frictionless, normal, coefficients) = (
            (0..n).map(|k| terms(k).frictionless).collect(),
            (0..n).map(|k| terms(k).normal).collect(),
            (0..n).map(|k| terms(k).all).collect(),
        );
        (self.frictionless, self.normal, self.coefficients) = (frictionless, normal, coefficients);
        self.class_terms.clear();
        self.class_pair = Vec::new();
    }

    /// Indices of the touching slots.
    fn touching_slots(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.len()).filter(|&k| self.touching[k])
    }

    #[inline]
    fn push(&mut self, body: (u32, u32), key: K, touching: bool, terms: NewTerms, history: ContactHistory) {
        self.body.push(body);
        self.key.push(key);
        self.touching.push(touching);
        match terms {
            NewTerms::Class(c) => self.class_pair.push(c),
            NewTerms::Own(c) => {
                self.frictionless.push(c.frictionless);
                self.normal.push(c.normal);
                self.coefficients.push(c.all);
            }
        }
        self.history.push(history);
    }

    /// Drops the slots whose bodies name a removed particle (`is_gone`) and renumbers
    /// the others (`renumber`); the table is sorted by each body's highest particle
    /// index (`highest`), see [`Removal::drop_sorted`]. `gone` is a workspace.
    fn remove(
        &mut self,
        removal: &Removal,
        highest: impl Fn(&(u32, u32)) -> u32,
        is_gone: impl Fn(&(u32, u32)) -> bool,
        renumber: impl Fn(&mut (u32, u32)),
        gone: &mut Vec<usize>,
    ) {
        removal.drop_sorted(&mut self.body, highest, is_gone, renumber, gone);
        drop_at(&mut self.key, gone);
        drop_at(&mut self.touching, gone);
        if self.per_class() {
            drop_at(&mut self.class_pair, gone);
        } else {
            drop_at(&mut self.frictionless, gone);
            drop_at(&mut self.normal, gone);
            drop_at(&mut self.coefficients, gone);
        }
        // A frictionless slot's history is never read (as in the merge): when no slot
        // can have friction, none is moved, most of the bytes a removal would move.
        let any_friction = !self.per_class() || self.class_terms.iter().any(|t| !t.frictionless);
        if any_friction {
            drop_at(&mut self.history, gone);
        } else {
            self.history.truncate(self.body.len());
        }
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
    /// Zeroes the sums a step reads: the force always, the torque and the
    /// magnitudes when `kept` says something reads them (the others are left stale).
    fn zero(&mut self, kept: KeptSums) {
        self.force_n.fill(Vec3::ZERO);
        if kept.torque {
            self.torque_n_m.fill(Vec3::ZERO);
        }
        if kept.magnitude {
            self.magnitude_sum_n.fill(0.0);
        }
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

/// Which sums besides the force a step keeps: a sum nothing reads is not zeroed
/// (for frictionless bubbles among fixed grains that is 4/7 of the bytes).
#[derive(Clone, Copy, Debug)]
struct KeptSums {
    /// Some moving particle may spin, so the integration reads its torque.
    torque: bool,
    /// The force balance is measured this step.
    magnitude: bool,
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
    /// The coefficients per class, while every particle of a class is alike
    /// (then both tables keep their slots' coefficients so).
    classes: Option<ClassTable>,
    /// How many particles `classes` holds: found from them all (at the first rebuild
    /// of these slots, or when the count is not the particles'), then followed: an
    /// append admits the new particle, a removal leaves every class alike. A particle
    /// added without `append` (the lists were stale) changes the count, so the next
    /// rebuild looks again; a change of the particles in place or of the scene makes
    /// new slots (`Engine::particles_changed`).
    classes_cover: Option<usize>,
    /// Contact history waiting for its slots (there are none meanwhile): attached
    /// by the next rebuild.
    pending: Option<PendingHistory>,
    /// Per share, the forces it owes to earlier shares this step.
    owed: Vec<Vec<Owed>>,
    /// The wall candidates as slot bodies (workspace of `rebuild`).
    wall_bodies_scratch: Vec<(u32, u32)>,
    /// The positions of the slots a removal drops from one table (its workspace).
    gone_slots: Vec<usize>,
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

/// A slot table's arrays over a range of slots, written by index by a merge (the
/// arrays of the way its coefficients are not kept are empty).
struct SlotsOut<'a, K> {
    body: &'a mut [(u32, u32)],
    key: &'a mut [K],
    touching: &'a mut [bool],
    class_terms: &'a [SlotCoefficients],
    class_pair: &'a mut [u8],
    frictionless: &'a mut [bool],
    normal: &'a mut [NormalTerms],
    coefficients: &'a mut [ContactCoefficients],
    history: &'a mut [ContactHistory],
}

/// `v[..k]` and `v[k..]`, or two empty slices for an empty `v`.
fn split_or_empty<T>(v: &mut [T], k: usize) -> (&mut [T], &mut [T]) {
    if v.is_empty() {
        v.split_at_mut(0)
    } else {
        v.split_at_mut(k)
    }
}

impl<'a, K> SlotsOut<'a, K> {
    /// Slots `..k` and `k..`.
    fn split_at(self, k: usize) -> (Self, Self) {
        let (body, body_b) = self.body.split_at_mut(k);
        let (key, key_b) = self.key.split_at_mut(k);
        let (touching, touching_b) = self.touching.split_at_mut(k);
        let (class_pair, class_pair_b) = split_or_empty(self.class_pair, k);
        let (frictionless, frictionless_b) = split_or_empty(self.frictionless, k);
        let (normal, normal_b) = split_or_empty(self.normal, k);
        let (coefficients, coefficients_b) = split_or_empty(self.coefficients, k);
        let (history, history_b) = self.history.split_at_mut(k);
        (
            SlotsOut {
                body,
                key,
                touching,
                class_terms: self.class_terms,
                class_pair,
                frictionless,
                normal,
                coefficients,
                history,
            },
            SlotsOut {
                body: body_b,
                key: key_b,
                touching: touching_b,
                class_terms: self.class_terms,
                class_pair: class_pair_b,
                frictionless: frictionless_b,
                normal: normal_b,
                coefficients: coefficients_b,
                history: history_b,
            },
        )
    }

    /// Slot k's coefficients: `class()` (its class pair) when kept per class, else
    /// `own()`; whether it is frictionless.
    #[inline]
    fn set_terms(
        &mut self,
        k: usize,
        class: impl FnOnce() -> u8,
        own: impl FnOnce() -> SlotCoefficients,
    ) -> bool {
        if self.class_terms.is_empty() {
            let c = own();
            self.frictionless[k] = c.frictionless;
            self.normal[k] = c.normal;
            if !c.frictionless {
                self.coefficients[k] = c.all;
            }
            c.frictionless
        } else {
            let class = class();
            self.class_pair[k] = class;
            self.class_terms[class as usize].frictionless
        }
    }
}

impl<K: Copy + Default> SlotTable<K> {
    /// All slots, `n` of them, for a merge to write by index (entries past the old
    /// length start as defaults).
    fn resized(&mut self, n: usize) -> SlotsOut<'_, K> {
        self.body.resize(n, (0, 0));
        self.key.resize(n, K::default());
        self.touching.resize(n, false);
        if self.per_class() {
            self.class_pair.resize(n, 0);
        } else {
            self.frictionless.resize(n, false);
            self.normal.resize(n, NormalTerms::default());
            self.coefficients.resize(n, ContactCoefficients::default());
        }
        self.history.resize(n, ContactHistory::default());
        SlotsOut {
            body: &mut self.body,
            key: &mut self.key,
            touching: &mut self.touching,
            class_terms: &self.class_terms,
            class_pair: &mut self.class_pair,
            frictionless: &mut self.frictionless,
            normal: &mut self.normal,
            coefficients: &mut self.coefficients,
            history: &mut self.history,
        }
    }

    /// Slot k's own coefficients (from its class pair when kept per class).
    fn own_terms(&self, k: usize) -> SlotCoefficients {
        if self.per_class() {
            self.class_terms[self.class_pair[k] as usize]
        } else {
            SlotCoefficients {
                all: self.coefficients[k],
                normal: self.normal[k],
                frictionless: self.frictionless[k],
            }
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
    rule: &MergeRule<
        impl Fn((u32, u32)) -> u64 + Sync,
        impl Fn((u32, u32)) -> K + Sync,
        impl Fn((u32, u32)) -> SlotCoefficients + Sync,
        impl Fn((u32, u32)) -> u8 + Sync,
    >,
) {
    let out = out.resized(bodies.len());
    if rayon::current_num_threads() < 2 || bodies.len() < 4 * super::shares::MIN_CHUNK {
        merge_range::<K>(old, 0, bodies, out, rule);
        return;
    }
    let mid = bodies.len() / 2;
    let old_mid = old
        .body
        .partition_point(|&b| (rule.order)(b) < (rule.order)(bodies[mid]));
    let (first, second) = out.split_at(mid);
    rayon::join(
        || merge_range::<K>(old, 0, &bodies[..mid], first, rule),
        || merge_range::<K>(old, old_mid, &bodies[mid..], second, rule),
    );
}

/// What a merge needs of a slot from its bodies: its rank in the key order, its
/// key, fresh coefficients of its own, its class pair.
struct MergeRule<O, K, F, C> {
    order: O,
    key: K,
    fresh: F,
    class: C,
}

/// One stretch of [`merge_slots_by_body`]: `bodies` into `out` (as long), the old
/// slots searched from `o`, the first whose order is not below `bodies[0]`'s.
fn merge_range<K: Copy + Default>(
    old: &SlotTable<K>,
    mut o: usize,
    bodies: &[(u32, u32)],
    mut out: SlotsOut<'_, K>,
    rule: &MergeRule<
        impl Fn((u32, u32)) -> u64,
        impl Fn((u32, u32)) -> K,
        impl Fn((u32, u32)) -> SlotCoefficients,
        impl Fn((u32, u32)) -> u8,
    >,
) {
    // Both tables per class: a stretch of kept slots is copied as a whole (the same
    // values slot by slot would write). After a re-listing nearly all slots are kept.
    let per_class = old.per_class() && !out.class_terms.is_empty();
    // Only a slot with friction has history to keep; with frictionless class pairs
    // alone (free bubbles among fixed grains) a stretch copies none.
    let any_friction = out.class_terms.iter().any(|c| !c.frictionless);
    let mut k = 0;
    while k < bodies.len() {
        let b = bodies[k];
        let rank = (rule.order)(b);
        while o < old.len() && (rule.order)(old.body[o]) < rank {
            o += 1;
        }
        if per_class && o < old.len() && old.body[o] == b {
            let run = bodies[k..]
                .iter()
                .zip(&old.body[o..])
                .take_while(|(new, kept)| new == kept)
                .count();
            let (new, kept) = (k..k + run, o..o + run);
            out.body[new.clone()].copy_from_slice(&old.body[kept.clone()]);
            out.key[new.clone()].copy_from_slice(&old.key[kept.clone()]);
            out.touching[new.clone()].copy_from_slice(&old.touching[kept.clone()]);
            out.class_pair[new.clone()].copy_from_slice(&old.class_pair[kept.clone()]);
            if any_friction {
                for (n, c) in new.zip(kept) {
                    if !out.class_terms[out.class_pair[n] as usize].frictionless {
                        out.history[n] = old.history[c];
                    }
                }
            }
            (k, o) = (k + run, o + run);
            continue;
        }
        out.body[k] = b;
        if o < old.len() && old.body[o] == b {
            out.key[k] = old.key[o];
            out.touching[k] = old.touching[o];
            // A kept slot keeps its coefficients (its own, or its class's: the same values).
            // Here the tables keep them different ways (both per class took the stretch above).
            if !out.set_terms(k, || (rule.class)(b), || old.own_terms(o)) {
                out.history[k] = old.history[o];
            }
            o += 1;
        } else {
            out.key[k] = (rule.key)(b);
            out.touching[k] = false;
            out.set_terms(k, || (rule.class)(b), || (rule.fresh)(b));
            out.history[k] = ContactHistory::default();
        }
        k += 1;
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
        let body = |i: u32| Body::of(p, i as usize);
        let pairs = MergeRule {
            order: |(i, j): (u32, u32)| ((j as u64) << 32) | i as u64,
            key: |(i, j): (u32, u32)| [p.id[j as usize], p.id[i as usize]],
            fresh: |(i, j): (u32, u32)| {
                SlotCoefficients::of::<L>(pair_coefficients::<L>(body(i), body(j), scene))
            },
            class: |b| pair_class(p, b),
        };
        let walls = MergeRule {
            order: |(i, w): (u32, u32)| ((i as u64) << 32) | w as u64,
            key: |(i, w): (u32, u32)| (p.id[i as usize], w as u16),
            fresh: |(i, _): (u32, u32)| SlotCoefficients::of::<L>(wall_coefficients::<L>(body(i), scene)),
            class: |b| wall_class(p, b),
        };
        self.wall_bodies_scratch.clear();
        self.wall_bodies_scratch
            .extend(list.wall_pairs.iter().map(|&(i, w)| (i, w as u32)));
        std::mem::swap(&mut self.pairs, &mut self.spare_pairs);
        std::mem::swap(&mut self.walls, &mut self.spare_walls);
        // Per class when the particles allow it (a scan of them all, once).
        if self.classes_cover != Some(p.len()) {
            self.classes = ClassTable::of::<L>(p, scene);
            self.classes_cover = Some(p.len());
        }
        self.pairs.keep_terms(self.classes.as_ref().map(|c| &c.pair[..]));
        self.walls.keep_terms(self.classes.as_ref().map(|c| &c.wall[..]));
        merge_slots_by_body(&self.spare_pairs, &mut self.pairs, &list.pairs, &pairs);
        merge_slots_by_body(
            &self.spare_walls,
            &mut self.walls,
            &self.wall_bodies_scratch,
            &walls,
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
        // The new particle (the last) joins its class, or ends keeping coefficients per
        // class; the tables copy the class entries only when they change (not at every
        // injected bubble).
        self.classes_cover = self.classes_cover.filter(|&n| n + 1 == p.len()).map(|n| n + 1);
        if let Some(classes) = &mut self.classes {
            match classes.admit::<L>(Body::of(p, p.len() - 1), scene) {
                Admitted::Member => {}
                Admitted::FirstMember => {
                    self.pairs.keep_class_terms(&classes.pair);
                    self.walls.keep_class_terms(&classes.wall);
                }
                Admitted::Unlike => {
                    self.classes = None;
                    self.pairs.keep_own_terms();
                    self.walls.keep_own_terms();
                }
            }
        }
        let per_class = self.classes.is_some();
        let body = |i: u32| Body::of(p, i as usize);
        for &(i, j) in &list.pairs[pairs_from..] {
            let key = [p.id[j as usize], p.id[i as usize]];
            let terms = if per_class {
                NewTerms::Class(pair_class(p, (i, j)))
            } else {
                NewTerms::Own(SlotCoefficients::of::<L>(pair_coefficients::<L>(
                    body(i),
                    body(j),
                    scene,
                )))
            };
            self.pairs
                .push((i, j), key, false, terms, ContactHistory::default());
        }
        for &(i, w) in &list.wall_pairs[walls_from..] {
            let key = (p.id[i as usize], w);
            let terms = if per_class {
                NewTerms::Class(wall_class(p, (i, w as u32)))
            } else {
                NewTerms::Own(SlotCoefficients::of::<L>(wall_coefficients::<L>(body(i), scene)))
            };
            self.walls
                .push((i, w as u32), key, false, terms, ContactHistory::default());
        }
    }

    /// Drops the slots of removed particles and renumbers the rest (see
    /// `NeighbourList::remove`); history stays with its slot.
    pub fn remove(&mut self, removal: &Removal) {
        debug_assert!(
            self.pending.is_none(),
            "lists removed from before the slots were made"
        );
        // Pairs sorted by j, walls by particle.
        let gone = &mut self.gone_slots;
        self.pairs.remove(
            removal,
            |&(_, j)| j,
            |&(i, j)| !removal.kept(i) || !removal.kept(j),
            |(i, j)| (*i, *j) = (removal.renumbered(*i), removal.renumbered(*j)),
            gone,
        );
        self.walls.remove(
            removal,
            |&(i, _)| i,
            |&(i, _)| !removal.kept(i),
            |(i, _)| *i = removal.renumbered(*i),
            gone,
        );
        self.classes_cover = self
            .classes_cover
            .filter(|&n| n == removal.keep.len())
            .map(|n| n - removal.gone.len());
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
        let kept = KeptSums {
            torque: self.moving_may_spin(scene),
            magnitude: with_magnitudes,
        };
        let sums = sums.disjoint();
        let (body, terms, history, touching) = self.pairs.lend();
        let (history, touching, owed) = (
            Disjoint::new(history),
            Disjoint::new(touching),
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
            own.zero(kept);
            owed.clear();
            // Zipped, not indexed: the share's slot arrays are walked without a bounds
            // check per array and slot.
            let slot_arrays = body[slots.clone()]
                .iter()
                .zip(history.iter_mut())
                .zip(touching.iter_mut());
            with_slot_terms!(terms, terms => {
                for (((&pair, history), touching), slot) in slot_arrays.zip(slots) {
                    let Some(f) = pair_force::<L>(p, pair, || terms.at(slot), history, touching, dt_s) else {
                        continue;
                    };
                    let (i, j) = (pair.0 as usize, pair.1 as usize);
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
        });
        let (body, terms, history, touching) = self.walls.lend();
        let (history, touching, owed) = (Disjoint::new(history), Disjoint::new(touching), &self.owed);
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
            let slot_arrays = body[slots.clone()]
                .iter()
                .zip(history.iter_mut())
                .zip(touching.iter_mut());
            with_slot_terms!(terms, terms => {
                for (((&wall_pair, history), touching), slot) in slot_arrays.zip(slots) {
                    let Some(f) = wall_force::<L>(
                        p,
                        &scene.walls,
                        wall_pair,
                        || terms.at(slot),
                        history,
                        touching,
                        dt_s,
                    ) else {
                        continue;
                    };
                    own.add(
                        wall_pair.0 as usize,
                        f.force_on_i_n,
                        f.torque_on_i_n_m,
                        magnitude(&f),
                    );
                }
            });
        });
    }

    /// Whether a moving particle may spin (`Scene::can_spin` of its kind): known
    /// from the class table's members, else assumed.
    fn moving_may_spin(&self, scene: &Scene) -> bool {
        let Some(classes) = &self.classes else {
            return true;
        };
        [ParticleKind::Soil, ParticleKind::Bubble]
            .into_iter()
            .any(|kind| classes.like[class_of(kind, false)].is_some() && scene.contacts.can_spin(kind))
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
                    let h = history(pairs.is_frictionless(k), &pairs.history[k]);
                    ([pairs.key[k][1], pairs.key[k][0]], h)
                })
                .collect(),
            walls: walls
                .touching_slots()
                .map(|k| (walls.key[k], history(walls.is_frictionless(k), &walls.history[k])))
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

/// The coefficient arrays of a slot table, read by the step: per class pair or per
/// slot (see [`SlotTable`]).
#[derive(Clone, Copy)]
enum SlotTerms<'a> {
    PerClass(PerClassTerms<'a>),
    PerSlot(PerSlotTerms<'a>),
}

impl<'a> SlotTerms<'a> {
    /// A table's arrays (by field, so that its history can be lent meanwhile).
    fn new(
        class_terms: &'a [SlotCoefficients],
        class_pair: &'a [u8],
        frictionless: &'a [bool],
        normal: &'a [NormalTerms],
        coefficients: &'a [ContactCoefficients],
    ) -> Self {
        if class_terms.is_empty() {
            SlotTerms::PerSlot(PerSlotTerms {
                frictionless,
                normal,
                coefficients,
            })
        } else {
            SlotTerms::PerClass(PerClassTerms {
                class_pair,
                class_terms,
            })
        }
    }

    /// Slot k's terms, whichever the way (the step matches the way once instead).
    #[cfg(test)]
    fn at(&self, k: usize) -> Terms<'a> {
        with_slot_terms!(self, terms => terms.at(k))
    }
}

/// Terms kept per class pair.
#[derive(Clone, Copy)]
struct PerClassTerms<'a> {
    class_pair: &'a [u8],
    class_terms: &'a [SlotCoefficients],
}

impl<'a> PerClassTerms<'a> {
    /// Slot k's terms (its whole coefficients are read only if it has friction).
    #[inline]
    fn at(&self, k: usize) -> Terms<'a> {
        let c = &self.class_terms[self.class_pair[k] as usize];
        Terms {
            frictionless: c.frictionless,
            normal: &c.normal,
            coefficients: &c.all,
        }
    }
}

/// Terms kept per slot.
#[derive(Clone, Copy)]
struct PerSlotTerms<'a> {
    frictionless: &'a [bool],
    normal: &'a [NormalTerms],
    coefficients: &'a [ContactCoefficients],
}

impl<'a> PerSlotTerms<'a> {
    /// Slot k's terms (as [`PerClassTerms::at`]).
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
/// else the force on both bodies. `terms` is called only for a touching pair (most
/// candidates are apart, and their class lookup was 2.5 % of a crowded step).
// Always: the step compiles its passes once per way of keeping terms
// (`with_slot_terms!`), and each copy must inline the law as one pass did.
#[inline(always)]
fn pair_force<'t, L: ContactLaw>(
    p: &Particles,
    (i, j): (u32, u32),
    terms: impl FnOnce() -> Terms<'t>,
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
    let terms = terms();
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
// Always: the step compiles its passes once per way of keeping terms
// (`with_slot_terms!`), and each copy must inline the law as one pass did.
#[inline(always)]
fn wall_force<'t, L: ContactLaw>(
    p: &Particles,
    walls: &[Wall],
    (i, w): (u32, u32),
    terms: impl FnOnce() -> Terms<'t>,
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
    let terms = terms();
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
fn pair_coefficients<L: ContactLaw>(i: Body, j: Body, scene: &Scene) -> ContactCoefficients {
    let kind = ContactKind::between(i.kind, Some(j.kind));
    let mass_if_moving = |b: Body| (!b.fixed).then_some(b.mass_kg);
    // A fixed body acts as infinitely heavy: the contact mass is the moving one's.
    let (mi, mj) = match (mass_if_moving(i), mass_if_moving(j)) {
        (Some(mi), mj) => (mi, mj),
        (None, Some(mj)) => (mj, None),
        (None, None) => unreachable!("fixed–fixed pairs are never listed"),
    };
    L::coefficients(scene.contacts.get(kind), i.radius_m, Some(j.radius_m), mi, mj)
}

/// The coefficients of a new contact of particle i with a wall.
fn wall_coefficients<L: ContactLaw>(i: Body, scene: &Scene) -> ContactCoefficients {
    let kind = ContactKind::between(i.kind, None);
    L::coefficients(scene.contacts.get(kind), i.radius_m, None, i.mass_kg, None)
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
        let (body, terms, history, touching) = slots.pairs.lend();
        for k in 0..body.len() {
            let (i, j) = body[k];
            if let Some(s) = pair_force::<RollingResistanceLinear>(
                &p,
                (i, j),
                || terms.at(k),
                &mut history[k],
                &mut touching[k],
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
        let (body, terms, history, touching) = slots.walls.lend();
        for k in 0..body.len() {
            let (i, w) = body[k];
            if let Some(s) = wall_force::<RollingResistanceLinear>(
                &p,
                &scene.walls,
                (i, w),
                || terms.at(k),
                &mut history[k],
                &mut touching[k],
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
        let frictionless =
            |t: &SlotTable<[u64; 2]>| (0..t.len()).map(|k| t.is_frictionless(k)).collect::<Vec<_>>();
        let normal =
            |t: &SlotTable<[u64; 2]>| (0..t.len()).map(|k| t.own_terms(k).normal).collect::<Vec<_>>();
        assert_eq!((frictionless(x), normal(x)), (frictionless(y), normal(y)));
        assert!(frictionless(x).iter().any(|&f| f) && frictionless(x).iter().any(|&f| !f));
        for k in (0..x.len()).filter(|&k| !x.is_frictionless(k)) {
            assert_eq!(
                (x.own_terms(k).all, x.history[k]),
                (y.own_terms(k).all, y.history[k])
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
        let step = |slots: &mut ContactSlots, p: &Particles| step_bits(slots, p, &scene, 1);
        for _ in 0..3 {
            step(&mut slots, &p);
        }
        let (mut new_index, mut gone_at) = (Vec::new(), Vec::new());
        let n = p.len();
        // Many at once, then one alone, then two side by side.
        for keep in [
            (0..n).map(|i| i < 200 || i % 7 != 3).collect::<Vec<bool>>(),
            (0..n).map(|i| i != 250).collect(),
            (0..n).map(|i| i != 230 && i != 231).collect(),
        ] {
            let keep = &keep[..p.len()];
            let gone: Vec<u64> = (0..p.len()).filter(|&i| !keep[i]).map(|i| p.id[i]).collect();
            let before = slots.export();
            p.retain_mask(keep);
            let removal = Removal::new(keep, &mut new_index, &mut gone_at);
            assert!(list.remove(&removal));
            slots.remove(&removal);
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

    /// Lists the candidates of the particle last pushed to `p` and gives them slots,
    /// as `Engine::push_particle` does; returns how many pair candidates it got.
    fn append_last(
        p: &Particles,
        list: &mut NeighbourList,
        slots: &mut ContactSlots,
        scene: &Scene,
    ) -> usize {
        let (pairs_from, walls_from) = (list.pairs.len(), list.wall_pairs.len());
        assert!(list.append_last(p, &scene.walls, scene.skin_m));
        slots.append(list, pairs_from, walls_from, p, scene);
        list.pairs.len() - pairs_from
    }

    /// The force, torque and magnitude sums of `p` (bits; forces and torques of the
    /// moving particles) after `steps` steps of `slots`, on one thread.
    fn step_bits(slots: &mut ContactSlots, p: &Particles, scene: &Scene, steps: usize) -> Vec<u64> {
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
        for _ in 0..steps {
            slots.step(p, scene, 1e-6, &mut sums, true, &shares);
        }
        sums.force_n[p.fixed_prefix_len()..]
            .iter()
            .chain(&sums.torque_n_m[p.fixed_prefix_len()..])
            .flat_map(|x| [x.x.to_bits(), x.y.to_bits(), x.z.to_bits()])
            .chain(sums.magnitude_sum_n.iter().map(|m| m.to_bits()))
            .collect()
    }

    /// Coefficients kept per class pair give the bits of coefficients kept per
    /// slot: the crowd (every grain alike, every bubble alike) against the same
    /// crowd with one bubble of another radius far away from it, which makes the
    /// table keep every slot's own.
    #[test]
    fn coefficients_per_class_give_the_bits_of_coefficients_per_slot() {
        let config = Config::default();
        let scene = Scene::from_config(&config, 0.0, 0.001);
        let velocity = |rng: &mut rand_chacha::ChaCha8Rng| {
            Vec3::new(
                rng.random::<f64>() - 0.5,
                rng.random::<f64>() - 0.5,
                rng.random::<f64>() - 0.5,
            )
        };
        let (alike, _) = crowd(2000, 3, velocity);
        let mut unlike = alike.clone();
        let far = Vec3::new(0.0, 0.0, 0.5);
        unlike.push(10_000, ParticleKind::Bubble, 0.0012, 1e-6, far, Vec3::ZERO, false);
        let run = |p: &Particles| {
            let mut list = NeighbourList::default();
            list.rebuild(p, &scene.walls, scene.skin_m);
            let mut slots = ContactSlots::default();
            slots.rebuild(&list, p, &scene);
            let per_class = (slots.pairs.per_class(), slots.walls.per_class());
            let mut bits = step_bits(&mut slots, p, &scene, 3);
            // The far bubble's own entries (it touches nothing) are not compared.
            if p.len() > 2000 {
                let n = p.len() - p.fixed_prefix_len();
                let (f, rest) = bits.split_at(3 * n);
                let (t, m) = rest.split_at(3 * n);
                bits = [&f[..3 * n - 3], &t[..3 * n - 3], &m[..2000]].concat();
            }
            (per_class, bits)
        };
        let (a, b) = (run(&alike), run(&unlike));
        assert_eq!((a.0, b.0), ((true, true), (false, false)));
        assert!(a.1.iter().any(|&x| x != 0));
        assert_eq!(a.1, b.1);
    }

    /// A particle unlike its class appended between rebuilds turns the tables to
    /// coefficients per slot, with the bits a rebuild gives.
    #[test]
    fn an_unlike_particle_appended_keeps_the_bits_of_a_rebuild() {
        let config = Config::default();
        let scene = Scene::from_config(&config, 0.0, 0.001);
        let (mut p, _) = crowd(1500, 4, |_| Vec3::new(0.0, 0.0, 0.1));
        let mut list = NeighbourList::default();
        list.rebuild(&p, &scene.walls, scene.skin_m);
        let mut slots = ContactSlots::default();
        slots.rebuild(&list, &p, &scene);
        step_bits(&mut slots, &p, &scene, 2);
        assert!(slots.pairs.per_class());
        let beside = p.position_m[300] + Vec3::new(0.0015, 0.0, 0.0);
        p.push(
            5000,
            ParticleKind::Bubble,
            0.0013,
            2e-6,
            beside,
            Vec3::ZERO,
            false,
        );
        let candidates = append_last(&p, &mut list, &mut slots, &scene);
        assert!(candidates > 0, "the new bubble has candidates");
        assert!(!slots.pairs.per_class() && !slots.walls.per_class());
        let mut fresh = ContactSlots::from_history(slots.export());
        fresh.rebuild(&list, &p, &scene);
        assert!(!fresh.pairs.per_class());
        assert_eq!(
            step_bits(&mut slots, &p, &scene, 2),
            step_bits(&mut fresh, &p, &scene, 2)
        );
    }

    /// The first bubble appended to a bed of fixed grains adds its class's entries
    /// to the tables, a second bubble uses them: both keep coefficients per class,
    /// with the bits a rebuild gives.
    #[test]
    fn bubbles_appended_to_a_bed_extend_its_class_table() {
        let config = Config::default();
        let scene = Scene::from_config(&config, 0.0, 0.001);
        let (mut p, _) = crowd(200, 5, |_| Vec3::ZERO);
        let mut list = NeighbourList::default();
        list.rebuild(&p, &scene.walls, scene.skin_m);
        let mut slots = ContactSlots::default();
        slots.rebuild(&list, &p, &scene);
        for (id, grain) in [(5000, 17), (5001, 18)] {
            let beside = p.position_m[grain] + Vec3::new(0.0045, 0.0, 0.0);
            let v = Vec3::new(0.0, 0.0, 0.1);
            p.push(id, ParticleKind::Bubble, 0.001, 1e-6, beside, v, false);
            let candidates = append_last(&p, &mut list, &mut slots, &scene);
            assert!(candidates > 0, "bubble {id} has candidates");
            assert!(slots.pairs.per_class() && slots.walls.per_class());
        }
        let mut fresh = ContactSlots::from_history(slots.export());
        fresh.rebuild(&list, &p, &scene);
        let bits = step_bits(&mut slots, &p, &scene, 2);
        assert!(bits.iter().any(|&x| x != 0), "the bubbles touch grains");
        assert_eq!(bits, step_bits(&mut fresh, &p, &scene, 2));
    }

    /// The class table is found once per set of slots and followed through appends
    /// and removals: a bubble unlike the others turns the slots to coefficients of
    /// their own, and they stay so after it is removed (a rescan would find the classes
    /// alike again), until a particle comes that the slots did not see appended; every
    /// way gives the bits of slots made afresh.
    #[test]
    fn the_class_table_follows_appends_and_removals_between_rebuilds() {
        let config = Config::default();
        let scene = Scene::from_config(&config, 0.0, 0.001);
        let (mut p, _) = crowd(400, 8, |rng| {
            Vec3::new(rng.random(), rng.random(), rng.random()) * 0.05
        });
        let mut list = NeighbourList::default();
        list.rebuild(&p, &scene.walls, scene.skin_m);
        let mut slots = ContactSlots::default();
        slots.rebuild(&list, &p, &scene);
        assert!(slots.classes.is_some());
        let same_as_fresh = |slots: &mut ContactSlots, list: &NeighbourList, p: &Particles| {
            let mut fresh = ContactSlots::from_history(slots.export());
            fresh.rebuild(list, p, &scene);
            let bits = step_bits(slots, p, &scene, 2);
            assert!(bits.iter().any(|&x| x != 0), "contacts act");
            assert_eq!(bits, step_bits(&mut fresh, p, &scene, 2));
        };
        let beside = p.position_m[250] + Vec3::new(0.0025, 0.0, 0.0);
        p.push(
            7000,
            ParticleKind::Bubble,
            0.0015,
            1e-6,
            beside,
            Vec3::ZERO,
            false,
        );
        append_last(&p, &mut list, &mut slots, &scene);
        assert!(slots.classes.is_none() && !slots.pairs.per_class());
        list.rebuild(&p, &scene.walls, scene.skin_m);
        slots.rebuild(&list, &p, &scene);
        assert!(slots.classes.is_none(), "the rebuild does not rescan");
        same_as_fresh(&mut slots, &list, &p);
        let keep: Vec<bool> = (0..p.len()).map(|i| i + 1 < p.len()).collect();
        let (mut new_index, mut gone_at) = (Vec::new(), Vec::new());
        let removal = Removal::new(&keep, &mut new_index, &mut gone_at);
        assert!(list.remove(&removal));
        slots.remove(&removal);
        p.retain_mask(&keep);
        list.rebuild(&p, &scene.walls, scene.skin_m);
        slots.rebuild(&list, &p, &scene);
        assert!(slots.classes.is_none() && !slots.pairs.per_class());
        same_as_fresh(&mut slots, &list, &p);
        // A bubble added while the slots did not see it (no `append`, as with stale
        // lists): the next rebuild looks at the particles again, all alike now.
        let beside = p.position_m[260] + Vec3::new(0.0, 0.0021, 0.0);
        p.push(7001, ParticleKind::Bubble, 0.001, 1e-6, beside, Vec3::ZERO, false);
        list.rebuild(&p, &scene.walls, scene.skin_m);
        slots.rebuild(&list, &p, &scene);
        assert!(slots.classes.is_some() && slots.pairs.per_class(), "found again");
        same_as_fresh(&mut slots, &list, &p);
    }

    /// The torque sums are kept exactly when a moving particle may spin: bubbles
    /// with friction, or a moving grain among frictionless bubbles (soil–soil
    /// friction); not for frictionless bubbles among fixed grains.
    #[test]
    fn torque_sums_are_kept_when_a_moving_particle_may_spin() {
        let mut frictionless = Config::default();
        for c in [
            &mut frictionless.contacts.bubble_bubble,
            &mut frictionless.contacts.soil_bubble,
            &mut frictionless.contacts.bubble_wall,
        ] {
            (c.friction, c.rolling_friction) = (0.0, 0.0);
        }
        let may_spin = |config: &Config, p: &Particles| {
            let scene = Scene::from_config(config, 0.0, 0.001);
            let mut list = NeighbourList::default();
            list.rebuild(p, &scene.walls, scene.skin_m);
            let mut slots = ContactSlots::default();
            slots.rebuild(&list, p, &scene);
            slots.moving_may_spin(&scene)
        };
        let (bubbles, _) = crowd(300, 6, |_| Vec3::ZERO);
        let mut with_grain = bubbles.clone();
        let at = Vec3::new(0.0, 0.0, 0.02);
        with_grain.push(9000, ParticleKind::Soil, 0.004, 1e-3, at, Vec3::ZERO, false);
        assert!(may_spin(&Config::default(), &bubbles));
        assert!(!may_spin(&frictionless, &bubbles));
        assert!(may_spin(&frictionless, &with_grain));
    }
}
