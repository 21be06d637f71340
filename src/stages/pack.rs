//! The `pack` stage: random sequential addition (RSA) of soil grains (MODEL.md §4).
//!
//! Owns the placement: a random centre in the region (drawn so the grain lies wholly
//! inside it), rejected if the grain overlaps one already placed. The generator is
//! ChaCha8Rng seeded from the configuration's seed (stream 0), so the same seed gives
//! the same packing on any machine; its state is recorded in the checkpoint.

use crate::checkpoint::{self, Checkpoint, RngState, Stage, Status};
use crate::config::{Config, PackAmount, SizeDistribution};
use crate::engine::{ContactState, State};
use crate::math::Vec3;
use crate::particles::{ParticleKind, Particles};
use crate::physics::fluid::sphere_volume_m3;
use crate::scene::{box_walls, kept_free_nozzle, nozzle_box};
use anyhow::Context;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
use std::path::Path;

/// Random stream used by `pack` (each stage draws from its own stream).
pub const PACK_STREAM: u64 = 0;

/// RSA jams near this solid fraction for monosize spheres (Widom; Torquato):
/// requests above it cannot be placed and are refused with a hint.
pub const RSA_JAMMING_SOLID_FRACTION: f64 = 0.384;

use crate::math::Aabb;

/// The packing region of a configuration (missing bounds are the box's).
pub fn pack_region(config: &Config) -> Aabb {
    let (b, r) = (&config.r#box, &config.pack.region);
    Aabb {
        min_m: Vec3::new(
            r.x_min_m.unwrap_or(-b.x_m / 2.0),
            r.y_min_m.unwrap_or(-b.y_m / 2.0),
            r.z_min_m.unwrap_or(0.0),
        ),
        max_m: Vec3::new(
            r.x_max_m.unwrap_or(b.x_m / 2.0),
            r.y_max_m.unwrap_or(b.y_m / 2.0),
            r.z_max_m.unwrap_or(b.z_m),
        ),
    }
}

/// What `pack` produced.
#[derive(Clone, Debug)]
pub struct PackOutcome {
    /// The grains, at rest.
    pub particles: Particles,
    /// The region they were placed in.
    pub region: Aabb,
    /// Generator state after packing.
    pub rng: RngState,
    /// Solid fraction of the region (placed volume / region volume).
    pub solid_fraction: f64,
}

/// Why `pack` could not place what was asked.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PackError {
    /// Asked for more than RSA can reach.
    #[error(
        "pack: {requested} grains need a solid fraction of {fraction:.3} in the region, above what random \
         sequential addition can reach ({RSA_JAMMING_SOLID_FRACTION}); enlarge pack.region (z_max_m may exceed \
         the box top: the soil sees no top wall) or lower pack.amount"
    )]
    AboveJamming {
        /// Requested count.
        requested: usize,
        /// Requested solid fraction.
        fraction: f64,
    },
    /// Ran out of attempts.
    #[error(
        "pack: placed {placed} of {requested} grains; grain {next} found no free position in {attempts} attempts \
         (the region is too full for random sequential addition); enlarge pack.region or lower pack.amount"
    )]
    Stuck {
        /// Grains placed.
        placed: usize,
        /// Grains requested.
        requested: usize,
        /// Index of the grain that failed.
        next: usize,
        /// Attempts made for it.
        attempts: u64,
    },
    /// The packing would not fit this machine's memory (estimate in the message).
    #[error("pack: {0}")]
    TooLarge(String),
    /// The region cannot hold even one grain.
    #[error("pack: the region is smaller than a grain of radius {radius_m} m in some direction")]
    RegionTooSmall {
        /// Radius of the grain.
        radius_m: f64,
    },
}

/// Number of grains requested by a configuration.
pub fn requested_count(config: &Config, region: &Aabb) -> usize {
    match config.pack.amount {
        PackAmount::Count(n) => n,
        // PFC `ball distribute`: solid volume (1 − porosity) of the region.
        PackAmount::Porosity(p) => {
            ((1.0 - p) * open_volume_m3(config, region) / config.soil.size.mean_volume_m3()).round() as usize
        }
    }
}

