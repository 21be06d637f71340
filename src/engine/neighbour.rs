//! Neighbour search: cell grids with a Verlet skin.
//!
//! Owns the candidate lists (particle pairs closer than R_i + R_j + skin, and
//! particle–wall candidates) and the rule for refreshing them: kept while the two
//! largest displacements since each particle was listed sum to at most the skin;
//! otherwise the few particles that moved more than a quarter of the skin are
//! re-listed alone (bubbles kicked out of a crowded nozzle, at tens of m/s, would force a
//! full rebuild every few steps), and only when there are many is everything
//! rebuilt. A re-listing searches the moving grid of the last rebuild: every
//! moving particle not re-listed or appended since is within a quarter skin of
//! where it was binned; the others ("loose") are checked one by one.
//!
//! The skin adapts to the motion (bounded below by the configured one): a rebuild
//! that comes fewer than `GROW_BELOW_STEPS` steps after the last one widens it, one
//! that comes after more than `SHRINK_ABOVE_STEPS` narrows it. Candidates that never
//! touch add a zero force, so the skin changes the work of a step, never its result.
//!
//! Fixed particles cost nothing they need not: they sit in a static grid built
//! once (again only if the fixed set changes), sized for the moving–fixed reach;
//! moving particles sit in their own grid sized for themselves (bubbles are ten
//! times smaller than grains); pairs of two fixed particles are never listed.
//!
//! Lists are sorted by (j, i) with i < j, the larger index first, so a particle
//! appended with the largest index adds its pairs at the end and the order stays
//! canonical. This is workspace: never checkpointed, rebuilt after a restore.

use super::shares::MIN_CHUNK;
use super::Removal;
use crate::math::{Aabb, Vec3};
use crate::particles::{drop_at, Particles};
use crate::scene::Wall;
use rayon::prelude::*;

/// Particles per parallel chunk when building lists.
const CHUNK: usize = 256;

/// Most particles re-listed alone. Each re-listing costs a merge of the lists (and
/// of the contact slots) whatever its size, and checks each re-listed particle
/// against the loose ones (free-flowing bubbles, 34,000 in the box: 256 left 73
/// rebuilds of 235 and halved the search time, 2048 bought no more while a slot
/// merge moved 146 bytes a slot; with 42 a re-listing is several times cheaper
/// than a rebuild's grid search, and 1024 takes the crowd at the nozzle;
/// BENCHMARKS.md).
const RELIST_LIMIT: usize = 1024;

/// Most loose particles (out of the moving grid's cells: re-listed or appended since
/// the last rebuild) before a rebuild: each re-listing checks them all.
const LOOSE_LIMIT: usize = 2048;

/// Re-listed particles per parallel chunk of a re-listing's search.
const RELIST_CHUNK: usize = 32;

/// Particles that moved more than this fraction of the skin are re-listed. Those
/// left may then drift a skin between them before the next re-listing (at half,
/// two just below it would trigger one every step).
const RELIST_FRACTION: f64 = 0.25;

/// A rebuild this few steps after the last widens the skin (by `SKIN_GROWTH`). Free
/// bubbles at several m/s in a 4.5 µs step left a skin of 0.4 R every 6 steps; at
/// about 20 steps a rebuild's grid search and a step's extra candidates cost about
/// the same (BENCHMARKS.md, "The adaptive skin").
const GROW_BELOW_STEPS: u32 = 20;

/// A rebuild this many steps after the last narrows the skin (down to the configured
/// one): four times the growth threshold, so that the skin does not oscillate.
const SHRINK_ABOVE_STEPS: u32 = 80;

/// Factor of one widening (its inverse narrows).
const SKIN_GROWTH: f64 = 1.25;

/// Widest skin, in configured skins: candidates grow as the cube of the reach, so the
/// lists' memory stays within a few times that of the configured skin.
const MAX_SKIN_FACTOR: f64 = 3.0;

/// What `NeighbourList::refresh` did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Refresh {
    /// The lists still hold every possible contact.
    Kept,
    /// The particles that moved more than a quarter of the skin were re-listed.
    Relisted,
    /// Everything was rebuilt.
    Rebuilt,
}

/// A uniform grid over a subset of particles, filled by counting sort.
#[derive(Debug, Default)]
struct CellGrid {
    origin_m: Vec3,
    cell_size_m: f64,
    dims: [usize; 3],
    /// `cell_start[c]..cell_start[c + 1]` indexes `cell_particles` for cell c.
    cell_start: Vec<u32>,
    cell_particles: Vec<u32>,
    particle_cell: Vec<u32>,
    fill: Vec<u32>,
}

impl CellGrid {
    fn cell_coords(&self, p: Vec3) -> [usize; 3] {
        let f = |k: usize| {
            // A float's cast to an integer truncates and saturates (negative and NaN
            // to 0), which is floor-then-clamp here without floor's library call
            // (1.2 % of a sparge step's instructions on the x86-64 baseline).
            let c = (p.axis(k) - self.origin_m.axis(k)) / self.cell_size_m;
            (c as usize).min(self.dims[k] - 1)
        };
        [f(0), f(1), f(2)]
    }

    fn linear(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }

