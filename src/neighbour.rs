//! Neighbour search: cell grids with a Verlet skin.
//!
//! Owns the candidate lists (particle pairs closer than R_i + R_j + skin, and
//! particle–wall candidates) and the rule for rebuilding them (when a moving
//! particle has moved more than half the skin since the last build).
//!
//! Fixed particles cost nothing they need not: they sit in a static grid built
//! once (again only if the fixed set changes), sized for the moving–fixed reach;
//! moving particles sit in their own grid sized for themselves (bubbles are ten
//! times smaller than grains); pairs of two fixed particles are never listed.
//!
//! Lists are sorted by (j, i) with i < j, the larger index first, so a particle
//! appended with the largest index adds its pairs at the end and the order stays
//! canonical. This is workspace: never checkpointed, rebuilt after a restore.

use crate::math::Vec3;
use crate::particles::Particles;
use crate::scene::Wall;
use rayon::prelude::*;

/// Particles per parallel chunk when building lists.
const CHUNK: usize = 256;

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
            let c = ((p.axis(k) - self.origin_m.axis(k)) / self.cell_size_m).floor();
            (c.max(0.0) as usize).min(self.dims[k] - 1)
        };
        [f(0), f(1), f(2)]
    }

    fn linear(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }

    /// Bins the particles `members` (indices into `positions`).
    fn build(&mut self, positions: &[Vec3], members: &[u32], cell_size_m: f64) {
        let (mut lo, mut hi) = (Vec3::new(f64::MAX, f64::MAX, f64::MAX), Vec3::new(f64::MIN, f64::MIN, f64::MIN));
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
                let (a, b) = (self.cell_start[row + x0] as usize, self.cell_start[row + x1 + 1] as usize);
                for &j in &self.cell_particles[a..b] {
                    f(j);
                }
            }
        }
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
    skin_m: f64,
    /// How many times the lists were built.
    pub builds: u64,
    /// How many times the static grid of fixed particles was built.
    pub static_builds: u64,
}

impl NeighbourList {
    /// True when the lists are stale: never built, the particle count changed, or a
    /// moving particle has moved more than half the skin since the last build.
    pub fn needs_rebuild(&self, particles: &Particles) -> bool {
        if self.reference_positions_m.len() != particles.len() || self.builds == 0 {
            return true;
        }
        let half_skin_sq = (0.5 * self.skin_m).powi(2);
        particles
            .position_m
            .par_iter()
            .zip(self.reference_positions_m.par_iter())
            .zip(particles.fixed.par_iter())
            .with_min_len(crate::engine::MIN_CHUNK)
            .any(|((p, r), &fixed)| !fixed && (*p - *r).norm_sq() > half_skin_sq)
    }

    /// Adds the candidates of the particle just appended (the last index) without a
    /// rebuild. Moving partners are taken within R_i + R_j + 2·skin of their current
    /// positions: each side can still drift skin/2 from its reference before the
    /// next rebuild and a moving partner up to a whole skin from now, so no future
    /// contact is missed. Returns false (nothing done) when the lists are stale.
    pub fn append_last(&mut self, particles: &Particles, walls: &[Wall], skin_m: f64) -> bool {
        let p = particles;
        let n = p.len();
        if self.builds == 0 || self.reference_positions_m.len() + 1 != n || skin_m != self.skin_m {
            return false;
        }
        let j = n - 1;
        let (pj, rj) = (p.position_m[j], p.radius_m[j]);
        let start = self.pairs.len();
        if !p.fixed[j] {
            let r_fixed = self.fixed.iter().map(|&i| p.radius_m[i as usize]).fold(0.0, f64::max);
            self.static_grid.for_each_near(pj, rj + r_fixed + skin_m, |i| {
                let reach = rj + p.radius_m[i as usize] + skin_m;
                if (p.position_m[i as usize] - pj).norm_sq() < reach * reach {
                    self.pairs.push((i, j as u32));
                }
            });
        }
        for &i in &self.moving {
            let reach = rj + p.radius_m[i as usize] + 2.0 * skin_m;
            if (p.position_m[i as usize] - pj).norm_sq() < reach * reach {
                self.pairs.push((i, j as u32));
            }
        }
        self.pairs[start..].sort_unstable();
        if p.fixed[j] {
            self.fixed.push(j as u32);
        } else {
            self.moving.push(j as u32);
            for (w, wall) in walls.iter().enumerate() {
                if wall.signed_distance_m(pj) < rj + skin_m {
                    self.wall_pairs.push((j as u32, w as u16));
                }
            }
        }
        self.reference_positions_m.push(pj);
        true
    }