/// Volume of the region grains may fill: all of it but a nozzle kept free, m³.
pub fn open_volume_m3(config: &Config, region: &Aabb) -> f64 {
    let nozzle = kept_free_nozzle(&config.nozzle)
        .map_or(0.0, |_| nozzle_box(&config.nozzle).overlap_volume_m3(region));
    region.volume_m3() - nozzle
}

/// Bytes a placed grain takes while packing: its particle row (~100 B), its
/// entry in the grid, and the slack of growing vectors (a generous estimate).
pub const PACK_BYTES_PER_GRAIN: f64 = 256.0;
/// Bytes of one dense grid cell (an empty `Vec<u32>`).
const DENSE_CELL_BYTES: f64 = 24.0;

/// Grid of placed grain indices, for overlap tests during placement: cells of
/// edge `2 r_max`, so a grain's neighbours are in the 27 cells around it. Dense
/// (one vector per cell) when the region has few cells for the grains asked;
/// else hashed by cell, so that memory follows the grains placed and not the
/// region's volume (a fine soil in a large region). Both answer every overlap
/// test the same, so the packing does not depend on which is used.
struct PlacementGrid {
    origin_m: Vec3,
    cell_m: f64,
    dims: [usize; 3],
    cells: Cells,
}

enum Cells {
    Dense(Vec<Vec<u32>>),
    Sparse(std::collections::HashMap<[usize; 3], Vec<u32>>),
}

impl PlacementGrid {
    /// The cell count of a dense grid over `region` (as f64: it may exceed usize).
    fn dense_cells(region: &Aabb, cell_m: f64) -> f64 {
        let d = region.max_m - region.min_m;
        [d.x, d.y, d.z]
            .iter()
            .map(|s| (s / cell_m).ceil().max(1.0))
            .product()
    }

    /// Whether a grid for `grains` grains over `region` is kept dense: at most 16
    /// cells per grain (plus 65,536), where its memory is bounded by the grains.
    fn dense_for(region: &Aabb, cell_m: f64, grains: usize) -> bool {
        Self::dense_cells(region, cell_m) <= 16.0 * grains as f64 + 65_536.0
    }

    /// Estimated bytes of the grid for `grains` grains.
    fn estimate_bytes(region: &Aabb, cell_m: f64, grains: usize) -> f64 {
        if Self::dense_for(region, cell_m, grains) {
            Self::dense_cells(region, cell_m) * DENSE_CELL_BYTES
        } else {
            // A hash entry (key, vector, control byte) per occupied cell.
            grains as f64 * 64.0
        }
    }

    fn new(region: &Aabb, cell_m: f64, grains: usize) -> Self {
        let d = region.max_m - region.min_m;
        let dims = [d.x, d.y, d.z].map(|s| ((s / cell_m).ceil() as usize).max(1));
        let cells = if Self::dense_for(region, cell_m, grains) {
            Cells::Dense(vec![Vec::new(); dims[0] * dims[1] * dims[2]])
        } else {
            Cells::Sparse(std::collections::HashMap::new())
        };
        PlacementGrid {
            origin_m: region.min_m,
            cell_m,
            dims,
            cells,
        }
    }
    fn coords(&self, p: Vec3) -> [usize; 3] {
        let c = |k: usize| {
            (((p.axis(k) - self.origin_m.axis(k)) / self.cell_m)
                .floor()
                .max(0.0) as usize)
                .min(self.dims[k] - 1)
        };
        [c(0), c(1), c(2)]
    }
    fn index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }
    fn insert(&mut self, p: Vec3, i: u32) {
        let c = self.coords(p);
        let k = self.index_if_dense(c);
        match &mut self.cells {
            Cells::Dense(cells) => cells[k].push(i),
            Cells::Sparse(cells) => cells.entry(c).or_default().push(i),
        }
    }
    fn index_if_dense(&self, c: [usize; 3]) -> usize {
        match self.cells {
            Cells::Dense(_) => self.index(c),
            Cells::Sparse(_) => 0,
        }
    }
    fn cell(&self, c: [usize; 3]) -> &[u32] {
        match &self.cells {
            Cells::Dense(cells) => &cells[self.index(c)],
            Cells::Sparse(cells) => cells.get(&c).map_or(&[], Vec::as_slice),
        }
    }
    fn overlaps(&self, p: Vec3, r: f64, particles: &Particles) -> bool {
        let c = self.coords(p);
        let range = |k: usize| c[k].saturating_sub(1)..=(c[k] + 1).min(self.dims[k] - 1);
        for z in range(2) {
            for y in range(1) {
                for x in range(0) {
                    for &j in self.cell([x, y, z]) {
                        let j = j as usize;
                        let reach = r + particles.radius_m[j];
                        if (particles.position_m[j] - p).norm_sq() < reach * reach {
                            return true;
                        }
                    }
                }
            }
        }
        false
    }
}

