//! Checkpoints read back and compared bit for bit: particle state, contact history,
//! and the step, time and time step of two runs that must agree exactly.

use super::binary::init;
use sparge_pipe::checkpoint::{self, Checkpoint};
use sparge_pipe::engine::ContactState;
use sparge_pipe::math::Vec3;
use sparge_pipe::particles::Particles;
use std::path::Path;

/// Reads a checkpoint, panicking with the file name on error.
pub fn read(path: &Path) -> Checkpoint {
    init();
    checkpoint::read(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()))
}

/// A measurement of a checkpoint, panicking if it is absent.
pub fn measurement(c: &Checkpoint, name: &str) -> f64 {
    *c.measurements
        .get(name)
        .unwrap_or_else(|| panic!("measurement {name} missing; have {:?}", c.measurements))
}

fn vec_bits(v: &[Vec3]) -> Vec<[u64; 3]> {
    v.iter()
        .map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
        .collect()
}

fn f64_bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Asserts that two particle sets are identical to the last bit of every f64
/// (positions, velocities, angular velocities, radii, masses) and in ids, kinds
/// and fixed flags.
pub fn assert_same_particle_bits(a: &Particles, b: &Particles, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: particle count");
    assert_eq!(a.id, b.id, "{what}: ids");
    assert_eq!(a.kind, b.kind, "{what}: kinds");
    assert_eq!(a.fixed, b.fixed, "{what}: fixed flags");
    assert_eq!(
        f64_bits(&a.radius_m),
        f64_bits(&b.radius_m),
        "{what}: radius bits"
    );
    assert_eq!(f64_bits(&a.mass_kg), f64_bits(&b.mass_kg), "{what}: mass bits");
    for (name, x, y) in [
        ("position", &a.position_m, &b.position_m),
        ("velocity", &a.velocity_m_s, &b.velocity_m_s),
        (
            "angular velocity",
            &a.angular_velocity_rad_s,
            &b.angular_velocity_rad_s,
        ),
    ] {
        let (xb, yb) = (vec_bits(x), vec_bits(y));
        if let Some(k) = (0..xb.len()).find(|&k| xb[k] != yb[k]) {
            panic!(
                "{what}: {name} bits differ first at particle id {} ({:?} vs {:?})",
                a.id[k], x[k], y[k]
            );
        }
    }
}

/// The bits of one contact's shear force and rolling moment.
type HistoryBits = [u64; 6];
/// Pair and wall contact histories as bits, each sorted by key.
type ContactBits = (Vec<([u64; 2], HistoryBits)>, Vec<((u64, u16), HistoryBits)>);

/// Bits of a contact history, sorted by key (the row order carries no meaning).
fn contact_bits(c: &ContactState) -> ContactBits {
    let h = |s: Vec3, m: Vec3| [s.x, s.y, s.z, m.x, m.y, m.z].map(f64::to_bits);
    let mut pairs: Vec<_> = c
        .pairs
        .iter()
        .map(|(k, v)| (*k, h(v.shear_force_n, v.rolling_moment_n_m)))
        .collect();
    let mut walls: Vec<_> = c
        .walls
        .iter()
        .map(|(k, v)| (*k, h(v.shear_force_n, v.rolling_moment_n_m)))
        .collect();
    pairs.sort();
    walls.sort();
    (pairs, walls)
}

/// Asserts that two contact histories hold the same contacts with the same bits.
pub fn assert_same_contact_bits(a: &ContactState, b: &ContactState, what: &str) {
    let (pa, wa) = contact_bits(a);
    let (pb, wb) = contact_bits(b);
    assert_eq!(pa.len(), pb.len(), "{what}: particle–particle contact count");
    assert_eq!(wa.len(), wb.len(), "{what}: particle–wall contact count");
    assert!(pa == pb, "{what}: particle–particle contact history differs");
    assert!(wa == wb, "{what}: particle–wall contact history differs");
}

/// Asserts that two checkpoints hold the same dynamic state: step, time and time
/// step bits, particle bits and contact history bits.
pub fn assert_same_state(a: &Checkpoint, b: &Checkpoint, what: &str) {
    assert_eq!(a.state.step, b.state.step, "{what}: step");
    assert_eq!(
        a.state.time_s.to_bits(),
        b.state.time_s.to_bits(),
        "{what}: time bits"
    );
    assert_eq!(a.state.dt_s.to_bits(), b.state.dt_s.to_bits(), "{what}: dt bits");
    assert_same_particle_bits(&a.state.particles, &b.state.particles, what);
    assert_same_contact_bits(&a.contacts, &b.contacts, what);
}