    /// Bins the particles `members` (indices into `positions`).
    fn build(&mut self, positions: &[Vec3], members: &[u32], cell_size_m: f64) {
        let (mut lo, mut hi) = (
            Vec3::new(f64::MAX, f64::MAX, f64::MAX),
            Vec3::new(f64::MIN, f64::MIN, f64::MIN),
        );
        for &i in members {
            let p = positions[i as usize];
            lo = Vec3::new(lo.x.min(p.x), lo.y.min(p.y), lo.z.min(p.z));
            hi = Vec3::new(hi.x.max(p.x), hi.y.max(p.y), hi.z.max(p.z));
        }
        if members.is_empty() {
            (lo, hi) = (Vec3::ZERO, Vec3::ZERO);
        }
        self.origin_m = lo;
        // Cap the cell count so one far-away particle cannot blow up memory.
        let span = hi - lo;
        let mut size = cell_size_m;
        loop {
            let d = |s: f64| ((s / size).floor() as usize + 1).max(1);
            self.dims = [d(span.x), d(span.y), d(span.z)];
            if self.dims.iter().product::<usize>() <= 8 * members.len().max(1024) {
                break;
            }
            size *= 1.5;
        }
        self.cell_size_m = size;
        let n_cells = self.dims.iter().product::<usize>();
        self.cell_start.clear();
        self.cell_start.resize(n_cells + 1, 0);
        self.particle_cell.clear();
        for &i in members {
            let c = self.linear(self.cell_coords(positions[i as usize])) as u32;
            self.particle_cell.push(c);
            self.cell_start[c as usize + 1] += 1;
        }
        for c in 0..n_cells {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.cell_particles.clear();
        self.cell_particles.resize(members.len(), 0);
        self.fill.clear();
        self.fill.extend_from_slice(&self.cell_start[..n_cells]);
        for (&i, &c) in members.iter().zip(&self.particle_cell) {
            self.cell_particles[self.fill[c as usize] as usize] = i;
            self.fill[c as usize] += 1;
        }
    }

    /// Drops the members with `keep[i] == false` and renumbers the rest by
    /// `new_index` (their cells stay those of the build).
    fn remove(&mut self, keep: &[bool], new_index: &[u32]) {
        if self.cell_start.is_empty() {
            return;
        }
        let mut out = 0;
        let mut start = 0;
        for c in 0..self.cell_start.len() - 1 {
            let end = self.cell_start[c + 1] as usize;
            self.cell_start[c] = out as u32;
            for k in start..end {
                let i = self.cell_particles[k] as usize;
                if keep[i] {
                    self.cell_particles[out] = new_index[i];
                    out += 1;
                }
            }
            start = end;
        }
        *self.cell_start.last_mut().expect("one more start than cells") = out as u32;
        self.cell_particles.truncate(out);
    }

    /// Calls `f(j)` for every member binned in a cell that meets the box `lo..hi`.
    fn for_each_in_box(&self, lo: Vec3, hi: Vec3, mut f: impl FnMut(u32)) {
        if self.cell_particles.is_empty() {
            return;
        }
        let (a, b) = (self.cell_coords(lo), self.cell_coords(hi));
        for z in a[2]..=b[2] {
            for y in a[1]..=b[1] {
                let row = self.linear([0, y, z]);
                let (start, end) = (
                    self.cell_start[row + a[0]] as usize,
                    self.cell_start[row + b[0] + 1] as usize,
                );
                for &j in &self.cell_particles[start..end] {
                    f(j);
                }
            }
        }
    }

    /// Calls `f(j)` for every member in the cells within `reach_m` of `p`'s cell.
    fn for_each_near(&self, p: Vec3, reach_m: f64, mut f: impl FnMut(u32)) {
        if self.cell_particles.is_empty() {
            return;
        }
        let c = self.cell_coords(p);
        let w = (reach_m / self.cell_size_m).ceil().max(1.0) as usize;
        let range = |k: usize| c[k].saturating_sub(w)..=(c[k] + w).min(self.dims[k] - 1);
        for z in range(2) {
            for y in range(1) {
                let row = self.linear([0, y, z]);
                let (x0, x1) = (c[0].saturating_sub(w), (c[0] + w).min(self.dims[0] - 1));
                let (a, b) = (
                    self.cell_start[row + x0] as usize,
                    self.cell_start[row + x1 + 1] as usize,
                );
                for &j in &self.cell_particles[a..b] {
                    f(j);
                }
            }
        }
    }
}

/// Calls `f(j)` for the moving candidates of a query at `p`: each particle binned in
/// `grid`'s cells within `reach_m` of `p`'s and not loose, then every loose one
/// (`loose`, marked in `loose_mark`: re-listed or appended since the rebuild, so no
/// longer near where `grid` binned it). `reach_m` must cover the binned ones' drift.
fn for_each_moving_near(
    grid: &CellGrid,
    loose: &[u32],
    loose_mark: &[bool],
    p: Vec3,
    reach_m: f64,
    mut f: impl FnMut(u32),
) {
    grid.for_each_near(p, reach_m, |j| {
        if !loose_mark[j as usize] {
            f(j)
        }
    });
    for &j in loose {
        f(j);
    }
}

/// `out` = the elements of `old` that `keep` keeps and all of `new`, in the order of
/// `key`; both inputs sorted by it and no key in both. The kept runs between two new
/// elements are found by bisection: a re-listing adds a few thousand pairs to hundreds
/// of thousands, and a merge that compared every pair was 3 % of a crowded step.
fn merge_sorted<T: Copy, K: Ord>(
    old: &[T],
    keep: impl Fn(&T) -> bool,
    new: &[T],
    key: impl Fn(&T) -> K,
    out: &mut Vec<T>,
) {
    out.clear();
    out.reserve(old.len() + new.len());
    let mut rest = old;
    for n in new {
        let at = rest.partition_point(|o| key(o) < key(n));
        out.extend(rest[..at].iter().filter(|o| keep(o)));
        out.push(*n);
        rest = &rest[at..];
    }
    out.extend(rest.iter().filter(|o| keep(o)));
}

/// `top` (largest first) with `x` taken in. The result does not depend on the
/// order in which values are taken in (it keeps values, it sums nothing).
#[inline]
pub(super) fn two_largest([a, b]: [f64; 2], x: f64) -> [f64; 2] {
    if x > a {
        [x, a]
    } else if x > b {
        [a, x]
    } else {
        [a, b]
    }
}

/// Candidate contacts of one build, and what is needed to know when to rebuild.
#[derive(Debug, Default)]
pub struct NeighbourList {
    /// Particle pairs (i < j) closer than R_i + R_j + skin at the last build,
    /// sorted by (j, i).
    pub pairs: Vec<(u32, u32)>,
    /// Particle–wall candidates (particle index, wall index), sorted.
    pub wall_pairs: Vec<(u32, u16)>,
    reference_positions_m: Vec<Vec3>,
    moving_grid: CellGrid,
    static_grid: CellGrid,
    /// Ids of the fixed particles the static grid was built for.
    static_ids: Vec<u64>,
    moving: Vec<u32>,
    fixed: Vec<u32>,
    chunk_pairs: Vec<Vec<(u32, u32)>>,
    /// The skin the lists were built with, m (adapted, at least `min_skin_m`).
    skin_m: f64,
    /// The configured skin, m: the narrowest the adaptation goes.
    min_skin_m: f64,
    /// The skin the static grid's cells were sized for, m.
    static_skin_m: f64,
    /// Checks (`refresh` calls) since the last rebuild.
    steps_since_build: u32,
    /// Largest fixed radius at the last build, m.
    fixed_radius_max_m: f64,
    /// Largest radius in the moving grid (moving at the last build), m.
    moving_radius_max_m: f64,
    /// Moving particles whose reference position is not the one the moving grid
    /// binned them by (re-listed or appended since the last rebuild), and a mark
    /// per particle. The others are within a quarter skin of their cell's binning.
    loose: Vec<u32>,
    loose_mark: Vec<bool>,
    /// Workspace of a re-listing: the particles, a mark per particle, new pairs.
    relisted: Vec<u32>,
    relisted_mark: Vec<bool>,
    new_pairs: Vec<(u32, u32)>,
    merged_pairs: Vec<(u32, u32)>,
    new_wall_pairs: Vec<(u32, u16)>,
    merged_wall_pairs: Vec<(u32, u16)>,
    /// Workspace of a removal: the positions of the entries dropped from one list.
    gone_entries: Vec<usize>,
    /// How many times the lists were built.
    pub builds: u64,
    /// How many times a few particles were re-listed instead.
    pub relists: u64,
    /// How many times the static grid of fixed particles was built.
    pub static_builds: u64,
}

impl NeighbourList {
    /// Brings the lists up to date for the current positions.
    ///
    /// Exact for every pair: a pair closes since it was listed by at most the two
    /// displacements since then, so lists built with reach R_i + R_j + skin hold
    /// while the two largest displacements sum to at most the skin (a pair with a
    /// fixed body or a wall closes only by the moving one's). Past that, the
    /// particles that moved more than a quarter of the skin are re-listed from
    /// their current positions with reach R_i + R_j + 2·skin against moving
    /// partners (a partner not re-listed drifted at most skin/4 before, and the two
    /// drift at most a skin after), and their displacements restart from zero.
    ///
    /// `known_top_sq`, when given, are the two largest squared displacements of the
    /// moving particles from [`NeighbourList::reference_positions`] at the current
    /// positions (found by the integration as it moved them, which spares the step a
    /// pass and a wait for the threads); otherwise they are found here.
    ///
    /// `min_skin_m` is the configured skin; the lists' own (`skin_m`) adapts above it.
    pub fn refresh(
        &mut self,
        particles: &Particles,
        walls: &[Wall],
        min_skin_m: f64,
        known_top_sq: Option<[f64; 2]>,
    ) -> Refresh {
        let p = particles;
        if min_skin_m != self.min_skin_m {
            self.rebuild(p, walls, min_skin_m);
            return Refresh::Rebuilt;
        }
        if self.reference_positions_m.len() != p.len() || self.builds == 0 {
            self.build(p, walls);
            return Refresh::Rebuilt;
        }
        self.steps_since_build += 1;
        let skin_m = self.skin_m;
        let start = p.fixed_prefix_len();
        let displacement_sq = |i: usize| {
            if p.fixed[i] {
                0.0
            } else {
                (p.position_m[i] - self.reference_positions_m[i]).norm_sq()
            }
        };
        let [first_sq, second_sq] = known_top_sq.unwrap_or_else(|| {
            // Whole chunks without an early exit: cheaper than a per-item parallel search.
            let chunk = MIN_CHUNK;
            let chunks = (p.len() - start).div_ceil(chunk);
            (0..chunks)
                .into_par_iter()
                .map(|c| {
                    let lo = start + c * chunk;
                    (lo..(lo + chunk).min(p.len()))
                        .fold([0.0, 0.0], |top, i| two_largest(top, displacement_sq(i)))
                })
                .reduce(|| [0.0, 0.0], |a, b| two_largest(two_largest(a, b[0]), b[1]))
        });
        if first_sq.sqrt() + second_sq.sqrt() <= skin_m {
            return Refresh::Kept;
        }
        let threshold_sq = (RELIST_FRACTION * skin_m).powi(2);
        self.relisted.clear();
        self.relisted.extend(
            (start..p.len())
                .filter(|&i| displacement_sq(i) > threshold_sq)
                .map(|i| i as u32),
        );
        if self.relisted.len() > RELIST_LIMIT || self.loose.len() + self.relisted.len() > LOOSE_LIMIT {
            self.adapt_skin();
            self.build(p, walls);
            return Refresh::Rebuilt;
        }
        self.relist(p, walls);
        Refresh::Relisted
    }

