//! Measurements of a granular sample: bed height, porosity in a sampling box away
//! from walls and the bed surface, and coordination number (MODEL.md §4).
//!
//! Definitions (also in docs/CHECKPOINT.md):
//! - bed height: over a grid of columns 2 R_max wide, the highest grain top
//!   (z + R) in each non-empty column, averaged;
//! - sampling box: the box interior shrunk by `margin` from the four side walls and
//!   the floor, and topped at `bed height − margin`;
//! - porosity: 1 − (solid volume inside the sampling box) / (its volume). A grain
//!   wholly inside counts exactly; a grain cut by the box is integrated on a
//!   regular point grid of 24³ points over its bounding cube. Overlap volume of
//!   touching grains is counted twice (settled overlaps are ~1e-3 R, negligible);
//! - coordination number: mean number of touching grain–grain contacts of the
//!   grains whose centre lies in the sampling box.

use crate::math::{Aabb, Vec3};
use crate::particles::Particles;
use crate::physics::fluid::sphere_volume_m3;

/// Points per axis when integrating a grain cut by the sampling box.
const CUT_GRAIN_POINTS: usize = 24;

/// Mean height of the bed surface, m (see module docs). `None` without particles.
pub fn bed_height_m(particles: &Particles, footprint: &Aabb) -> Option<f64> {
    bed_height_of(&particles.position_m, &particles.radius_m, footprint)
}

/// [`bed_height_m`] of plain arrays (centres and radii). `None` when empty.
pub fn bed_height_of(position_m: &[Vec3], radius_m: &[f64], footprint: &Aabb) -> Option<f64> {
    if position_m.is_empty() {
        return None;
    }
    let r_max = radius_m.iter().cloned().fold(0.0, f64::max);
    let cell = 2.0 * r_max;
    let d = footprint.max_m - footprint.min_m;
    let (nx, ny) = (
        ((d.x / cell).ceil() as usize).max(1),
        ((d.y / cell).ceil() as usize).max(1),
    );
    let cell_of = |p: &Vec3| {
        let ix = (((p.x - footprint.min_m.x) / cell).floor().max(0.0) as usize).min(nx - 1);
        let iy = (((p.y - footprint.min_m.y) / cell).floor().max(0.0) as usize).min(ny - 1);
        (iy, ix)
    };
    // Dense columns while their count is bounded by the grains; else only the
    // occupied ones, in the same (row-major) order, so the mean has the same bits.
    let filled: Vec<f64> = if (nx as f64) * (ny as f64) <= 4.0 * position_m.len() as f64 + 65_536.0 {
        let mut top = vec![f64::NEG_INFINITY; nx * ny];
        for (p, r) in position_m.iter().zip(radius_m) {
            let (iy, ix) = cell_of(p);
            let t = &mut top[iy * nx + ix];
            *t = t.max(p.z + r);
        }
        top.into_iter().filter(|t| t.is_finite()).collect()
    } else {
        let mut top = std::collections::BTreeMap::<(usize, usize), f64>::new();
        for (p, r) in position_m.iter().zip(radius_m) {
            let t = top.entry(cell_of(p)).or_insert(f64::NEG_INFINITY);
            *t = t.max(p.z + r);
        }
        top.into_values().filter(|t| t.is_finite()).collect()
    };
    Some(filled.iter().sum::<f64>() / filled.len() as f64)
}

/// The sampling box of a bed in the box `inner` (walls), with a margin, m.
/// `None` when the bed is too shallow or narrow for that margin.
pub fn sampling_box(inner: &Aabb, bed_height_m: f64, margin_m: f64) -> Option<Aabb> {
    let s = Aabb {
        min_m: inner.min_m + Vec3::new(margin_m, margin_m, margin_m),
        max_m: Vec3::new(
            inner.max_m.x - margin_m,
            inner.max_m.y - margin_m,
            bed_height_m - margin_m,
        ),
    };
    let d = s.max_m - s.min_m;
    (d.x > 0.0 && d.y > 0.0 && d.z > 0.0).then_some(s)
}

fn inside(p: Vec3, b: &Aabb) -> bool {
    (0..3).all(|k| p.axis(k) >= b.min_m.axis(k) && p.axis(k) <= b.max_m.axis(k))
}

