//! The time-step loop shared by every dynamic stage.
//!
//! Owns the order of the phases of one step (neighbour lists → contact forces →
//! integration → stability check), the neighbour search (`neighbour`: grids,
//! lists, re-listing), the per-pair contact slots, and the persistent
//! state (`State`, contact history) kept apart from the workspace (neighbour lists,
//! force buffers), which is rebuilt after a restore.
//!
//! Parallelism: the moving particles and their contact slots are split into fixed
//! shares, one per thread, kept by the same thread in every phase (`shares`).
//! Determinism: every particle adds its contact forces in slot order, as one serial
//! sweep would, and per-particle updates are independent. So the result is the
//! same, bit for bit, for any thread count, and a run restored from a checkpoint
//! continues exactly as if uninterrupted.

mod contacts;
mod integrate;
mod neighbour;
mod shares;
mod timestep;

pub use contacts::ContactState;
pub use shares::set_min_share_work;
pub use timestep::{
    choose_time_step_s, contact_critical_time_step_s, critical_time_step_s, stable_step_limit_s,
    TimeStepError,
};

use crate::particles::Particles;
use crate::scene::Scene;
use contacts::ContactSlots;
use neighbour::{NeighbourList, Refresh};
use shares::Shares;
use std::time::{Duration, Instant};

/// The persistent state of a run: what a checkpoint must hold to continue exactly.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct State {
    /// All particles.
    pub particles: Particles,
    /// Steps taken since the start of the stage.
    pub step: u64,
    /// Simulated time since the start of the stage, s (= step × dt).
    pub time_s: f64,
    /// Time step, s.
    pub dt_s: f64,
}

/// Wall-clock time spent in each phase of the step.
#[derive(Clone, Copy, Debug, Default)]
pub struct PhaseTimers {
    /// Neighbour-list checks and rebuilds.
    pub neighbour: Duration,
    /// Contact detection and force law.
    pub contacts: Duration,
    /// Body forces and integration.
    pub integration: Duration,
    /// Full rebuilds of the neighbour lists.
    pub neighbour_builds: u64,
    /// Re-listings of a few fast particles instead of a rebuild.
    pub neighbour_relists: u64,
    /// Candidate particle pairs in the lists when the timers were read.
    pub candidate_pairs: usize,
    /// Of those, the ones touching.
    pub touching_pairs: usize,
    /// Most shares (threads at work) in one step.
    pub most_shares: usize,
    /// The neighbour lists' (adapted) Verlet skin when the timers were read, m.
    pub skin_m: f64,
}

/// A run that went unstable: which step, which particle, and what was seen.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error(
    "numerical instability at step {step} (t = {time_s:.6e} s): particle {particle_id} ({kind}) {what}; \
     likely cause: the time step ({dt_s:.3e} s) is too large for the contact stiffness, or particles \
     started with deep overlaps"
)]
pub struct Instability {
    /// Step at which it was detected.
    pub step: u64,
    /// Simulated time, s.
    pub time_s: f64,
    /// Time step, s.
    pub dt_s: f64,
    /// Id of the first offending particle.
    pub particle_id: u64,
    /// Its kind.
    pub kind: &'static str,
    /// What went wrong.
    pub what: String,
}

/// Mechanical equilibrium measure of the moving particles (MODEL.md §4,
/// PFC "ratio-average"): mean |net force| / mean |applied force|, where the
/// applied force of a particle is the sum of the magnitudes of its contact forces,
/// of gravity plus buoyancy, and of the drag force.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ForceBalance {
    /// Mean magnitude of the net (unbalanced) force on moving particles, N.
    pub mean_unbalanced_n: f64,
    /// Mean of the summed magnitudes of applied forces, N.
    pub mean_applied_n: f64,
}

impl ForceBalance {
    /// The ratio; zero when nothing moves or nothing acts.
    pub fn ratio(&self) -> f64 {
        if self.mean_applied_n > 0.0 {
            self.mean_unbalanced_n / self.mean_applied_n
        } else {
            0.0
        }
    }
}

/// The particles one removal drops, and where the others go.
pub(crate) struct Removal<'a> {
    /// Per particle before the removal: whether it stays.
    keep: &'a [bool],
    /// Per particle before the removal: its index after it (for those that stay).
    new_index: &'a [u32],
    /// The indices removed, ascending.
    gone: &'a [usize],
}