    /// Re-lists the particles in `self.relisted` (moving, ascending): drops their
    /// pairs and wall pairs, finds them anew, and merges them back in order.
    fn relist(&mut self, p: &Particles, walls: &[Wall]) {
        let skin = self.skin_m;
        let mark = &mut self.relisted_mark;
        mark.clear();
        mark.resize(p.len(), false);
        for &f in &self.relisted {
            mark[f as usize] = true;
        }
        let mark = &self.relisted_mark;
        // Moving partners: the binned ones (not loose) drifted at most a quarter skin
        // from where the moving grid put them, so the cells within that much more
        // reach hold them all; the loose ones are checked one by one; pairs of two
        // re-listed particles are found once, from the larger index. Each chunk of
        // re-listed particles searches on its own thread; the pairs are sorted after,
        // so the lists do not depend on the threads.
        let loose_mark = &self.loose_mark;
        let within = |i: u32, f: u32| {
            let reach = p.radius_m[i as usize] + p.radius_m[f as usize] + 2.0 * skin;
            (p.position_m[i as usize] - p.position_m[f as usize]).norm_sq() < reach * reach
        };
        let grid_reach = self.moving_radius_max_m + (2.0 + RELIST_FRACTION) * skin;
        let fixed_reach = self.fixed_radius_max_m + skin;
        let (static_grid, moving_grid, loose, relisted) =
            (&self.static_grid, &self.moving_grid, &self.loose, &self.relisted);
        let n_chunks = relisted.len().div_ceil(RELIST_CHUNK);
        if self.chunk_pairs.len() < n_chunks {
            self.chunk_pairs.resize_with(n_chunks, Vec::new);
        }
        self.chunk_pairs[..n_chunks]
            .par_iter_mut()
            .enumerate()
            .for_each(|(chunk, out)| {
                out.clear();
                for k in chunk * RELIST_CHUNK..((chunk + 1) * RELIST_CHUNK).min(relisted.len()) {
                    let f = relisted[k];
                    let (pf, rf) = (p.position_m[f as usize], p.radius_m[f as usize]);
                    static_grid.for_each_near(pf, rf + fixed_reach, |i| {
                        let reach = rf + p.radius_m[i as usize] + skin;
                        if (p.position_m[i as usize] - pf).norm_sq() < reach * reach {
                            out.push((i.min(f), i.max(f)));
                        }
                    });
                    for_each_moving_near(moving_grid, loose, loose_mark, pf, rf + grid_reach, |j| {
                        if !mark[j as usize] && within(j, f) {
                            out.push((j.min(f), j.max(f)));
                        }
                    });
                    for &g in &relisted[..k] {
                        if within(g, f) {
                            out.push((g, f));
                        }
                    }
                }
            });
        let new = &mut self.new_pairs;
        new.clear();
        for chunk in &self.chunk_pairs[..n_chunks] {
            new.extend_from_slice(chunk);
        }
        new.sort_unstable_by_key(|&(i, j)| (j, i));
        merge_sorted(
            &self.pairs,
            |&(i, j)| !mark[i as usize] && !mark[j as usize],
            new,
            |&(i, j)| (j, i),
            &mut self.merged_pairs,
        );
        std::mem::swap(&mut self.pairs, &mut self.merged_pairs);

        // Found in order (the re-listed particles ascend, the walls too).
        let new_walls = &mut self.new_wall_pairs;
        new_walls.clear();
        for &f in &self.relisted {
            let (pf, rf) = (p.position_m[f as usize], p.radius_m[f as usize]);
            for (w, wall) in walls.iter().enumerate() {
                if wall.signed_distance_m(pf) < rf + skin {
                    new_walls.push((f, w as u16));
                }
            }
        }
        merge_sorted(
            &self.wall_pairs,
            |&(i, _)| !mark[i as usize],
            new_walls,
            |&pair| pair,
            &mut self.merged_wall_pairs,
        );
        std::mem::swap(&mut self.wall_pairs, &mut self.merged_wall_pairs);
        for &f in &self.relisted {
            self.reference_positions_m[f as usize] = p.position_m[f as usize];
            self.relisted_mark[f as usize] = false;
            if !self.loose_mark[f as usize] {
                self.loose_mark[f as usize] = true;
                self.loose.push(f);
            }
        }
        self.relists += 1;
    }