    /// Drops the particles with `keep[i] == false` from the lists without a rebuild
    /// (the order of what remains is unchanged, so the lists stay canonical).
    /// `new_index[i]` is particle i's index after the removal. Returns false
    /// (nothing done) when the lists are stale or a fixed particle would change
    /// index (its static grid would then be stale).
    pub fn remove(&mut self, keep: &[bool], new_index: &[u32]) -> bool {
        if self.builds == 0 || self.reference_positions_m.len() != keep.len() {
            return false;
        }
        let first_removed = keep.iter().position(|k| !k).unwrap_or(keep.len());
        if self.fixed.iter().any(|&i| i as usize >= first_removed) {
            return false;
        }
        let kept = |i: u32| keep[i as usize];
        self.pairs.retain(|&(i, j)| kept(i) && kept(j));
        for pair in &mut self.pairs {
            *pair = (new_index[pair.0 as usize], new_index[pair.1 as usize]);
        }
        self.wall_pairs.retain(|&(i, _)| kept(i));
        for pair in &mut self.wall_pairs {
            pair.0 = new_index[pair.0 as usize];
        }
        self.moving.retain(|&i| kept(i));
        for i in &mut self.moving {
            *i = new_index[*i as usize];
        }
        let mut k = keep.iter();
        self.reference_positions_m.retain(|_| *k.next().expect("one flag per particle"));
        true
    }

    /// Forgets the lists (not the static grid) so the next check rebuilds them.
    pub fn invalidate(&mut self) {
        self.builds = 0;
    }

    /// Rebuilds both lists for the current positions.
    pub fn rebuild(&mut self, particles: &Particles, walls: &[Wall], skin_m: f64) {
        let p = particles;
        self.skin_m = skin_m;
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
        let static_same = self.static_builds > 0
            && self.static_ids.len() == self.fixed.len()
            && self.fixed.iter().zip(&self.static_ids).all(|(&i, &id)| p.id[i as usize] == id);
        if !static_same {
            self.static_grid.build(&p.position_m, &self.fixed, r_moving.max(r_fixed) + r_fixed + skin_m);
            self.static_ids.clear();
            self.static_ids.extend(self.fixed.iter().map(|&i| p.id[i as usize]));
            self.static_builds += 1;
        }
        self.moving_grid.build(&p.position_m, &self.moving, 2.0 * r_moving + skin_m);
        self.reference_positions_m.clear();
        self.reference_positions_m.extend_from_slice(&p.position_m);
        let first_moving = self.moving.first().map_or(u32::MAX, |&i| i);

        let n_chunks = n.div_ceil(CHUNK);
        if self.chunk_pairs.len() < n_chunks {
            self.chunk_pairs.resize_with(n_chunks, Vec::new);
        }
        let (moving_grid, static_grid) = (&self.moving_grid, &self.static_grid);
        self.chunk_pairs[..n_chunks].par_iter_mut().enumerate().for_each(|(chunk, out)| {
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
            let pos = Vec3::new(rng.random::<f64>() * 0.3, rng.random::<f64>() * 0.1, rng.random::<f64>() * 0.2);
            let r = radius(id, rng.random::<f64>());
            p.push(id, ParticleKind::Soil, r, 1.0, pos, Vec3::ZERO, fixed(id));
        }
        p
    }

    #[test]
    fn grids_find_exactly_the_brute_force_pairs_with_mixed_fixed_particles() {
        let p = scene(800, |id| id % 3 == 0, |_, u| 0.004 + 0.008 * u);
        let mut list = NeighbourList::default();
        list.rebuild(&p, &[], 0.002);
        assert_eq!(list.pairs, brute(&p, 0.002));
        assert!(!list.needs_rebuild(&p));
    }

    #[test]
    fn appending_a_particle_lists_every_pair_a_rebuild_would() {
        let mut p = scene(1300, |id| id < 300, |id, _| if id < 300 { 0.01 } else { 0.001 });
        let mut list = NeighbourList::default();
        list.rebuild(&p, &[], 0.0004);
        p.push(1300, ParticleKind::Bubble, 0.001, 1.0, Vec3::new(0.15, 0.05, 0.1), Vec3::ZERO, false);
        assert!(list.append_last(&p, &[], 0.0004));
        let exact = brute(&p, 0.0004);
        let appended: Vec<_> = list.pairs.iter().filter(|&&(_, j)| j == 1300).copied().collect();
        for pair in exact.iter().filter(|&&(_, j)| j == 1300) {
            assert!(appended.contains(pair), "missing {pair:?}");
        }
        assert!(list.pairs.windows(2).all(|w| (w[0].1, w[0].0) < (w[1].1, w[1].0)), "order stays (j, i)");
    }

    #[test]
    fn removing_particles_leaves_the_lists_a_rebuild_would_make() {
        let mut p = scene(1300, |id| id < 300, |id, _| if id < 300 { 0.01 } else { 0.001 });
        let mut list = NeighbourList::default();
        list.rebuild(&p, &[], 0.0004);
        let keep: Vec<bool> = (0..p.len()).map(|i| i < 300 || i % 7 != 0).collect();
        let mut next = 0;
        let new_index: Vec<u32> = keep.iter().map(|&k| { let i = next; next += k as u32; i }).collect();
        assert!(list.remove(&keep, &new_index));
        p.retain_mask(&keep);
        assert_eq!(list.pairs, brute(&p, 0.0004));
        assert!(!list.needs_rebuild(&p));
        // Removing a fixed particle would stale the static grid: refused.
        let keep: Vec<bool> = (0..p.len()).map(|i| i != 5).collect();
        assert!(!list.remove(&keep, &new_index[..p.len()]));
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