impl<'a> Removal<'a> {
    /// The removal of the particles with `keep[i] == false`, its numbering worked
    /// out in the workspaces `new_index` and `gone`.
    pub(crate) fn new(keep: &'a [bool], new_index: &'a mut Vec<u32>, gone: &'a mut Vec<usize>) -> Self {
        let mut next = 0u32;
        new_index.clear();
        new_index.extend(keep.iter().map(|&k| {
            let i = next;
            next += k as u32;
            i
        }));
        gone.clear();
        crate::particles::positions_gone(keep, 0, |&k| !k, gone);
        Removal {
            keep,
            new_index,
            gone,
        }
    }

    #[inline]
    fn kept(&self, i: u32) -> bool {
        self.keep[i as usize]
    }

    #[inline]
    fn renumbered(&self, i: u32) -> u32 {
        self.new_index[i as usize]
    }

    /// The lowest index removed: every index below it keeps its number.
    fn first(&self) -> u32 {
        self.gone.first().map_or(self.keep.len(), |&i| i) as u32
    }

    /// Drops from `v`, sorted by each entry's highest particle index (`highest`), the
    /// entries that name a removed particle (`is_gone`), and renumbers the others
    /// (`renumber`). The entries whose highest index is below the first removed one
    /// keep their places and numbers and are not visited. The positions dropped (in
    /// `v` as it was) are left in `gone`, for arrays kept beside `v`.
    fn drop_sorted<T: Copy>(
        &self,
        v: &mut Vec<T>,
        highest: impl Fn(&T) -> u32,
        is_gone: impl Fn(&T) -> bool,
        renumber: impl Fn(&mut T),
        gone: &mut Vec<usize>,
    ) {
        let first = self.first();
        let from = v.partition_point(|e| highest(e) < first);
        gone.clear();
        crate::particles::positions_gone(&v[from..], from, is_gone, gone);
        crate::particles::drop_at(v, gone);
        v[from..].iter_mut().for_each(renumber);
    }
}

/// The engine: scene, persistent state and workspace.
pub struct Engine {
    /// What is simulated.
    pub scene: Scene,
    /// The persistent state. Change its particles between steps only through the
    /// engine (`push_particle`, `remove_particles`), or call `particles_changed`
    /// after: the next step's neighbour check trusts the displacements the last
    /// step's integration measured.
    pub state: State,
    neighbours: NeighbourList,
    slots: ContactSlots,
    shares: Shares,
    work: integrate::Workspace,
    /// Index of each particle after a removal, and the indices removed (workspace
    /// of `remove_particles`).
    new_index: Vec<u32>,
    gone: Vec<usize>,
    /// The two largest squared displacements from the neighbour lists' reference
    /// positions, found by the last step's integration (bounds of them after an
    /// injection or a removal); `None` once the particles or the lists were changed
    /// otherwise outside a step (the check then measures them).
    top_displacement_sq: Option<[f64; 2]>,
    /// Time spent per phase so far.
    pub timers: PhaseTimers,
}

impl Engine {
    /// An engine continuing from `state` with the given contact history.
    pub fn new(scene: Scene, state: State, history: ContactState) -> Self {
        Engine {
            scene,
            state,
            neighbours: NeighbourList::default(),
            slots: ContactSlots::from_history(history),
            shares: Shares::default(),
            work: integrate::Workspace::default(),
            new_index: Vec::new(),
            gone: Vec::new(),
            top_displacement_sq: None,
            timers: PhaseTimers::default(),
        }
    }