    /// Appends to `out` every moving particle whose surface comes within `reach_m` of
    /// the box `region` (its centre nearer than its radius plus `reach_m`), in no
    /// particular order. The candidates come from the moving grid (between rebuilds
    /// a particle binned there is at most a skin from its reference position and one
    /// step, at most its radius, beyond it) and the loose ones (re-listed or appended
    /// since); with stale lists, every moving particle is tested.
    pub fn moving_near(&self, p: &Particles, region: &Aabb, reach_m: f64, out: &mut Vec<usize>) {
        let near = |i: usize| region.distance_m(p.position_m[i]) < p.radius_m[i] + reach_m;
        if self.builds == 0 || self.reference_positions_m.len() != p.len() {
            out.extend((p.fixed_prefix_len()..p.len()).filter(|&i| !p.fixed[i] && near(i)));
            return;
        }
        let e = reach_m + 2.0 * self.moving_radius_max_m + self.skin_m;
        let grow = Vec3::new(e, e, e);
        let loose_mark = &self.loose_mark;
        self.moving_grid
            .for_each_in_box(region.min_m - grow, region.max_m + grow, |j| {
                let j = j as usize;
                if !loose_mark[j] && near(j) {
                    out.push(j);
                }
            });
        out.extend(self.loose.iter().map(|&j| j as usize).filter(|&j| near(j)));
    }

    /// Widens the skin after a rebuild that came soon, narrows it after one that came
    /// late (the module's doc).
    fn adapt_skin(&mut self) {
        let n = self.steps_since_build;
        self.skin_m = if n < GROW_BELOW_STEPS {
            (self.skin_m * SKIN_GROWTH).min(MAX_SKIN_FACTOR * self.min_skin_m)
        } else if n > SHRINK_ABOVE_STEPS {
            (self.skin_m / SKIN_GROWTH).max(self.min_skin_m)
        } else {
            self.skin_m
        };
    }

    /// The skin the current lists were built with, m.
    pub fn skin_m(&self) -> f64 {
        self.skin_m
    }

    /// Adds the candidates of the particle just appended (the last index) without a
    /// rebuild. Moving partners are taken within R_i + R_j + 2·skin of their current
    /// positions: until the next rebuild the two displacements from the references
    /// sum to at most a skin, and the partner may already be a skin from its
    /// reference, so the pair closes by at most 2·skin from now and no future
    /// contact is missed. Fixed partners: R_i + R_j + skin. The moving partners come
    /// from the moving grid, not a pass over every moving particle: one binned there
    /// and not loose is at most a skin from where it was binned at the last check, and
    /// one step (at most its radius, `numerics.max_step_displacement_fraction` ≤ 1)
    /// beyond it now; the loose ones are checked one by one. Returns false (nothing
    /// done) when the lists are stale or were built for another configured skin.
    pub fn append_last(&mut self, particles: &Particles, walls: &[Wall], min_skin_m: f64) -> bool {
        let p = particles;
        let n = p.len();
        if self.builds == 0 || self.reference_positions_m.len() + 1 != n || min_skin_m != self.min_skin_m {
            return false;
        }
        let skin_m = self.skin_m;
        let j = n - 1;
        let (pj, rj) = (p.position_m[j], p.radius_m[j]);
        let start = self.pairs.len();
        if !p.fixed[j] {
            self.static_grid
                .for_each_near(pj, rj + self.fixed_radius_max_m + skin_m, |i| {
                    let reach = rj + p.radius_m[i as usize] + skin_m;
                    if (p.position_m[i as usize] - pj).norm_sq() < reach * reach {
                        self.pairs.push((i, j as u32));
                    }
                });
        }
        let within = |i: u32| {
            let reach = rj + p.radius_m[i as usize] + 2.0 * skin_m;
            (p.position_m[i as usize] - pj).norm_sq() < reach * reach
        };
        let grid_reach = rj + 2.0 * self.moving_radius_max_m + 3.0 * skin_m;
        for_each_moving_near(
            &self.moving_grid,
            &self.loose,
            &self.loose_mark,
            pj,
            grid_reach,
            |i| {
                if within(i) {
                    self.pairs.push((i, j as u32));
                }
            },
        );
        self.pairs[start..].sort_unstable();
        self.loose_mark.push(!p.fixed[j]);
        if p.fixed[j] {
            self.fixed.push(j as u32);
        } else {
            self.moving.push(j as u32);
            self.loose.push(j as u32);
            for (w, wall) in walls.iter().enumerate() {
                if wall.signed_distance_m(pj) < rj + skin_m {
                    self.wall_pairs.push((j as u32, w as u16));
                }
            }
        }
        self.reference_positions_m.push(pj);
        true
    }

    /// Drops the removed particles from the lists without a rebuild (the order of
    /// what remains is unchanged, so the lists stay canonical). Returns false
    /// (nothing done) when the lists are stale or a fixed particle would change
    /// index (its static grid would then be stale).
    pub fn remove(&mut self, removal: &Removal) -> bool {
        if self.builds == 0 || self.reference_positions_m.len() != removal.keep.len() {
            return false;
        }
        let first_removed = removal.first();
        if self.fixed.iter().any(|&i| i >= first_removed) {
            return false;
        }
        // Every list is sorted by its highest particle index (pairs by (j, i)).
        let gone = &mut self.gone_entries;
        removal.drop_sorted(
            &mut self.pairs,
            |&(_, j)| j,
            |&(i, j)| !removal.kept(i) || !removal.kept(j),
            |pair| *pair = (removal.renumbered(pair.0), removal.renumbered(pair.1)),
            gone,
        );
        removal.drop_sorted(
            &mut self.wall_pairs,
            |&(i, _)| i,
            |&(i, _)| !removal.kept(i),
            |pair| pair.0 = removal.renumbered(pair.0),
            gone,
        );
        removal.drop_sorted(
            &mut self.moving,
            |&i| i,
            |&i| !removal.kept(i),
            |i| *i = removal.renumbered(*i),
            gone,
        );
        self.moving_grid.remove(removal.keep, removal.new_index);
        self.loose.retain(|&i| removal.kept(i));
        for i in &mut self.loose {
            *i = removal.renumbered(*i);
        }
        drop_at(&mut self.loose_mark, removal.gone);
        drop_at(&mut self.reference_positions_m, removal.gone);
        true
    }