fn draw_radius(size: &SizeDistribution, rng: &mut ChaCha8Rng) -> f64 {
    match *size {
        SizeDistribution::Monosize { radius_m } => radius_m,
        SizeDistribution::Uniform {
            min_radius_m,
            max_radius_m,
        } => min_radius_m + (max_radius_m - min_radius_m) * rng.random::<f64>(),
    }
}

/// Places the soil grains of a configuration by RSA.
pub fn pack(config: &Config) -> Result<PackOutcome, PackError> {
    let region = pack_region(config);
    let requested = requested_count(config, &region);
    let open_m3 = open_volume_m3(config, &region);
    let fraction = requested as f64 * config.soil.size.mean_volume_m3() / open_m3;
    if fraction > RSA_JAMMING_SOLID_FRACTION {
        return Err(PackError::AboveJamming { requested, fraction });
    }
    let r_max = config.soil.size.max_radius_m();
    let extent = region.max_m - region.min_m;
    if [extent.x, extent.y, extent.z].iter().any(|&e| e <= 2.0 * r_max) {
        return Err(PackError::RegionTooSmall { radius_m: r_max });
    }
    // The count as a float: a porosity over a fine soil may ask for more grains
    // than usize holds (the cast in `requested_count` saturates).
    let grains = match config.pack.amount {
        PackAmount::Count(n) => n as f64,
        PackAmount::Porosity(p) => (1.0 - p) * open_m3 / config.soil.size.mean_volume_m3(),
    };
    let estimate =
        grains * PACK_BYTES_PER_GRAIN + PlacementGrid::estimate_bytes(&region, 2.0 * r_max, requested);
    crate::run_env::check_memory(
        &format!("packing {grains:.4e} grains"),
        estimate,
        "a coarser soil.size, a smaller box or pack.region",
    )
    .map_err(PackError::TooLarge)?;
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    rng.set_stream(PACK_STREAM);
    let mut grid = PlacementGrid::new(&region, 2.0 * r_max, requested);
    let mut particles = Particles::default();
    let mut solid_m3 = 0.0;
    let nozzle = kept_free_nozzle(&config.nozzle);
    let in_nozzle = |p: Vec3, r: f64| nozzle.as_ref().is_some_and(|w| w.signed_distance_m(p) < r);
    for next in 0..requested {
        let r = draw_radius(&config.soil.size, &mut rng);
        let lo = region.min_m + Vec3::new(r, r, r);
        let span = extent - Vec3::new(2.0 * r, 2.0 * r, 2.0 * r);
        let mut placed = false;
        for _ in 0..config.pack.max_attempts_per_particle {
            let p = lo
                + Vec3::new(
                    span.x * rng.random::<f64>(),
                    span.y * rng.random::<f64>(),
                    span.z * rng.random::<f64>(),
                );
            if !grid.overlaps(p, r, &particles) && !in_nozzle(p, r) {
                let mass = config.soil.density_kg_m3 * sphere_volume_m3(r);
                particles.push(next as u64, ParticleKind::Soil, r, mass, p, Vec3::ZERO, false);
                grid.insert(p, next as u32);
                solid_m3 += sphere_volume_m3(r);
                placed = true;
                break;
            }
        }
        if !placed {
            return Err(PackError::Stuck {
                placed: next,
                requested,
                next,
                attempts: config.pack.max_attempts_per_particle,
            });
        }
    }
    Ok(PackOutcome {
        particles: numbered_along_x(&particles),
        region,
        rng: RngState {
            seed: config.seed,
            stream: PACK_STREAM,
            word_pos: rng.get_word_pos(),
        },
        solid_fraction: solid_m3 / open_m3,
    })
}