/// Solid volume of one sphere inside a box, m³ (exact if wholly in or out).
fn sphere_volume_in_box_m3(c: Vec3, r: f64, b: &Aabb) -> f64 {
    let lo = c - Vec3::new(r, r, r);
    let hi = c + Vec3::new(r, r, r);
    if (0..3).any(|k| hi.axis(k) <= b.min_m.axis(k) || lo.axis(k) >= b.max_m.axis(k)) {
        return 0.0;
    }
    if inside(lo, b) && inside(hi, b) {
        return sphere_volume_m3(r);
    }
    let n = CUT_GRAIN_POINTS;
    let h = 2.0 * r / n as f64;
    let mut count = 0usize;
    for iz in 0..n {
        for iy in 0..n {
            for ix in 0..n {
                let p = lo
                    + Vec3::new(
                        (ix as f64 + 0.5) * h,
                        (iy as f64 + 0.5) * h,
                        (iz as f64 + 0.5) * h,
                    );
                if (p - c).norm_sq() <= r * r && inside(p, b) {
                    count += 1;
                }
            }
        }
    }
    count as f64 * h * h * h
}

/// Porosity inside the sampling box (see module docs).
pub fn porosity_in(particles: &Particles, sampling: &Aabb) -> f64 {
    let solid: f64 = particles
        .position_m
        .iter()
        .zip(&particles.radius_m)
        .map(|(&c, &r)| sphere_volume_in_box_m3(c, r, sampling))
        .sum();
    1.0 - solid / sampling.volume_m3()
}

/// Mean touching contacts of grains whose centre is in the sampling box.
/// `contacts_per_particle` is indexed like `particles`.
pub fn coordination_number(particles: &Particles, contacts_per_particle: &[u32], sampling: &Aabb) -> f64 {
    let (mut sum, mut n) = (0u64, 0u64);
    for (i, p) in particles.position_m.iter().enumerate() {
        if inside(*p, sampling) {
            sum += contacts_per_particle[i] as u64;
            n += 1;
        }
    }
    if n == 0 {
        0.0
    } else {
        sum as f64 / n as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::ParticleKind;

    fn unit_box() -> Aabb {
        Aabb {
            min_m: Vec3::ZERO,
            max_m: Vec3::new(1.0, 1.0, 1.0),
        }
    }

    #[test]
    fn a_sphere_cut_in_half_by_a_face_counts_half() {
        let v = sphere_volume_in_box_m3(Vec3::new(0.5, 0.5, 0.0), 0.1, &unit_box());
        let half = sphere_volume_m3(0.1) / 2.0;
        assert!((v - half).abs() / half < 0.01, "{v} vs {half}");
    }

    #[test]
    fn simple_cubic_lattice_has_its_textbook_porosity() {
        // Simple cubic packing: porosity 1 − π/6 = 0.4764 (spheres touching).
        let (r, n) = (0.05, 10);
        let mut p = Particles::default();
        for i in 0..n * n * n {
            let (x, y, z) = (i % n, (i / n) % n, i / (n * n));
            let c = Vec3::new(
                r + 2.0 * r * x as f64,
                r + 2.0 * r * y as f64,
                r + 2.0 * r * z as f64,
            );
            p.push(i as u64, ParticleKind::Soil, r, 1.0, c, Vec3::ZERO, false);
        }
        // A box offset from the lattice, cutting many spheres; its sides are whole
        // lattice periods, so the exact solid fraction does not depend on the offset.
        let s = Aabb {
            min_m: Vec3::new(0.13, 0.17, 0.21),
            max_m: Vec3::new(0.83, 0.77, 0.71),
        };
        let phi = porosity_in(&p, &s);
        let exact = 1.0 - std::f64::consts::PI / 6.0;
        assert!((phi - exact).abs() < 0.01, "{phi} vs {exact}");
        let footprint = Aabb {
            min_m: Vec3::ZERO,
            max_m: Vec3::new(1.0, 1.0, 1.0),
        };
        assert!((bed_height_m(&p, &footprint).unwrap() - 1.0).abs() < 1e-12);
    }
}