    /// The positions the lists were built (or the re-listed particles re-listed)
    /// from, per particle; the displacements of `refresh` are from these.
    pub fn reference_positions(&self) -> &[Vec3] {
        &self.reference_positions_m
    }

    /// Forgets the lists (not the static grid) so the next check rebuilds them.
    pub fn invalidate(&mut self) {
        self.builds = 0;
    }

    /// Rebuilds both lists for the current positions with the configured skin
    /// `min_skin_m` (the adaptation starts again from it).
    pub fn rebuild(&mut self, particles: &Particles, walls: &[Wall], min_skin_m: f64) {
        self.min_skin_m = min_skin_m;
        self.skin_m = min_skin_m;
        self.build(particles, walls);
    }

    /// Rebuilds both lists for the current positions with the current skin.
    fn build(&mut self, particles: &Particles, walls: &[Wall]) {
        let p = particles;
        let skin_m = self.skin_m;
        self.steps_since_build = 0;
        let n = p.len();
        self.moving.clear();
        self.fixed.clear();
        let (mut r_moving, mut r_fixed) = (0.0f64, 0.0f64);
        for i in 0..n {
            if p.fixed[i] {
                self.fixed.push(i as u32);
                r_fixed = r_fixed.max(p.radius_m[i]);
            } else {
                self.moving.push(i as u32);
                r_moving = r_moving.max(p.radius_m[i]);
            }
        }
        self.fixed_radius_max_m = r_fixed;
        self.moving_radius_max_m = r_moving;
        self.loose.clear();
        self.loose_mark.clear();
        self.loose_mark.resize(n, false);
        let static_same = self.static_builds > 0
            && self.static_skin_m == skin_m
            && self.static_ids.len() == self.fixed.len()
            && self
                .fixed
                .iter()
                .zip(&self.static_ids)
                .all(|(&i, &id)| p.id[i as usize] == id);
        if !static_same {
            // Cells as wide as the reach of a query, so that a query reads 3³ cells:
            // a bubble among grains searches a cube of about 3 (R_grain + R_bubble),
            // not of 6 R_grain. Without moving particles yet, size for equal radii.
            let reach = if self.moving.is_empty() {
                2.0 * r_fixed
            } else {
                r_moving + r_fixed
            };
            self.static_grid.build(&p.position_m, &self.fixed, reach + skin_m);
            self.static_skin_m = skin_m;
            self.static_ids.clear();
            self.static_ids
                .extend(self.fixed.iter().map(|&i| p.id[i as usize]));
            self.static_builds += 1;
        }
        self.moving_grid
            .build(&p.position_m, &self.moving, 2.0 * r_moving + skin_m);
        self.reference_positions_m.clear();
        self.reference_positions_m.extend_from_slice(&p.position_m);
        let first_moving = self.moving.first().map_or(u32::MAX, |&i| i);

        let n_chunks = n.div_ceil(CHUNK);
        if self.chunk_pairs.len() < n_chunks {
            self.chunk_pairs.resize_with(n_chunks, Vec::new);
        }
        let (moving_grid, static_grid) = (&self.moving_grid, &self.static_grid);
        self.chunk_pairs[..n_chunks]
            .par_iter_mut()
            .enumerate()
            .for_each(|(chunk, out)| {
                out.clear();
                for j in chunk * CHUNK..((chunk + 1) * CHUNK).min(n) {
                    let (pj, rj, fj) = (p.position_m[j], p.radius_m[j], p.fixed[j]);
                    let start = out.len();
                    let mut consider = |i: u32| {
                        let iu = i as usize;
                        if iu >= j {
                            return;
                        }
                        let reach = rj + p.radius_m[iu] + skin_m;
                        if (p.position_m[iu] - pj).norm_sq() < reach * reach {
                            out.push((i, j as u32));
                        }
                    };
                    // Moving partners with a smaller index (none for a fixed particle
                    // that precedes every moving one, the usual case in sparge).
                    if (j as u32) > first_moving {
                        moving_grid.for_each_near(pj, rj + r_moving + skin_m, &mut consider);
                    }
                    if !fj {
                        static_grid.for_each_near(pj, rj + r_fixed + skin_m, &mut consider);
                    }
                    out[start..].sort_unstable();
                }
            });
        self.pairs.clear();
        for chunk in &self.chunk_pairs[..n_chunks] {
            self.pairs.extend_from_slice(chunk);
        }

        self.wall_pairs.clear();
        for &i in &self.moving {
            for (w, wall) in walls.iter().enumerate() {
                if wall.signed_distance_m(p.position_m[i as usize]) < p.radius_m[i as usize] + skin_m {
                    self.wall_pairs.push((i, w as u16));
                }
            }
        }
        self.builds += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::ParticleKind;
    use rand::{Rng, SeedableRng};

    /// A position's cell is its floor, clamped to the grid, for any coordinate: below
    /// and above the grid, on cell faces, infinite and NaN.
    #[test]
    fn cell_coordinates_are_the_clamped_floor() {
        let grid = CellGrid {
            origin_m: Vec3::new(-0.3, 0.0, 0.1),
            cell_size_m: 0.007,
            dims: [86, 18, 100],
            ..CellGrid::default()
        };
        let values = [
            -1.0, -0.3071, -0.3, -0.29, -1e-300, 0.0, 0.007, 0.0069999, 0.1, 0.7, 5.0,
        ]
        .into_iter()
        .chain([f64::INFINITY, f64::NEG_INFINITY, f64::NAN, f64::MIN_POSITIVE]);
        for v in values {
            let got = grid.cell_coords(Vec3::new(v, v, v));
            for (k, &c) in got.iter().enumerate() {
                let origin = grid.origin_m.axis(k);
                let want =
                    (((v - origin) / grid.cell_size_m).floor().max(0.0) as usize).min(grid.dims[k] - 1);
                assert_eq!(c, want, "axis {k} at {v}");
            }
        }
    }

    /// Brute force: all pairs within reach, skipping fixed–fixed, sorted by (j, i).
    fn brute(p: &Particles, skin: f64) -> Vec<(u32, u32)> {
        let mut out = vec![];
        for j in 0..p.len() {
            for i in 0..j {
                let reach = p.radius_m[i] + p.radius_m[j] + skin;
                if !(p.fixed[i] && p.fixed[j]) && (p.position_m[j] - p.position_m[i]).norm() < reach {
                    out.push((i as u32, j as u32));
                }
            }
        }
        out
    }

    fn scene(n: u64, fixed: impl Fn(u64) -> bool, radius: impl Fn(u64, f64) -> f64) -> Particles {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut p = Particles::default();
        for id in 0..n {
            let pos = Vec3::new(
                rng.random::<f64>() * 0.3,
                rng.random::<f64>() * 0.1,
                rng.random::<f64>() * 0.2,
            );
            let r = radius(id, rng.random::<f64>());
            p.push(id, ParticleKind::Soil, r, 1.0, pos, Vec3::ZERO, fixed(id));
        }
        p
    }

    /// A unit vector in a random direction (of a cube's, near enough for a test).
    fn random_direction(rng: &mut rand_chacha::ChaCha8Rng) -> Vec3 {
        let d = Vec3::new(
            rng.random::<f64>() - 0.5,
            rng.random::<f64>() - 0.5,
            rng.random::<f64>() - 0.5,
        );
        d / d.norm()
    }

    #[test]
    fn a_merge_keeps_the_order_of_a_filter_and_a_sort() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut all: Vec<(u32, u32)> = (0..3000)
            .map(|_| (rng.random_range(0..500), rng.random_range(0..500)))
            .collect();
        all.sort_unstable_by_key(|&(i, j)| (j, i));
        all.dedup();
        // Every fifth pair is new; the old ones with i divisible by 7 are dropped.
        let new: Vec<(u32, u32)> = all.iter().copied().step_by(5).collect();
        let old: Vec<(u32, u32)> = all
            .iter()
            .enumerate()
            .filter(|(k, _)| k % 5 != 0)
            .map(|(_, &pair)| pair)
            .collect();
        let keep = |&(i, _): &(u32, u32)| i % 7 != 0;
        let mut out = vec![(9, 9)];
        merge_sorted(&old, keep, &new, |&(i, j)| (j, i), &mut out);
        let mut expected: Vec<_> = old
            .iter()
            .copied()
            .filter(keep)
            .chain(new.iter().copied())
            .collect();
        expected.sort_unstable_by_key(|&(i, j)| (j, i));
        assert_eq!(out, expected);
        // No new elements, and nothing old.
        merge_sorted(&old, keep, &[], |&(i, j)| (j, i), &mut out);
        assert_eq!(out, old.iter().copied().filter(keep).collect::<Vec<_>>());
        merge_sorted(&[], keep, &new, |&(i, j)| (j, i), &mut out);
        assert_eq!(out, new);
    }