    /// Advances one step. `measure_balance` asks for the force balance of this step.
    pub fn step(&mut self, measure_balance: bool) -> Result<Option<ForceBalance>, Instability> {
        let t0 = Instant::now();
        match self.neighbours.refresh(
            &self.state.particles,
            &self.scene.walls,
            self.scene.skin_m,
            self.top_displacement_sq.take(),
        ) {
            Refresh::Kept => {}
            refreshed => {
                self.slots
                    .rebuild(&self.neighbours, &self.state.particles, &self.scene);
                match refreshed {
                    Refresh::Rebuilt => self.timers.neighbour_builds += 1,
                    _ => self.timers.neighbour_relists += 1,
                }
            }
        }
        let t1 = Instant::now();
        let p = &self.state.particles;
        let (pairs, walls) = (self.slots.pair_bodies(), self.slots.wall_bodies());
        self.shares.plan(
            p.fixed_prefix_len(),
            p.len(),
            pairs,
            walls,
            rayon::current_num_threads(),
        );
        self.work.resize(p.len());
        self.slots.step(
            p,
            &self.scene,
            self.state.dt_s,
            &mut self.work.contact,
            measure_balance,
            &self.shares,
        );
        let t2 = Instant::now();
        let integrate::Advanced {
            balance,
            unstable,
            top_displacement_sq,
        } = integrate::advance(
            &mut self.state,
            &self.scene,
            &mut self.work,
            measure_balance,
            &self.shares,
            self.neighbours.reference_positions(),
        );
        self.top_displacement_sq = top_displacement_sq;
        self.state.step += 1;
        self.state.time_s = self.state.step as f64 * self.state.dt_s;
        let t3 = Instant::now();
        self.timers.neighbour += t1 - t0;
        self.timers.contacts += t2 - t1;
        self.timers.integration += t3 - t2;
        self.timers.most_shares = self.timers.most_shares.max(self.shares.list().len());
        match unstable {
            Some(i) => Err(integrate::instability(&self.state, &self.scene, i)),
            None => Ok(balance),
        }
    }

    /// The contact history to checkpoint (touching contacts only).
    pub fn contact_state(&self) -> ContactState {
        self.slots.export()
    }

    /// Particle–particle contacts currently touching, per particle (coordination).
    pub fn contact_counts(&self) -> Vec<u32> {
        self.slots.touching_counts(&self.state.particles)
    }

    /// The phase timers so far, with the current candidate and touching pairs.
    pub fn profile(&self) -> PhaseTimers {
        let (candidate_pairs, touching_pairs) = self.slots.pair_counts();
        PhaseTimers {
            candidate_pairs,
            touching_pairs,
            skin_m: self.neighbours.skin_m(),
            ..self.timers
        }
    }

    /// Candidate particle pairs and particle–wall pairs in the current lists.
    pub fn candidate_counts(&self) -> (usize, usize) {
        (self.neighbours.pairs.len(), self.neighbours.wall_pairs.len())
    }

    /// Appends to `out` the moving particles whose surface comes within `reach_m` of
    /// the box `region`, found from the neighbour grid (not a scan of them all).
    pub fn moving_near(&self, region: &crate::math::Aabb, reach_m: f64, out: &mut Vec<usize>) {
        self.neighbours
            .moving_near(&self.state.particles, region, reach_m, out);
    }

    /// How many times the neighbour lists were built.
    pub fn neighbour_builds(&self) -> u64 {
        self.neighbours.builds
    }

    /// Appends a particle (its id above every other) and lists its candidate
    /// contacts without a full rebuild of the neighbour lists.
    #[allow(clippy::too_many_arguments, reason = "one argument per stored field")]
    pub fn push_particle(
        &mut self,
        id: u64,
        kind: crate::particles::ParticleKind,
        radius_m: f64,
        mass_kg: f64,
        position_m: crate::math::Vec3,
        velocity_m_s: crate::math::Vec3,
        fixed: bool,
    ) {
        // The last step's largest displacements stand: the new particle is listed
        // where it is, at displacement zero (and if it cannot be, the lists' length
        // no longer matches and the next step rebuilds them).
        self.state
            .particles
            .push(id, kind, radius_m, mass_kg, position_m, velocity_m_s, fixed);
        let (pairs_from, walls_from) = (self.neighbours.pairs.len(), self.neighbours.wall_pairs.len());
        if self
            .neighbours
            .append_last(&self.state.particles, &self.scene.walls, self.scene.skin_m)
        {
            self.slots.append(
                &self.neighbours,
                pairs_from,
                walls_from,
                &self.state.particles,
                &self.scene,
            );
        }
    }