/// The grains renumbered in the order of their x coordinate (ties in placement
/// order), ids from 0. The engine hands each thread a contiguous range of indices
/// (`engine::shares`), so along x these ranges are slabs of the box, as in a slab
/// domain decomposition: most contacts join two grains of one thread, and a thread
/// seldom reads a grain that the other thread has just moved. In placement order
/// (random in space) half the contacts of a 2-thread settle crossed the threads
/// and the second thread bought nothing (BENCHMARKS.md, issue 16).
fn numbered_along_x(p: &Particles) -> Particles {
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_by(|&a, &b| p.position_m[a].x.total_cmp(&p.position_m[b].x).then(a.cmp(&b)));
    let mut out = Particles::default();
    for (id, &k) in order.iter().enumerate() {
        out.push(
            id as u64,
            p.kind[k],
            p.radius_m[k],
            p.mass_kg[k],
            p.position_m[k],
            p.velocity_m_s[k],
            p.fixed[k],
        );
    }
    out
}

/// Packs a configuration and writes the `pack` checkpoint to `output`.
pub fn pack_to_file(config: &Config, output: &Path, force: bool) -> anyhow::Result<PackOutcome> {
    super::refuse_overwrite(output, force)?;
    super::create_parent_dir(output)?;
    let _lock = checkpoint::lock::OutputLock::acquire(output)?;
    let provenance = super::new_run_provenance(config.seed);
    let outcome = pack(config)?;
    let mut measurements = BTreeMap::new();
    measurements.insert("requested_count".to_string(), outcome.particles.len() as f64);
    measurements.insert("region_solid_fraction".to_string(), outcome.solid_fraction);
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        measurements.insert(format!("region_{axis}_min_m"), outcome.region.min_m.axis(k));
        measurements.insert(format!("region_{axis}_max_m"), outcome.region.max_m.axis(k));
    }
    let ckpt = Checkpoint {
        stage: Stage::Pack,
        status: Status::Final,
        config_yaml: crate::config::to_yaml(config),
        models: crate::checkpoint::Models::of(config),
        state: State {
            particles: outcome.particles.clone(),
            step: 0,
            time_s: 0.0,
            dt_s: 0.0,
        },
        contacts: ContactState::default(),
        walls: box_walls(config)
            .into_iter()
            .chain(kept_free_nozzle(&config.nozzle))
            .collect(),
        rng: Some(outcome.rng),
        provenance,
        measurements,
    };
    super::create_parent_dir(output)?;
    checkpoint::write(output, &ckpt, force).with_context(|| format!("writing {}", output.display()))?;
    crate::xdmf::write_xdmf_sidecar(output)?;
    Ok(outcome)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small_config() -> Config {
        let mut c = Config::default();
        c.r#box.x_m = 0.05;
        c.r#box.y_m = 0.05;
        c.r#box.z_m = 0.05;
        c.soil.size = SizeDistribution::Monosize { radius_m: 0.002 };
        c.pack.amount = PackAmount::Count(300);
        c
    }

    #[test]
    fn same_seed_same_packing_and_no_overlaps() {
        let a = pack(&small_config()).unwrap();
        let b = pack(&small_config()).unwrap();
        assert_eq!(a.particles, b.particles);
        let p = &a.particles;
        for i in 0..p.len() {
            for j in i + 1..p.len() {
                assert!((p.position_m[i] - p.position_m[j]).norm() >= p.radius_m[i] + p.radius_m[j]);
            }
        }
        let mut other = small_config();
        other.seed = 43;
        assert_ne!(pack(&other).unwrap().particles.position_m, a.particles.position_m);
    }

    /// The threads' index ranges are slabs of the box only if the grains are
    /// numbered along x (issue 16: in placement order the second thread of a
    /// settle bought nothing).
    #[test]
    fn grains_are_numbered_along_x_from_zero() {
        let p = pack(&small_config()).unwrap().particles;
        assert!(p.id.iter().enumerate().all(|(k, &id)| id == k as u64));
        assert!(p.position_m.windows(2).all(|w| w[0].x <= w[1].x));
    }

    #[test]
    fn grains_lie_wholly_inside_the_region() {
        let out = pack(&small_config()).unwrap();
        for (p, r) in out.particles.position_m.iter().zip(&out.particles.radius_m) {
            for k in 0..3 {
                assert!(
                    p.axis(k) - r >= out.region.min_m.axis(k) && p.axis(k) + r <= out.region.max_m.axis(k)
                );
            }
        }
    }

    #[test]
    fn porosity_amount_follows_ball_distribute_semantics() {
        let mut c = small_config();
        c.pack.amount = PackAmount::Porosity(0.8);
        let region = pack_region(&c);
        let expected = (0.2 * 0.05f64.powi(3) / sphere_volume_m3(0.002)).round() as usize;
        assert_eq!(requested_count(&c, &region), expected);
    }

    #[test]
    fn a_nozzle_kept_free_takes_its_volume_out_of_the_porosity_count() {
        let mut c = small_config();
        c.pack.amount = PackAmount::Porosity(0.8);
        c.nozzle.mode = crate::config::NozzleMode::KeptFree;
        c.nozzle.size_m = [0.02, 0.02, 0.01];
        let region = pack_region(&c);
        // The nozzle box (bottom on the floor) lies inside the 0.05 m region.
        let expected =
            (0.2 * (0.05f64.powi(3) - 0.02 * 0.02 * 0.01) / sphere_volume_m3(0.002)).round() as usize;
        assert_eq!(requested_count(&c, &region), expected);
    }

    #[test]
    fn pack_reads_the_nozzle_section_and_leaves_a_nozzle_kept_free_empty() {
        use crate::config::NozzleMode;
        let mut c = small_config();
        c.nozzle.size_m = [0.02, 0.02, 0.015];
        c.nozzle.center_xy_m = [0.01, -0.01];
        let nozzle = nozzle_box(&c.nozzle);
        let in_nozzle = |p: &Particles| {
            (0..p.len())
                .filter(|&i| nozzle.distance_m(p.position_m[i]) < p.radius_m[i])
                .count()
        };
        c.nozzle.mode = NozzleMode::RemoveSoil;
        assert!(
            in_nozzle(&pack(&c).unwrap().particles) > 0,
            "sparge cuts this one out, not pack"
        );
        c.nozzle.mode = NozzleMode::KeptFree;
        let out = pack(&c).unwrap();
        assert_eq!(out.particles.len(), 300);
        assert_eq!(in_nozzle(&out.particles), 0);
    }

    #[test]
    fn overfull_request_is_refused_with_the_count() {
        let mut c = small_config();
        c.pack.amount = PackAmount::Porosity(0.5);
        assert!(matches!(pack(&c), Err(PackError::AboveJamming { .. })));
        c.pack.amount = PackAmount::Porosity(0.64);
        c.pack.max_attempts_per_particle = 20;
        match pack(&c) {
            Err(PackError::Stuck {
                placed, requested, ..
            }) => assert!(placed < requested),
            other => panic!("expected Stuck, got {other:?}"),
        }
    }
}