    #[test]
    fn grids_find_exactly_the_brute_force_pairs_with_mixed_fixed_particles() {
        let p = scene(800, |id| id % 3 == 0, |_, u| 0.004 + 0.008 * u);
        let mut list = NeighbourList::default();
        list.rebuild(&p, &[], 0.002);
        assert_eq!(list.pairs, brute(&p, 0.002));
        assert_eq!(list.refresh(&p, &[], 0.002, None), Refresh::Kept);
    }

    #[test]
    fn appending_a_particle_lists_every_pair_a_rebuild_would() {
        let mut p = scene(1300, |id| id < 300, |id, _| if id < 300 { 0.01 } else { 0.001 });
        let mut list = NeighbourList::default();
        list.rebuild(&p, &[], 0.0004);
        p.push(
            1300,
            ParticleKind::Bubble,
            0.001,
            1.0,
            Vec3::new(0.15, 0.05, 0.1),
            Vec3::ZERO,
            false,
        );
        assert!(list.append_last(&p, &[], 0.0004));
        let exact = brute(&p, 0.0004);
        let appended: Vec<_> = list.pairs.iter().filter(|&&(_, j)| j == 1300).copied().collect();
        for pair in exact.iter().filter(|&&(_, j)| j == 1300) {
            assert!(appended.contains(pair), "missing {pair:?}");
        }
        assert!(
            list.pairs.windows(2).all(|w| (w[0].1, w[0].0) < (w[1].1, w[1].0)),
            "order stays (j, i)"
        );
    }

    #[test]
    fn an_appended_particle_finds_a_partner_a_skin_and_a_step_from_where_it_was_binned() {
        // The grid's cells are 2 R + skin wide; A is binned in cell 0 along x, drifts
        // 0.95 skin (the lists are kept) and one step of its radius, and the new
        // particle B comes to within R_A + R_B + 1.99 skin of it: two cells from A's.
        let (r, skin) = (0.001, 0.0004);
        let mut p = Particles::default();
        let moving = |p: &mut Particles, id: u64, x: f64, y: f64| {
            p.push(
                id,
                ParticleKind::Bubble,
                r,
                1.0,
                Vec3::new(x, y, y),
                Vec3::ZERO,
                false,
            );
        };
        moving(&mut p, 0, 0.0, 0.0);
        moving(&mut p, 1, 0.0012, 0.01);
        moving(&mut p, 2, 0.02, 0.01);
        let mut list = NeighbourList::default();
        list.rebuild(&p, &[], skin);
        p.position_m[1].x += 0.95 * skin;
        assert_eq!(list.refresh(&p, &[], skin, None), Refresh::Kept);
        p.position_m[1].x += r;
        let x_b = p.position_m[1].x + 2.0 * r + 1.99 * skin;
        moving(&mut p, 3, x_b, 0.01);
        assert!(list.append_last(&p, &[], skin));
        assert!(list.pairs.contains(&(1, 3)), "pairs {:?}", list.pairs);
    }

    #[test]
    fn removing_particles_leaves_the_lists_a_rebuild_would_make() {
        let mut p = scene(1300, |id| id < 300, |id, _| if id < 300 { 0.01 } else { 0.001 });
        let mut list = NeighbourList::default();
        list.rebuild(&p, &[], 0.0004);
        let (mut new_index, mut gone) = (Vec::new(), Vec::new());
        // Many at once, then one alone, then two: those that are the higher index j of
        // a listed pair (i, j), whose pairs come after every unchanged one.
        for round in 0..3 {
            let listed_j = |at: usize| list.pairs[at * list.pairs.len() / 3].1 as usize;
            let (a, b) = (listed_j(1), listed_j(2));
            let keep: Vec<bool> = (0..p.len())
                .map(|i| match round {
                    0 => i < 300 || i % 7 != 0,
                    1 => i != a,
                    _ => i != a && i != b,
                })
                .collect();
            let keep = &keep[..];
            assert!(list.remove(&Removal::new(keep, &mut new_index, &mut gone)));
            p.retain_mask(keep);
            assert_eq!(list.pairs, brute(&p, 0.0004));
            assert_eq!(list.reference_positions(), &p.position_m[..]);
            assert_eq!(list.refresh(&p, &[], 0.0004, None), Refresh::Kept);
        }
        // Removing a fixed particle would stale the static grid: refused.
        let keep: Vec<bool> = (0..p.len()).map(|i| i != 5).collect();
        assert!(!list.remove(&Removal::new(&keep, &mut new_index, &mut gone)));
    }