    /// Removes the particles with `keep[i] == false`, keeping the neighbour lists
    /// and contact history of the others without a rebuild where possible.
    pub fn remove_particles(&mut self, keep: &[bool]) {
        // The last step's largest displacements still bound those of the particles
        // that stay (a removal can only lower them), so the next check needs no pass.
        let removal = Removal::new(keep, &mut self.new_index, &mut self.gone);
        self.state.particles.drop_at(removal.gone);
        if self.neighbours.remove(&removal) {
            self.slots.remove(&removal);
        } else {
            self.particles_changed();
        }
    }

    /// Replaces the scene (e.g. other contact coefficients for a new phase of a
    /// stage), keeping the particles and the contact history of touching pairs; the
    /// contact slots and neighbour lists are rebuilt for the new scene.
    pub fn set_scene(&mut self, scene: Scene) {
        self.scene = scene;
        self.particles_changed();
    }

    /// Tells the engine the particle set was changed in place (removal, or a change
    /// of parameters); contact history of surviving pairs is kept by id.
    pub fn particles_changed(&mut self) {
        self.top_displacement_sq = None;
        let history = self.slots.export();
        self.slots = ContactSlots::from_history(history);
        self.neighbours.invalidate();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::math::Vec3;
    use crate::particles::ParticleKind;
    use rand::{Rng, SeedableRng};

    /// Every touching pair of `engine`'s particles is among its candidates; returns
    /// how many there are.
    fn assert_touching_listed(engine: &Engine, when: &str) -> usize {
        let p = &engine.state.particles;
        let mut count = 0;
        for j in 0..p.len() {
            for i in 0..j {
                let touching = (p.position_m[j] - p.position_m[i]).norm() < p.radius_m[i] + p.radius_m[j];
                if touching && !(p.fixed[i] && p.fixed[j]) {
                    count += 1;
                    assert!(
                        engine.neighbours.pairs.contains(&(i as u32, j as u32)),
                        "{when}: touching pair ({i}, {j}) not listed"
                    );
                }
            }
        }
        count
    }

    /// An injection or a removal between steps keeps the last step's largest
    /// displacements as the next check's bound (no pass over every particle): the new
    /// particle sits at its reference, a removed one can only lower the maximum. Fast
    /// particles crossing a crowd then still have every contact listed, step by step.
    #[test]
    fn the_displacement_bound_survives_injection_and_removal() {
        let config = Config::default();
        let (r, dt) = (1e-3, 2e-6);
        let scene = Scene::from_config(&config, 0.0, r);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut particles = Particles::default();
        let mass = 1.2 * crate::physics::fluid::sphere_volume_m3(r);
        let at = |rng: &mut rand_chacha::ChaCha8Rng| {
            Vec3::new(
                rng.random_range(-0.01..0.01),
                rng.random_range(-0.01..0.01),
                rng.random_range(0.1..0.12),
            )
        };
        for id in 0..150 {
            let v = Vec3::new(
                rng.random_range(-5.0..5.0),
                rng.random_range(-5.0..5.0),
                rng.random_range(-5.0..5.0),
            );
            particles.push(id, ParticleKind::Bubble, r, mass, at(&mut rng), v, false);
        }
        let state = State {
            particles,
            step: 0,
            time_s: 0.0,
            dt_s: dt,
        };
        let mut engine = Engine::new(scene, state, ContactState::default());
        let (mut next_id, mut contacts) = (150, 0);
        for step in 0..300 {
            engine.step(false).expect("stable");
            contacts += assert_touching_listed(&engine, &format!("step {step}"));
            // One injection each step: the check after it must still see the others move.
            let v = Vec3::new(0.0, 0.0, 20.0);
            engine.push_particle(next_id, ParticleKind::Bubble, r, mass, at(&mut rng), v, false);
            next_id += 1;
            assert!(
                engine.top_displacement_sq.is_some(),
                "an injection keeps the bound"
            );
            if step % 7 == 0 {
                let n = engine.state.particles.len();
                let keep: Vec<bool> = (0..n).map(|i| i % 40 != step % 40).collect();
                engine.remove_particles(&keep);
            }
        }
        assert!(contacts > 300, "{contacts} contacts seen");
        assert!(engine.timers.neighbour_relists + engine.timers.neighbour_builds > 10);
    }
}
