//! Neighbour search: a cell grid with a Verlet skin.
//!
//! Owns the candidate lists (particle pairs within contact distance plus the skin,
//! and particle–wall candidates) and the rule for rebuilding them (when some moving
//! particle has moved more than half the skin since the last build). Pairs of two
//! fixed particles are never listed: fixed soil costs nothing here.
//!
//! Lists are sorted by (i, j), so every loop over them is deterministic whatever
//! the thread count. This is workspace: never checkpointed, rebuilt after a restore.

use crate::math::Vec3;
use crate::particles::Particles;
use crate::scene::Wall;
use rayon::prelude::*;

/// Particles per parallel chunk when building lists.
const CHUNK: usize = 256;

/// A uniform grid of cells, filled by counting sort (no per-cell allocation).
#[derive(Debug, Default)]
struct CellGrid {
    origin_m: Vec3,
    cell_size_m: f64,
    dims: [usize; 3],
    /// `cell_start[c]..cell_start[c + 1]` indexes `cell_particles` for cell c.
    cell_start: Vec<u32>,
    cell_particles: Vec<u32>,
    particle_cell: Vec<u32>,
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

    fn build(&mut self, positions: &[Vec3], cell_size_m: f64) {
        let (mut lo, mut hi) = (Vec3::new(f64::MAX, f64::MAX, f64::MAX), Vec3::new(f64::MIN, f64::MIN, f64::MIN));
        for p in positions {
            lo = Vec3::new(lo.x.min(p.x), lo.y.min(p.y), lo.z.min(p.z));
            hi = Vec3::new(hi.x.max(p.x), hi.y.max(p.y), hi.z.max(p.z));
        }
        if positions.is_empty() {
            lo = Vec3::ZERO;
            hi = Vec3::ZERO;
        }
        self.origin_m = lo;
        self.cell_size_m = cell_size_m;
        // Cap the cell count so a single far-away particle cannot blow up memory.
        let span = hi - lo;
        let mut size = cell_size_m;
        loop {
            let d = |s: f64| ((s / size).floor() as usize + 1).max(1);
            self.dims = [d(span.x), d(span.y), d(span.z)];
            if self.dims.iter().product::<usize>() <= 4 * positions.len().max(1024) {
                break;
            }
            size *= 1.5;
        }
        self.cell_size_m = size;
        let n_cells = self.dims.iter().product::<usize>();
        self.cell_start.clear();
        self.cell_start.resize(n_cells + 1, 0);
        self.particle_cell.clear();
        for p in positions {
            let c = self.linear(self.cell_coords(*p)) as u32;
            self.particle_cell.push(c);
            self.cell_start[c as usize + 1] += 1;
        }
        for c in 0..n_cells {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.cell_particles.clear();
        self.cell_particles.resize(positions.len(), 0);
        let mut fill = self.cell_start.clone();
        for (i, &c) in self.particle_cell.iter().enumerate() {
            self.cell_particles[fill[c as usize] as usize] = i as u32;
            fill[c as usize] += 1;
        }
    }

    /// Calls `f(j)` for every particle in the 27 cells around the cell of `p`.
    fn for_each_near(&self, p: Vec3, mut f: impl FnMut(u32)) {
        let c = self.cell_coords(p);
        let range = |k: usize| c[k].saturating_sub(1)..=(c[k] + 1).min(self.dims[k] - 1);
        for z in range(2) {
            for y in range(1) {
                for x in range(0) {
                    let cell = self.linear([x, y, z]);
                    let (a, b) = (self.cell_start[cell] as usize, self.cell_start[cell + 1] as usize);
                    for &j in &self.cell_particles[a..b] {
                        f(j);
                    }
                }
            }
        }
    }
}

/// Candidate contacts of one build, and what is needed to know when to rebuild.
#[derive(Debug, Default)]
pub struct NeighbourList {
    /// Particle pairs (i < j) closer than R_i + R_j + skin at the last build, sorted.
    pub pairs: Vec<(u32, u32)>,
    /// Particle–wall candidates (particle index, wall index), sorted.
    pub wall_pairs: Vec<(u32, u16)>,
    reference_positions_m: Vec<Vec3>,
    grid: CellGrid,
    chunk_pairs: Vec<Vec<(u32, u32)>>,
    skin_m: f64,
    /// How many times the lists were built.
    pub builds: u64,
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
            .any(|((p, r), &fixed)| !fixed && (*p - *r).norm_sq() > half_skin_sq)
    }

    /// Rebuilds both lists for the current positions.
    pub fn rebuild(&mut self, particles: &Particles, walls: &[Wall], skin_m: f64) {
        self.skin_m = skin_m;
        let n = particles.len();
        let max_radius = particles.radius_m.iter().cloned().fold(0.0, f64::max);
        self.grid.build(&particles.position_m, 2.0 * max_radius + skin_m);
        self.reference_positions_m.clear();
        self.reference_positions_m.extend_from_slice(&particles.position_m);

        let n_chunks = n.div_ceil(CHUNK);
        if self.chunk_pairs.len() < n_chunks {
            self.chunk_pairs.resize_with(n_chunks, Vec::new);
        }
        let grid = &self.grid;
        self.chunk_pairs[..n_chunks].par_iter_mut().enumerate().for_each(|(chunk, out)| {
            out.clear();
            for i in chunk * CHUNK..((chunk + 1) * CHUNK).min(n) {
                let (pi, ri, fi) = (particles.position_m[i], particles.radius_m[i], particles.fixed[i]);
                let start = out.len();
                grid.for_each_near(pi, |j| {
                    let j_us = j as usize;
                    if j_us <= i || (fi && particles.fixed[j_us]) {
                        return;
                    }
                    let reach = ri + particles.radius_m[j_us] + skin_m;
                    if (particles.position_m[j_us] - pi).norm_sq() < reach * reach {
                        out.push((i as u32, j));
                    }
                });
                out[start..].sort_unstable();
            }
        });
        self.pairs.clear();
        for chunk in &self.chunk_pairs[..n_chunks] {
            self.pairs.extend_from_slice(chunk);
        }

        self.wall_pairs.clear();
        for i in 0..n {
            if particles.fixed[i] {
                continue;
            }
            for (w, wall) in walls.iter().enumerate() {
                if wall.signed_distance_m(particles.position_m[i]) < particles.radius_m[i] + skin_m {
                    self.wall_pairs.push((i as u32, w as u16));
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

    /// Brute force: all pairs within reach, skipping fixed–fixed.
    fn brute(p: &Particles, skin: f64) -> Vec<(u32, u32)> {
        let mut out = vec![];
        for i in 0..p.len() {
            for j in i + 1..p.len() {
                let reach = p.radius_m[i] + p.radius_m[j] + skin;
                if !(p.fixed[i] && p.fixed[j]) && (p.position_m[j] - p.position_m[i]).norm() < reach {
                    out.push((i as u32, j as u32));
                }
            }
        }
        out
    }

    #[test]
    fn grid_finds_exactly_the_brute_force_pairs() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut p = Particles::default();
        for id in 0..800 {
            let pos = Vec3::new(rng.random::<f64>(), rng.random::<f64>() * 0.3, rng.random::<f64>() * 0.5);
            let r = 0.01 + 0.02 * rng.random::<f64>();
            p.push(id, ParticleKind::Soil, r, 1.0, pos, Vec3::ZERO, id % 3 == 0);
        }
        let mut list = NeighbourList::default();
        list.rebuild(&p, &[], 0.004);
        assert_eq!(list.pairs, brute(&p, 0.004));
        assert!(!list.needs_rebuild(&p));
    }
}