    #[test]
    fn one_particle_may_drift_almost_a_skin_and_then_it_alone_is_relisted() {
        let skin = 0.001;
        let n = 50 + RELIST_LIMIT as u64 + 100;
        let mut p = scene(n, |id| id < 50, |_, _| 0.004);
        let mut list = NeighbourList::default();
        list.rebuild(&p, &[], skin);
        p.position_m[120].x += 0.9 * skin;
        assert_eq!(
            list.refresh(&p, &[], skin, None),
            Refresh::Kept,
            "one particle 0.9 skin away: every pair is still covered"
        );
        p.position_m[130].y -= 0.2 * skin;
        assert_eq!(
            list.refresh(&p, &[], skin, None),
            Refresh::Relisted,
            "0.9 + 0.2 skin: particle 120 is re-listed"
        );
        assert_eq!(list.relisted, [120]);
        assert_eq!(
            list.refresh(&p, &[], skin, None),
            Refresh::Kept,
            "120 starts again from zero, 130 is 0.2 skin away"
        );
        for i in 50..n as usize {
            p.position_m[i].z += 0.6 * skin;
        }
        assert_eq!(
            list.refresh(&p, &[], skin, None),
            Refresh::Rebuilt,
            "more than RELIST_LIMIT particles past a quarter of the skin: a full rebuild"
        );
        assert_eq!(
            list.skin_m(),
            SKIN_GROWTH * skin,
            "a rebuild 4 steps after the last widens the skin"
        );
        assert_eq!(list.pairs, brute(&p, list.skin_m()));
    }

    #[test]
    fn the_skin_widens_for_fast_particles_up_to_its_bound_and_narrows_back_for_slow_ones() {
        let skin = 0.001;
        let n = 50 + RELIST_LIMIT as u64 + 100;
        let mut p = scene(n, |id| id < 50, |_, _| 0.004);
        let mut list = NeighbourList::default();
        list.rebuild(&p, &[], skin);
        let drift = |p: &mut Particles, list: &mut NeighbourList, step_m: f64, steps: usize| {
            for _ in 0..steps {
                for i in 50..n as usize {
                    p.position_m[i].z += step_m;
                }
                list.refresh(p, &[], skin, None);
                assert_eq!(
                    list.reference_positions_m.len(),
                    p.len(),
                    "the lists follow the particles"
                );
            }
        };
        // Everything moves a tenth of the configured skin per step: a rebuild every
        // few steps, each one widening the skin, until the bound.
        drift(&mut p, &mut list, 0.1 * skin, 200);
        assert!(
            (list.skin_m() - MAX_SKIN_FACTOR * skin).abs() < 1e-12,
            "widened to its bound: {} m",
            list.skin_m()
        );
        // Almost at rest: rebuilds come late and narrow it, back to the configured skin.
        drift(&mut p, &mut list, 1e-3 * skin, 10_000);
        assert_eq!(list.skin_m(), skin, "narrowed back to the configured skin");
        let before = list.builds;
        drift(&mut p, &mut list, 0.0, 1000);
        assert_eq!(list.builds, before, "at rest: no rebuild at all");
        // The lists are exact at every skin: a rebuild now finds the brute-force pairs.
        list.invalidate();
        list.refresh(&p, &[], skin, None);
        assert_eq!(list.pairs, brute(&p, list.skin_m()));
    }

    #[test]
    fn no_contact_is_missed_while_the_lists_are_not_rebuilt() {
        // A dense cloud of moving 1 mm spheres among fixed grains; every 50th sphere
        // flies straight at 0.3 skin per step, the others wander slowly.
        let skin = 0.0004;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut p = Particles::default();
        for id in 0..1300u64 {
            let (fixed, r, side) = if id < 300 {
                (true, 0.003, 0.06)
            } else {
                (false, 0.001, 0.03)
            };
            let pos = Vec3::new(rng.random::<f64>(), rng.random::<f64>(), rng.random::<f64>()) * side;
            p.push(id, ParticleKind::Bubble, r, 1.0, pos, Vec3::ZERO, fixed);
        }
        let heading: Vec<Vec3> = (0..p.len()).map(|_| random_direction(&mut rng)).collect();
        let mut list = NeighbourList::default();
        list.rebuild(&p, &[], skin);
        let (mut kept, mut relisted, mut new_contacts) = (0, 0, 0);
        let mut touching_before = brute(&p, 0.0);
        for _ in 0..300 {
            for (i, (x, d)) in p.position_m.iter_mut().zip(&heading).enumerate().skip(300) {
                *x += *d * if i % 50 == 0 { 0.3 * skin } else { 0.01 * skin };
            }
            match list.refresh(&p, &[], skin, None) {
                Refresh::Kept => kept += 1,
                Refresh::Relisted => relisted += 1,
                Refresh::Rebuilt => {}
            }
            assert!(
                list.pairs.windows(2).all(|w| (w[0].1, w[0].0) < (w[1].1, w[1].0)),
                "order stays (j, i), no duplicates"
            );
            let touching = brute(&p, 0.0);
            new_contacts += touching
                .iter()
                .filter(|pair| {
                    touching_before
                        .binary_search_by_key(&(pair.1, pair.0), |&(i, j)| (j, i))
                        .is_err()
                })
                .count();
            for pair in &touching {
                assert!(
                    list.pairs
                        .binary_search_by_key(&(pair.1, pair.0), |&(i, j)| (j, i))
                        .is_ok(),
                    "touching pair {pair:?} not listed"
                );
            }
            touching_before = touching;
        }
        assert!(
            kept > 100 && relisted > 20 && new_contacts > 100,
            "the test exercises kept lists ({kept} steps), re-listing ({relisted}) and new contacts ({new_contacts})"
        );
    }

    /// A partner that is not re-listed may turn back: its reference is its
    /// displacement d_j behind it, so a re-listing must reach at least skin + d_j
    /// beyond the radii (it reaches 2·skin). Here j drifts away from f (just under a
    /// quarter skin), f is re-listed at skin + 0.12 skin beyond the radii, then j turns
    /// back past its reference and f closes in with the lists kept (the two
    /// displacements sum to less than a skin): the two touch, and must have been
    /// listed. (A reach of R_i + R_j + skin misses them.)
    #[test]
    fn a_partner_that_turns_back_after_a_relisting_is_listed() {
        let (r, skin) = (0.001, 0.0004);
        let gap = 2.0 * r + 1.12 * skin;
        let mut p = Particles::default();
        let at = |x: f64| Vec3::new(x, 0.0, 0.0);
        p.push(0, ParticleKind::Bubble, r, 1.0, at(0.0), Vec3::ZERO, false); // j
        p.push(
            1,
            ParticleKind::Bubble,
            r,
            1.0,
            at(-(gap + 0.06 * skin)),
            Vec3::ZERO,
            false,
        ); // f
        p.push(
            2,
            ParticleKind::Bubble,
            r,
            1.0,
            Vec3::new(0.0, 0.1, 0.0),
            Vec3::ZERO,
            false,
        ); // z
        let mut list = NeighbourList::default();
        list.rebuild(&p, &[], skin);
        assert!(list.pairs.is_empty());
        p.position_m[0].x += 0.24 * skin;
        p.position_m[1].x += 0.3 * skin;
        p.position_m[2].y += 0.8 * skin;
        assert_eq!(list.refresh(&p, &[], skin, None), Refresh::Relisted);
        p.position_m[0].x -= 0.74 * skin;
        p.position_m[1].x += 0.4 * skin;
        assert_eq!(list.refresh(&p, &[], skin, None), Refresh::Kept);
        let distance = (p.position_m[0] - p.position_m[1]).norm();
        assert!(distance < 2.0 * r, "the two touch ({distance} m)");
        assert_eq!(list.pairs, [(0, 1)], "and are listed");
    }

    /// Re-listing searches the moving grid of the last rebuild, so it must stay exact
    /// while particles are appended (not in the grid), removed (the grid renumbered)
    /// and re-listed again (out of their cells) between rebuilds.
    #[test]
    fn no_contact_is_missed_while_particles_come_and_go_between_rebuilds() {
        let skin = 0.0004;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut p = Particles::default();
        let mut heading = vec![];
        let add = |p: &mut Particles, heading: &mut Vec<Vec3>, rng: &mut rand_chacha::ChaCha8Rng| {
            let fixed = p.len() < 200;
            let (r, side) = if fixed { (0.003, 0.05) } else { (0.001, 0.025) };
            let pos = Vec3::new(rng.random::<f64>(), rng.random::<f64>(), rng.random::<f64>()) * side;
            let id = p.next_id();
            p.push(id, ParticleKind::Bubble, r, 1.0, pos, Vec3::ZERO, fixed);
            heading.push(random_direction(rng));
        };
        for _ in 0..1200 {
            add(&mut p, &mut heading, &mut rng);
        }
        let mut list = NeighbourList::default();
        list.rebuild(&p, &[], skin);
        let (mut relisted_with_loose, mut appended, mut removed) = (0, 0, 0);
        for step in 0..300 {
            for (i, (x, d)) in p.position_m.iter_mut().zip(&heading).enumerate().skip(200) {
                *x += *d * if i % 97 == 0 { 0.3 * skin } else { 0.01 * skin };
            }
            if step % 3 == 0 {
                add(&mut p, &mut heading, &mut rng);
                if list.append_last(&p, &[], skin) {
                    appended += 1;
                }
            }
            if step % 7 == 0 {
                let gone = 200 + (step * 13) % (p.len() - 200);
                let keep: Vec<bool> = (0..p.len()).map(|i| i != gone).collect();
                let (mut new_index, mut gone_at) = (Vec::new(), Vec::new());
                if list.remove(&Removal::new(&keep, &mut new_index, &mut gone_at)) {
                    removed += 1;
                }
                p.retain_mask(&keep);
                heading.remove(gone);
            }
            let loose_before = list.loose.len();
            if list.refresh(&p, &[], skin, None) == Refresh::Relisted && loose_before > 0 {
                relisted_with_loose += 1;
            }
            assert!(
                list.pairs.windows(2).all(|w| (w[0].1, w[0].0) < (w[1].1, w[1].0)),
                "order stays (j, i), no duplicates"
            );
            for pair in brute(&p, 0.0) {
                assert!(
                    list.pairs
                        .binary_search_by_key(&(pair.1, pair.0), |&(i, j)| (j, i))
                        .is_ok(),
                    "step {step}: touching pair {pair:?} not listed"
                );
            }
        }
        assert!(
            relisted_with_loose > 20 && appended > 50 && removed > 20,
            "the test exercises re-listing with loose particles ({relisted_with_loose}), appending \
             ({appended}) and removal ({removed}) between rebuilds ({} in all)",
            list.builds
        );
    }

    /// The particles near a box, from the grid, hold every moving particle within
    /// reach of it, while particles drift, are re-listed and appended between rebuilds
    /// (the sparge asks for those near its nozzle before every injection).
    #[test]
    fn the_particles_near_a_box_hold_every_one_within_reach_between_rebuilds() {
        let skin = 0.0004;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
        let mut p = scene(1500, |id| id < 200, |id, _| if id < 200 { 0.003 } else { 0.001 });
        let mut list = NeighbourList::default();
        list.rebuild(&p, &[], skin);
        let region = Aabb {
            min_m: Vec3::new(0.13, 0.03, 0.08),
            max_m: Vec3::new(0.17, 0.07, 0.12),
        };
        let reach = 0.002;
        let (mut checked, mut out) = (0, Vec::new());
        for step in 0..200 {
            for i in 200..p.len() {
                let d = random_direction(&mut rng);
                p.position_m[i] += d * if i % 31 == 0 { 0.3 * skin } else { 0.01 * skin };
            }
            if step % 5 == 0 {
                let id = p.next_id();
                let u = Vec3::new(rng.random::<f64>(), rng.random::<f64>(), rng.random::<f64>());
                let (lo, hi) = (region.min_m, region.max_m);
                let pos = Vec3::new(
                    lo.x + (hi.x - lo.x) * u.x,
                    lo.y + (hi.y - lo.y) * u.y,
                    lo.z + (hi.z - lo.z) * u.z,
                );
                p.push(id, ParticleKind::Bubble, 0.001, 1.0, pos, Vec3::ZERO, false);
                list.append_last(&p, &[], skin);
            }
            list.refresh(&p, &[], skin, None);
            // one more step of motion after the check, as before an injection
            for i in (200..p.len()).filter(|i| i % 31 == 0) {
                p.position_m[i].z += 0.3 * skin;
            }
            out.clear();
            list.moving_near(&p, &region, reach, &mut out);
            let mut exact: Vec<usize> = (200..p.len())
                .filter(|&i| region.distance_m(p.position_m[i]) < p.radius_m[i] + reach)
                .collect();
            checked += exact.len();
            out.sort_unstable();
            exact.sort_unstable();
            assert_eq!(out, exact, "step {step}: the particles near the box");
        }
        assert!(
            checked > 500 && list.relists > 10,
            "exercised: {checked} checks, {} re-listings",
            list.relists
        );
    }

    #[test]
    fn small_moving_particles_among_large_fixed_ones_are_all_found() {
        // 300 fixed 10 mm grains first, then 2000 moving 1 mm bubbles (the sparge layout)
        let p = scene(2300, |id| id < 300, |id, _| if id < 300 { 0.01 } else { 0.001 });
        let mut list = NeighbourList::default();
        list.rebuild(&p, &[], 0.0004);
        assert_eq!(list.pairs, brute(&p, 0.0004));
        list.invalidate();
        list.rebuild(&p, &[], 0.0004);
        assert_eq!(list.static_builds, 1, "the static grid is built once");
    }
}
